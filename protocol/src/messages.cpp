// Client WebSocket messages (messages.h), decoded with the same toolkit as documents and ops, so
// a message's problems read exactly like a document's: every one with its pointer.
#include "glint/protocol/messages.h"

#include <algorithm>
#include <array>
#include <string_view>
#include <utility>

#include <nlohmann/json.hpp>

#include "glint/protocol/codec.h"
#include "json_reader.h"
#include "json_writer.h"
#include "schema.h"

namespace glint::protocol {
namespace detail {

template <>
struct EnumNames<ViewKind> {
  static constexpr std::array kValues{std::pair{ViewKind::Model, std::string_view("model")},
                                      std::pair{ViewKind::Plane, std::string_view("plane")}};
};
template <>
struct EnumNames<FrameQuality> {
  static constexpr std::array kValues{std::pair{FrameQuality::Auto, std::string_view("auto")},
                                      std::pair{FrameQuality::Lossy, std::string_view("lossy")},
                                      std::pair{FrameQuality::Exact, std::string_view("exact")}};
};
template <>
struct EnumNames<LossyFormat> {
  static constexpr std::array kValues{std::pair{LossyFormat::Webp, std::string_view("webp")},
                                      std::pair{LossyFormat::Jpeg, std::string_view("jpeg")}};
};
template <>
struct EnumNames<CursorArea> {
  static constexpr std::array kValues{std::pair{CursorArea::Plane, std::string_view("plane")},
                                      std::pair{CursorArea::Model, std::string_view("model")}};
};

/// Sequence numbers and client ids: JavaScript-safe non-negative integers.
inline constexpr IntRange kWireInteger{0, (1LL << 53) - 1};
inline constexpr IntRange kFrameSide{kMinFrameSide, kMaxFrameSide};
inline constexpr IntRange kPixel{0, kMaxFrameSide - 1};
inline constexpr MaxItems kMaxViews{2};

template <typename Io>
void describe(Io& io, Like<Cursor> auto& c) {
  io.required("area", c.area);
  io.required("x", c.x);
  io.required("y", c.y);
}

template <typename Io>
void describe(Io& io, Like<ViewMessage> auto& m) {
  io.required("views", m.views, kMaxViews);
  io.optional("width", m.width, kFrameSide);
  io.optional("height", m.height, kFrameSide);
  io.optional("camera", m.camera);
  io.optional("light", m.light);
  io.optional("localLight", m.localLight);
  io.optional("planeExtent", m.planeExtent);
  io.optional("planeSize", m.planeSize, kFrameSide);
  io.optional("quality", m.quality);
  io.optional("format", m.format);
  io.optional("ladder", m.ladder);
}

/// A string field of at most `max` characters (bytes of UTF-8).
bool readBounded(ObjectReader& reader, std::string_view key, std::string& out, std::size_t max,
                 bool required) {
  const std::optional<Value> member =
      required ? reader.requiredMember(key) : reader.optionalMember(key);
  if (!member) return !required;
  if (!read(*member, out)) return false;
  if (out.size() > max) {
    member->fail("must be at most " + std::to_string(max) + " bytes long (UTF-8)");
    return false;
  }
  return true;
}

/// An optional id of 1 to `max` characters of A-Z, a-z, 0-9, '_' and '-' (nothing that needs
/// escaping in a log line or a URL): "author_key", an op's "drag".
void readPlainId(ObjectReader& reader, std::string_view key, std::size_t max,
                 std::optional<std::string>& out) {
  const std::optional<Value> member = reader.optionalMember(key);
  if (!member) return;
  std::string id;
  if (!read(*member, id)) return;
  const auto allowed = [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '-';
  };
  if (id.empty() || id.size() > max) {
    member->fail("must be between 1 and " + std::to_string(max) + " characters long");
  } else if (!std::all_of(id.begin(), id.end(), allowed)) {
    member->fail("must hold only the characters A-Z, a-z, 0-9, _ and -");
  } else {
    out = std::move(id);
  }
}

/// "author_key": 1 to kMaxAuthorKey characters (what a welcome issues).
void readAuthorKey(ObjectReader& reader, std::optional<std::string>& out) {
  readPlainId(reader, "author_key", kMaxAuthorKey, out);
}

/// A display name: 1 to kMaxClientName bytes of valid UTF-8.
void readDisplayName(ObjectReader& reader, std::string_view key, std::string& out) {
  const std::optional<Value> member = reader.requiredMember(key);
  if (!member) return;
  std::string name;
  if (!read(*member, name)) return;
  if (name.empty() || name.size() > kMaxClientName) {
    member->fail("must be between 1 and " + std::to_string(kMaxClientName) + " bytes long (UTF-8)");
  } else if (toValidUtf8(name) != name) {
    // parseJson admits only UTF-8; this catches JSON built in C++ from raw bytes.
    member->fail("must be valid UTF-8");
  } else {
    out = std::move(name);
  }
}

std::int64_t asInt64(std::uint64_t v) {
  return static_cast<std::int64_t>(v);
}

}  // namespace detail

namespace {

using detail::ObjectReader;
using detail::Problems;
using detail::Value;

constexpr std::array<std::string_view, 17> kTypes{
    "hello",    "op",    "undo",    "redo",    "view",          "follow",
    "presence", "pick",  "ping",    "weights", "set-name",      "restore",
    "comment",  "reply", "resolve", "present", "delete-comment"};

std::string typeList() {
  std::string out;
  for (std::string_view t : kTypes) out += (out.empty() ? "" : ", ") + std::string(t);
  return out;
}

void checkDirection(Problems& problems, const std::string& pointer, Vec3 direction) {
  if (const char* problem = directionProblem(direction)) problems.add(pointer, problem);
}

/// A pin's own rules beyond its fields' types: its directions, and one point at most.
void checkPin(Problems& problems, const std::string& pointer, const CommentPin& pin) {
  checkDirection(problems, pointer + "/light", pin.light);
  if (pin.point) checkDirection(problems, pointer + "/point/normal", pin.point->normal);
  if (pin.point && pin.plane)
    problems.add(pointer + "/plane",
                 "a comment is pinned to a point of the model or one of the plane, not both");
}

/// A comment's or a reply's "text" (commentTextProblems).
void readCommentText(ObjectReader& reader, Problems& problems, std::string& out) {
  const std::optional<Value> member = reader.requiredMember("text");
  if (!member || !read(*member, out)) return;
  for (const Problem& p : commentTextProblems(out)) problems.add("/text", p.message);
}

/// Reads the fields of a message of type `type` (known to be one of kTypes).
ClientMessage readFields(std::string_view type, ObjectReader& r, Problems& problems,
                         std::optional<std::int64_t>& seq) {
  using namespace detail;
  auto readSeq = [&]() {
    std::uint64_t s = 0;
    if (r.required("seq", s, kWireInteger)) seq = asInt64(s);
    return seq.value_or(0);
  };
  if (type == "hello") {
    HelloMessage m;
    r.required("protocol", m.protocol, IntRange{0, 1 << 30});
    readBounded(r, "doc", m.doc, 128, true);
    readBounded(r, "token", m.token, 128, true);
    readBounded(r, "name", m.name, kMaxClientName, false);
    readAuthorKey(r, m.authorKey);
    return m;
  }
  if (type == "set-name") {
    SetNameMessage m;
    readDisplayName(r, "name", m.name);
    return m;
  }
  if (type == "op") {
    OpMessage m;
    m.seq = readSeq();
    if (const std::optional<Value> op = r.requiredMember("op")) {
      Result<Op> decoded = decodeOp(op->json());
      if (decoded) {
        m.op = std::move(decoded.value());
      } else {
        for (const Problem& p : prefixed(decoded.problems(), "/op"))
          problems.add(p.pointer, p.message);
      }
    }
    readPlainId(r, "drag", kMaxDragId, m.drag);
    return m;
  }
  if (type == "undo" || type == "redo") {
    UndoMessage m;
    m.seq = readSeq();
    m.redo = type == "redo";
    return m;
  }
  if (type == "restore") {
    RestoreMessage m;
    m.seq = readSeq();
    r.required("version", m.version, kDocumentVersion);
    return m;
  }
  if (type == "comment") {
    CommentMessage m;
    m.seq = readSeq();
    readCommentText(r, problems, m.text);
    if (r.required("pin", m.pin) && problems.empty()) checkPin(problems, "/pin", m.pin);
    return m;
  }
  if (type == "reply" || type == "resolve" || type == "delete-comment") {
    std::int64_t seqRead = readSeq();
    std::uint64_t comment = 0;
    r.required("comment", comment, kWireInteger);
    if (type == "reply") {
      ReplyMessage m{seqRead, asInt64(comment), {}};
      readCommentText(r, problems, m.text);
      return m;
    }
    if (type == "delete-comment") return DeleteCommentMessage{seqRead, asInt64(comment)};
    ResolveMessage m{seqRead, asInt64(comment), true};
    r.required("resolved", m.resolved);
    return m;
  }
  if (type == "view") {
    ViewMessage m;
    describe(r, m);
    // Directions follow core's one rule (types.h), checked here for every path that decodes a
    // view: WebSocket views, REST picks and renders.
    if (problems.empty() && m.light) checkDirection(problems, "/light", *m.light);
    if (problems.empty()) checkDirection(problems, "/localLight", m.localLight);
    return m;
  }
  if (type == "follow") {
    FollowMessage m;
    std::uint64_t client = 0;
    if (r.optionalMember("client")) {
      if (r.optional("client", client, kWireInteger)) m.client = asInt64(client);
    }
    return m;
  }
  if (type == "present") {
    PresentMessage m;
    r.required("on", m.on);
    return m;
  }
  if (type == "presence") {
    PresenceMessage m;
    r.optional("cursor", m.cursor);
    r.optional("config", m.config, kConfigIndex);
    readBounded(r, "tool", m.tool, kMaxToolName, false);
    return m;
  }
  if (type == "pick") {
    PickMessage m;
    m.seq = readSeq();
    r.required("x", m.x, kPixel);
    r.required("y", m.y, kPixel);
    return m;
  }
  if (type == "weights") {
    WeightsMessage m;
    m.seq = readSeq();
    if (r.required("light", m.light)) checkDirection(problems, "/light", m.light);
    return m;
  }
  PingMessage m;
  r.required("t", m.t);
  return m;
}

}  // namespace

std::variant<ClientMessage, MessageError> decodeClientMessage(const nlohmann::json& json) {
  Problems problems;
  std::optional<ClientMessage> message;
  std::optional<std::int64_t> seq;
  bool unknownType = false;
  {
    const Value root(json, problems);
    ObjectReader reader(root);
    if (reader.isObject()) {
      std::string type;
      if (const std::optional<Value> t = reader.requiredMember("type")) {
        bool known = false;
        if (t->json().is_string()) {
          type = t->json().get<std::string>();
          for (std::string_view k : kTypes) known = known || k == type;
        }
        if (known) {
          message = readFields(type, reader, problems, seq);
        } else {
          unknownType = t->json().is_string();
          t->fail("unknown message type; this server knows: " + typeList());
          reader.skipRest();
        }
      } else {
        reader.skipRest();
      }
    }
  }
  if (!problems.empty() || !message)
    return MessageError{unknownType ? "unknown-type" : "bad-message", problems.take(), seq};
  return std::move(*message);
}

const char* viewKindName(ViewKind kind) {
  return kind == ViewKind::Model ? "model" : "plane";
}

nlohmann::json encodeCursor(const Cursor& cursor) {
  return detail::encode(cursor);
}

Result<Cursor> decodeCursor(const nlohmann::json& json) {
  Problems problems;
  Cursor cursor;
  detail::read(Value(json, problems), cursor);
  if (!problems.empty()) return problems.take();
  return cursor;
}

nlohmann::json encodeCamera(const Camera& camera) {
  return detail::encode(camera);
}

nlohmann::json encodeCommentPin(const CommentPin& pin) {
  return detail::encode(pin);
}

Result<CommentPin> decodeCommentPin(const nlohmann::json& json) {
  Problems problems;
  CommentPin pin;
  detail::read(Value(json, problems), pin);
  if (problems.empty()) checkPin(problems, "", pin);
  if (!problems.empty()) return problems.take();
  return pin;
}

std::vector<Problem> commentTextProblems(const std::string& text) {
  constexpr std::size_t kMost = limits::kMaxCommentBytes;
  if (text.size() > kMost)
    return {{"", "must be at most " + std::to_string(kMost) + " bytes long (UTF-8), not " +
                     std::to_string(text.size())}};
  if (toValidUtf8(text) != text) return {{"", "must be valid UTF-8"}};
  const bool blank = std::all_of(text.begin(), text.end(), [](char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r';
  });
  if (blank) return {{"", "must not be empty (or only white space)"}};
  return {};
}

}  // namespace glint::protocol
