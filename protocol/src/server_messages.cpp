// Server WebSocket messages (server_messages.h): each kind's fields are listed once, in a
// describe() that both encodes and decodes it (json_reader.h), as for documents, ops and the
// client's messages.
#include "glint/protocol/server_messages.h"

#include <array>
#include <climits>
#include <cmath>
#include <cstddef>
#include <initializer_list>
#include <string>
#include <string_view>
#include <utility>

#include <nlohmann/json.hpp>

#include "json_reader.h"
#include "json_writer.h"
#include "schema.h"

namespace glint::protocol {
namespace detail {

template <>
struct EnumNames<ClientRole> {
  static constexpr std::array kValues{std::pair{ClientRole::Edit, std::string_view("edit")},
                                      std::pair{ClientRole::View, std::string_view("view")}};
};

// ---- field extras ---------------------------------------------------------------------------

/// JavaScript-safe integers (below 2^53).
inline constexpr long long kMaxWireInteger = (1LL << 53) - 1;
/// Connection ids.
inline constexpr IntRange kClientId{0, kMaxWireInteger};
/// op.author: a connection id, or -1 for an edit over REST.
inline constexpr IntRange kAuthorClient{-1, kMaxWireInteger};
/// A request's seq, echoed as the client sent it: a reject may answer a message whose seq the
/// client decoder could not read (an oversized message), so any 64-bit integer.
inline constexpr IntRange kSeq{LLONG_MIN, LLONG_MAX};
inline constexpr IntRange kCount{0, kMaxWireInteger};
/// A wall-clock time in ms since the Unix epoch.
inline constexpr IntRange kTime{0, kMaxWireInteger};
inline constexpr IntRange kNonNegativeInt{0, INT_MAX};
inline constexpr IntRange kProtocol{0, 1 << 30};
/// A configuration index, or -1 for none.
inline constexpr IntRange kDominant{-1, kMaxConfigurations - 1};
inline constexpr MaxItems kMaxWeights{kMaxConfigurations};
/// Lists whose length only the server's settings bound (welcome.clients, ack.skipped, fit
/// notes): a bound a server never reaches, so that a decoder never allocates without limit.
inline constexpr MaxItems kMaxListed{1u << 16};

/// The value has a public codec of its own (codec.h, messages.h): documents, ops and cursors
/// travel exactly as those write and read them (a document validated, problems prefixed).
struct ByCodec {};
inline constexpr ByCodec kByCodec{};

/// The field is always written: JSON null stands for an empty std::optional.
struct OrNull {};
inline constexpr OrNull kOrNull{};

/// A 64-bit integer in `range` (3.0 counts, as for every integer field).
bool read(const Value& v, std::int64_t& out, IntRange range) {
  const nlohmann::json& j = v.json();
  std::optional<std::int64_t> value;
  if (j.is_number_unsigned()) {
    const auto u = j.get<std::uint64_t>();
    if (range.max >= 0 && u <= static_cast<std::uint64_t>(range.max))
      value = static_cast<std::int64_t>(u);
  } else if (j.is_number_integer()) {
    value = j.get<std::int64_t>();
  } else if (j.is_number_float()) {
    const double d = j.get<double>();
    // [-2^63, 2^63): the doubles that convert to int64 exactly.
    if (std::isfinite(d) && d == std::floor(d) && d >= -0x1p63 && d < 0x1p63)
      value = static_cast<std::int64_t>(d);
  }
  if (!value || *value < range.min || *value > range.max) {
    v.fail("must be an integer between " + std::to_string(range.min) + " and " +
           std::to_string(range.max));
    return false;
  }
  out = *value;
  return true;
}

nlohmann::json encode(std::int64_t value, IntRange) {
  return value;
}

/// Problems of a public decoder, moved under the pointer of the value it decoded.
template <typename T>
bool adopt(const Value& v, Result<T> decoded, T& out) {
  if (!decoded) {
    const std::string at = v.pointer();
    for (const Problem& p : decoded.problems()) v.problems().add(at + p.pointer, p.message);
    return false;
  }
  out = std::move(decoded.value());
  return true;
}

bool read(const Value& v, Document& out, ByCodec) {
  return adopt(v, decodeDocument(v.json()), out);
}
nlohmann::json encode(const Document& doc, ByCodec) {
  return encodeDocument(doc);
}
bool read(const Value& v, Op& out, ByCodec) {
  return adopt(v, decodeOp(v.json()), out);
}
nlohmann::json encode(const Op& op, ByCodec) {
  return encodeOp(op);
}
bool read(const Value& v, Cursor& out, ByCodec) {
  return adopt(v, decodeCursor(v.json()), out);
}
nlohmann::json encode(const Cursor& cursor, ByCodec) {
  return encodeCursor(cursor);
}

template <typename T, typename... Extra>
bool read(const Value& v, std::optional<T>& out, OrNull, const Extra&... extra) {
  if (v.json().is_null()) {
    out.reset();
    return true;
  }
  return read(v, out.emplace(), extra...);
}
template <typename T, typename... Extra>
nlohmann::json encode(const std::optional<T>& value, OrNull, const Extra&... extra) {
  return value ? encode(*value, extra...) : nlohmann::json(nullptr);
}

/// The value of an optional that a describe() fills in (decoding: made if empty) or writes out
/// (encoding: known to be set).
template <typename T>
T& present(std::optional<T>& value) {
  return value ? *value : value.emplace();
}
template <typename T>
const T& present(const std::optional<T>& value) {
  return *value;
}

// ---- parts ----------------------------------------------------------------------------------

template <typename Io>
void describe(Io& io, Like<ClientInfo> auto& c) {
  io.required("client", c.client, kClientId);
  io.required("name", c.name);
  io.required("role", c.role);
  io.optional("following", c.following, kClientId);
  io.optional("author", c.author);
  io.optional("config", c.config, kConfigIndex);
}

template <typename Io>
void describe(Io& io, Like<ServerLimits> auto& l) {
  io.required("max_message_bytes", l.maxMessageBytes, kCount);
  io.required("max_stroke_points", l.maxStrokePoints, kCount);
  io.required("max_clients", l.maxClients, kNonNegativeInt);
  io.required("ops_per_second", l.opsPerSecond);
  io.required("ops_burst", l.opsBurst);
  io.required("max_frame_side", l.maxFrameSide, kNonNegativeInt);
}

template <typename Io>
void describe(Io& io, Like<AuthorIdentity> auto& a) {
  io.required("id", a.id);
  io.required("key", a.key);
}

template <typename Io>
void describe(Io& io, Like<PickHit> auto& h) {
  io.required("position", h.position);
  io.required("normal", h.normal);
  io.required("tangent", h.tangent);
  io.required("dominant", h.dominant, kDominant);
  io.required("weights", h.weights, kMaxWeights);
  io.required("plane", h.plane);
  io.required("inside", h.inside);
  io.required("color", h.color);
  io.required("intensity", h.intensity);
  io.required("highlight", h.highlight);
}

// ---- messages (fields other than "type") -----------------------------------------------------

template <typename Io>
void describe(Io& io, Like<WelcomeMessage> auto& m) {
  io.required("protocol", m.protocol, kProtocol);
  io.required("client", m.client, kClientId);
  io.required("role", m.role);
  io.required("document", m.document, kByCodec);
  io.required("version", m.version, kDocumentVersion);
  io.required("clients", m.clients, kMaxListed);
  io.required("limits", m.limits);
  io.optional("author", m.author);
  io.optional("selected", m.selected, kConfigIndex);
  io.optional("presenter", m.presenter, kClientId);
}

template <typename Io>
void describe(Io& io, Like<AckMessage> auto& m) {
  io.required("seq", m.seq, kSeq);
  io.required("version", m.version, kDocumentVersion);
  io.required("effect", m.effect, kByCodec);
  io.optional("fit", m.fit);
  io.optional("skipped", m.skipped, kMaxListed, kDocumentVersion);
}

template <typename Io>
void describe(Io& io, Like<RejectMessage> auto& m) {
  io.required("seq", m.seq, kSeq);
  io.required("code", m.code);
  io.required("message", m.message);
  io.required("pointer", m.pointer);
}

template <typename Io>
void describe(Io& io, Like<ErrorMessage> auto& m) {
  io.required("code", m.code);
  io.required("message", m.message);
  io.required("pointer", m.pointer);
  io.optional("seq", m.seq, kSeq);
  io.optional("location", m.location);
}

template <typename Io>
void describe(Io& io, Like<PeerOpMessage> auto& m) {
  io.required("author", m.author, kAuthorClient);
  io.required("name", m.name);
  io.optional("author_id", m.authorId);
  io.required("version", m.version, kDocumentVersion);
  io.required("op", m.op, kByCodec);
  io.required("effect", m.effect, kByCodec);
  io.required("undo", m.undo);
}

template <typename Io>
void describe(Io& io, Like<JoinedMessage> auto& m) {
  io.required("client", m.client, kClientId);
  io.required("name", m.name);
  io.required("role", m.role);
  io.optional("author", m.author);
}

template <typename Io>
void describe(Io& io, Like<LeftMessage> auto& m) {
  io.required("client", m.client, kClientId);
  io.required("name", m.name);
  io.optional("role", m.role);
}

template <typename Io>
void describe(Io& io, Like<PeerPresenceMessage> auto& m) {
  io.required("client", m.client, kClientId);
  io.required("name", m.name);
  io.required("tool", m.tool);
  io.required("cursor", m.cursor, kOrNull, kByCodec);
  io.required("config", m.config, kOrNull, kConfigIndex);
}

template <typename Io>
void describe(Io& io, Like<PresenterMessage> auto& m) {
  io.optional("client", m.client, kClientId);
}

/// An HTTP status, as a job's GET answered it.
inline constexpr IntRange kHttpStatus{100, 599};

template <typename Io>
void describe(Io& io, Like<JobFinishedMessage> auto& m) {
  io.required("id", m.id);
  io.required("status", m.status);
  io.required("http_status", m.httpStatus, kHttpStatus);
}

template <typename Io>
void describe(Io& io, Like<NameMessage> auto& m) {
  io.required("client", m.client, kClientId);
  io.required("name", m.name);
}

template <typename Io>
void describe(Io& io, Like<DocumentMessage> auto& m) {
  io.required("document", m.document, kByCodec);
  io.required("version", m.version, kDocumentVersion);
  io.required("reason", m.reason);
}

template <typename Io>
void describe(Io& io, Like<RenamedMessage> auto& m) {
  io.required("name", m.name);
}

/// "hit" says whether the PickHit's fields follow (flat, beside seq and hit).
template <typename Io>
void describe(Io& io, Like<PickResultMessage> auto& m) {
  io.required("seq", m.seq, kSeq);
  bool hit = m.hit.has_value();
  if (io.required("hit", hit) && hit) describe(io, present(m.hit));
  io.optional("reason", m.reason);
}

template <typename Io>
void describe(Io& io, Like<WeightsResultMessage> auto& m) {
  io.required("seq", m.seq, kSeq);
  io.required("version", m.version, kDocumentVersion);
  io.required("weights", m.weights, kMaxWeights);
  io.required("dominant", m.dominant, kDominant);
}

template <typename Io>
void describe(Io& io, Like<PongMessage> auto& m) {
  io.required("t", m.t);
  io.required("server_ms", m.serverMs);
}

template <typename Io>
void describe(Io& io, Like<VersionNamedMessage> auto& m) {
  io.required("name", m.name);
  io.required("version", m.version, kDocumentVersion);
  io.required("author", m.author);
  io.required("author_name", m.authorName);
  io.required("time_ms", m.timeMs, kTime);
}

template <typename Io>
void describe(Io& io, Like<VersionUnnamedMessage> auto& m) {
  io.required("name", m.name);
  io.required("version", m.version, kDocumentVersion);
}

/// A comment's ids: the store's row numbers, positive.
inline constexpr IntRange kCommentId{1, kMaxWireInteger};
inline constexpr MaxItems kMaxReplies{limits::kMaxCommentReplies};

/// A CommentMark's fields, flat in the object that holds them.
template <typename Io>
void describeMark(Io& io, Like<CommentMark> auto& m) {
  io.required("author", m.author);
  io.required("author_name", m.authorName);
  io.required("time_ms", m.timeMs, kTime);
}

template <typename Io>
void describe(Io& io, Like<CommentMark> auto& m) {
  describeMark(io, m);
}

template <typename Io>
void describe(Io& io, Like<CommentReply> auto& r) {
  describeMark(io, r.by);
  io.required("text", r.text);
}

template <typename Io>
void describe(Io& io, Like<Comment> auto& c) {
  io.required("id", c.id, kCommentId);
  io.required("version", c.version, kDocumentVersion);
  describeMark(io, c.by);
  io.required("text", c.text);
  io.required("pin", c.pin);
  io.required("resolved", c.resolved);
  io.optional("resolution", c.resolution);
  io.required("replies", c.replies, kMaxReplies);
}

template <typename Io>
void describe(Io& io, Like<CommentAddedMessage> auto& m) {
  io.required("comment", m.comment);
  io.optional("seq", m.seq, kSeq);
}

template <typename Io>
void describe(Io& io, Like<CommentUpdatedMessage> auto& m) {
  io.required("comment", m.comment);
  io.optional("seq", m.seq, kSeq);
}

template <typename Io>
void describe(Io& io, Like<CommentDeletedMessage> auto& m) {
  io.required("id", m.id, kCommentId);
  io.optional("seq", m.seq, kSeq);
}

}  // namespace detail

namespace {

using detail::ObjectReader;
using detail::Problems;
using detail::Value;

constexpr std::size_t kKinds = std::variant_size_v<ServerMessage>;

template <std::size_t... I>
constexpr std::array<std::string_view, kKinds> makeTypes(std::index_sequence<I...>) {
  return {std::variant_alternative_t<I, ServerMessage>::kType...};
}

/// The wire type of each alternative of ServerMessage, in its order.
constexpr std::array<std::string_view, kKinds> kTypes =
    makeTypes(std::make_index_sequence<kKinds>());

constexpr bool distinct(const std::array<std::string_view, kKinds>& types) {
  for (std::size_t i = 0; i < types.size(); ++i)
    for (std::size_t j = i + 1; j < types.size(); ++j)
      if (types[i] == types[j]) return false;
  return true;
}
static_assert(distinct(kTypes), "two server messages share a type");

template <typename T>
ServerMessage decodeFields(ObjectReader& reader) {
  T message;
  describe(reader, message);
  return message;
}

using Decoder = ServerMessage (*)(ObjectReader&);

template <std::size_t... I>
constexpr std::array<Decoder, kKinds> makeDecoders(std::index_sequence<I...>) {
  return {&decodeFields<std::variant_alternative_t<I, ServerMessage>>...};
}

constexpr std::array<Decoder, kKinds> kDecoders = makeDecoders(std::make_index_sequence<kKinds>());

std::string typeList() {
  std::string out;
  for (std::string_view t : kTypes) out += (out.empty() ? "" : ", ") + std::string(t);
  return out;
}

std::optional<std::size_t> kindOf(const nlohmann::json& type) {
  if (!type.is_string()) return std::nullopt;
  const auto& text = type.get_ref<const std::string&>();
  for (std::size_t i = 0; i < kTypes.size(); ++i)
    if (kTypes[i] == text) return i;
  return std::nullopt;
}

/// The message's "seq", when it reads as one (whatever else is wrong with the message).
std::optional<std::int64_t> seqOf(const nlohmann::json& json) {
  if (!json.is_object()) return std::nullopt;
  const auto it = json.find("seq");
  if (it == json.end()) return std::nullopt;
  Problems ignored;
  std::int64_t seq = 0;
  if (!detail::read(Value(*it, ignored), seq, detail::kSeq)) return std::nullopt;
  return seq;
}

}  // namespace

nlohmann::json encodeComment(const Comment& comment) {
  return detail::encode(comment);
}

Result<Comment> decodeComment(const nlohmann::json& json) {
  Problems problems;
  Comment comment;
  detail::read(Value(json, problems), comment);
  if (!problems.empty()) return problems.take();
  // The pin's own rules, as a comment message's.
  Result<CommentPin> pin = decodeCommentPin(encodeCommentPin(comment.pin));
  if (!pin) return prefixed(pin.problems(), "/pin");
  return comment;
}

const char* clientRoleName(ClientRole role) {
  return role == ClientRole::Edit ? "edit" : "view";
}

bool AckMessage::operator==(const AckMessage& other) const {
  const auto fitJson = [](const std::optional<FitReport>& report) {
    return report ? encodeFitReport(*report) : nlohmann::json();
  };
  return seq == other.seq && version == other.version && effect == other.effect &&
         skipped == other.skipped && fit.has_value() == other.fit.has_value() &&
         fitJson(fit) == fitJson(other.fit);
}

std::string encodeServerMessage(const ServerMessage& message) {
  return dumpJson(std::visit(
      [](const auto& m) {
        nlohmann::json out = detail::encode(m);
        out["type"] = std::string(m.kType);
        return out;
      },
      message));
}

namespace {

template <typename M>
std::string encodeWithTexts(
    const M& message,
    std::initializer_list<std::pair<std::string_view, std::string_view>> members) {
  nlohmann::json out = detail::encode(message);
  out["type"] = std::string(M::kType);
  for (const auto& [key, text] : members) out.erase(std::string(key));
  std::string text = dumpJson(out);  // an object with "type" at least: "{...}"
  text.pop_back();
  std::size_t size = text.size() + 1;
  for (const auto& [key, value] : members) size += key.size() + value.size() + 4;
  text.reserve(size);
  for (const auto& [key, value] : members) {
    text += ",\"";
    text += key;
    text += "\":";
    text += value;
  }
  text += '}';
  return text;
}

}  // namespace

std::string encodeServerMessage(const AckMessage& message, const OpTexts& texts) {
  return encodeWithTexts(message, {{"effect", texts.effect}});
}

std::string encodeServerMessage(const PeerOpMessage& message, const OpTexts& texts) {
  return encodeWithTexts(message, {{"op", texts.op}, {"effect", texts.effect}});
}

std::variant<ServerMessage, MessageError> decodeServerMessage(const nlohmann::json& json) {
  Problems problems;
  std::optional<ServerMessage> message;
  bool unknownType = false;
  {
    const Value root(json, problems);
    ObjectReader reader(root);
    if (reader.isObject()) {
      if (const std::optional<Value> type = reader.requiredMember("type")) {
        if (const std::optional<std::size_t> kind = kindOf(type->json())) {
          message = kDecoders[*kind](reader);
        } else {
          unknownType = type->json().is_string();
          type->fail("unknown message type; this version knows: " + typeList());
          reader.skipRest();
        }
      } else {
        reader.skipRest();
      }
    }
  }
  if (!problems.empty() || !message)
    return MessageError{unknownType ? "unknown-type" : "bad-message", problems.take(), seqOf(json)};
  return std::move(*message);
}

}  // namespace glint::protocol
