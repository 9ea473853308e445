// libFuzzer target: WebSocket text messages, exactly as ws_server.cpp's handleText takes them.
//
// Feeds: the input as text to protocol::parseJson, then protocol::decodeClientMessage.
// Checks: nothing crashes, leaks or trips ASan/UBSan; on failure the reply the server sends
// (an "error" with the code, message and pointer of the first problem, or a "reject" carrying
// the seq of an op, undo or redo) serialises as the server serialises it and reads back as JSON
// (a WebSocket text frame of the two bytes c3 a9 used to kill the server here: the parse error
// quoted half a UTF-8 character and dump() threw); on success the message, written back as JSON
// by the wire format of docs/protocol.md (encodeMessage below), decodes, as a value and through
// its text, to an equal message, and encodes to the same JSON again. The same JSON is also read
// as a server message (decodeServerMessage, what a C++ client does with the server's text): a
// failure carries problems, and a message it accepts encodes to text that decodes to an equal
// message and encodes to the same text again.
#include <cstddef>
#include <cstdint>
#include <string>
#include <variant>

#include <nlohmann/json.hpp>

#include "fuzz_util.h"
#include "glint/protocol/codec.h"
#include "glint/protocol/messages.h"
#include "glint/protocol/server_messages.h"

using glint::Result;
using nlohmann::json;
namespace protocol = glint::protocol;
namespace fuzz = glint::fuzz;

namespace {

json vec3(const glint::Vec3& v) {
  return {v.x, v.y, v.z};
}

const char* qualityName(protocol::FrameQuality q) {
  switch (q) {
    case protocol::FrameQuality::Auto:
      return "auto";
    case protocol::FrameQuality::Lossy:
      return "lossy";
    case protocol::FrameQuality::Exact:
      return "exact";
  }
  return "?";
}

/// A client message as a client writes it (docs/protocol.md, "WebSocket"); every field that the
/// decoder gives a value is written, optional ones only when set.
json encodeMessage(const protocol::ClientMessage& message) {
  struct Encoder {
    json operator()(const protocol::HelloMessage& m) const {
      json out = {{"type", "hello"},
                  {"protocol", m.protocol},
                  {"doc", m.doc},
                  {"token", m.token},
                  {"name", m.name}};
      if (m.authorKey) out["author_key"] = *m.authorKey;
      return out;
    }
    json operator()(const protocol::OpMessage& m) const {
      json out = {{"type", "op"}, {"seq", m.seq}, {"op", protocol::encodeOp(m.op)}};
      if (m.drag) out["drag"] = *m.drag;
      return out;
    }
    json operator()(const protocol::UndoMessage& m) const {
      return {{"type", m.redo ? "redo" : "undo"}, {"seq", m.seq}};
    }
    json operator()(const protocol::ViewMessage& m) const {
      json views = json::array();
      for (protocol::ViewKind k : m.views) views.push_back(protocol::viewKindName(k));
      json out = {{"type", "view"},
                  {"views", std::move(views)},
                  {"width", m.width},
                  {"height", m.height},
                  {"localLight", vec3(m.localLight)},
                  {"planeExtent", m.planeExtent},
                  {"quality", qualityName(m.quality)},
                  {"format", m.format == protocol::LossyFormat::Webp ? "webp" : "jpeg"},
                  {"ladder", m.ladder}};
      if (m.camera) out["camera"] = protocol::encodeCamera(*m.camera);
      if (m.light) out["light"] = vec3(*m.light);
      if (m.planeSize) out["planeSize"] = *m.planeSize;
      return out;
    }
    json operator()(const protocol::FollowMessage& m) const {
      json out = {{"type", "follow"}};
      if (m.client) out["client"] = *m.client;
      return out;
    }
    json operator()(const protocol::PresenceMessage& m) const {
      json out = {{"type", "presence"}, {"tool", m.tool}};
      if (m.cursor) out["cursor"] = protocol::encodeCursor(*m.cursor);
      if (m.config) out["config"] = *m.config;
      return out;
    }
    json operator()(const protocol::PickMessage& m) const {
      return {{"type", "pick"}, {"seq", m.seq}, {"x", m.x}, {"y", m.y}};
    }
    json operator()(const protocol::PingMessage& m) const { return {{"type", "ping"}, {"t", m.t}}; }
    json operator()(const protocol::WeightsMessage& m) const {
      return {{"type", "weights"}, {"seq", m.seq}, {"light", vec3(m.light)}};
    }
    json operator()(const protocol::SetNameMessage& m) const {
      return {{"type", "set-name"}, {"name", m.name}};
    }
    json operator()(const protocol::RestoreMessage& m) const {
      return {{"type", "restore"}, {"seq", m.seq}, {"version", m.version}};
    }
    json operator()(const protocol::CommentMessage& m) const {
      return {{"type", "comment"},
              {"seq", m.seq},
              {"text", m.text},
              {"pin", protocol::encodeCommentPin(m.pin)}};
    }
    json operator()(const protocol::ReplyMessage& m) const {
      return {{"type", "reply"}, {"seq", m.seq}, {"comment", m.comment}, {"text", m.text}};
    }
    json operator()(const protocol::DeleteCommentMessage& m) const {
      return {{"type", "delete-comment"}, {"seq", m.seq}, {"comment", m.comment}};
    }
    json operator()(const protocol::ResolveMessage& m) const {
      return {
          {"type", "resolve"}, {"seq", m.seq}, {"comment", m.comment}, {"resolved", m.resolved}};
    }
    json operator()(const protocol::PresentMessage& m) const {
      return {{"type", "present"}, {"on", m.on}};
    }
  };
  return std::visit(Encoder{}, message);
}

bool same(const protocol::ClientMessage& a, const protocol::ClientMessage& b) {
  if (a.index() != b.index()) return false;
  struct Compare {
    const protocol::ClientMessage& other;
    bool operator()(const protocol::HelloMessage& m) const {
      const auto& o = std::get<protocol::HelloMessage>(other);
      return m.protocol == o.protocol && m.doc == o.doc && m.token == o.token && m.name == o.name &&
             m.authorKey == o.authorKey;
    }
    bool operator()(const protocol::OpMessage& m) const {
      const auto& o = std::get<protocol::OpMessage>(other);
      return m.seq == o.seq && m.op == o.op && m.drag == o.drag;
    }
    bool operator()(const protocol::UndoMessage& m) const {
      const auto& o = std::get<protocol::UndoMessage>(other);
      return m.seq == o.seq && m.redo == o.redo;
    }
    bool operator()(const protocol::ViewMessage& m) const {
      return m == std::get<protocol::ViewMessage>(other);
    }
    bool operator()(const protocol::FollowMessage& m) const {
      return m.client == std::get<protocol::FollowMessage>(other).client;
    }
    bool operator()(const protocol::PresenceMessage& m) const {
      const auto& o = std::get<protocol::PresenceMessage>(other);
      return m.cursor == o.cursor && m.config == o.config && m.tool == o.tool;
    }
    bool operator()(const protocol::PickMessage& m) const {
      const auto& o = std::get<protocol::PickMessage>(other);
      return m.seq == o.seq && m.x == o.x && m.y == o.y;
    }
    bool operator()(const protocol::PingMessage& m) const {
      return m.t == std::get<protocol::PingMessage>(other).t;
    }
    bool operator()(const protocol::WeightsMessage& m) const {
      const auto& o = std::get<protocol::WeightsMessage>(other);
      return m.seq == o.seq && m.light == o.light;
    }
    bool operator()(const protocol::SetNameMessage& m) const {
      return m.name == std::get<protocol::SetNameMessage>(other).name;
    }
    bool operator()(const protocol::RestoreMessage& m) const {
      const auto& o = std::get<protocol::RestoreMessage>(other);
      return m.seq == o.seq && m.version == o.version;
    }
    bool operator()(const protocol::CommentMessage& m) const {
      const auto& o = std::get<protocol::CommentMessage>(other);
      return m.seq == o.seq && m.text == o.text && m.pin == o.pin;
    }
    bool operator()(const protocol::ReplyMessage& m) const {
      const auto& o = std::get<protocol::ReplyMessage>(other);
      return m.seq == o.seq && m.comment == o.comment && m.text == o.text;
    }
    bool operator()(const protocol::DeleteCommentMessage& m) const {
      const auto& o = std::get<protocol::DeleteCommentMessage>(other);
      return m.seq == o.seq && m.comment == o.comment;
    }
    bool operator()(const protocol::ResolveMessage& m) const {
      const auto& o = std::get<protocol::ResolveMessage>(other);
      return m.seq == o.seq && m.comment == o.comment && m.resolved == o.resolved;
    }
    bool operator()(const protocol::PresentMessage& m) const {
      return m.on == std::get<protocol::PresentMessage>(other).on;
    }
  };
  return std::visit(Compare{b}, a);
}

std::string problemsOf(const std::variant<protocol::ClientMessage, protocol::MessageError>& d) {
  if (const auto* e = std::get_if<protocol::MessageError>(&d))
    return e->code + ":\n" + fuzz::show(e->problems);
  return "";
}

/// The JSON read as a message of the server's (server_messages.h).
void checkServerMessage(const json& j) {
  auto decoded = protocol::decodeServerMessage(j);
  if (auto* error = std::get_if<protocol::MessageError>(&decoded)) {
    GLINT_FUZZ_CHECK(!error->problems.empty(), "a server message error without a problem");
    GLINT_FUZZ_CHECK(error->code == "bad-message" || error->code == "unknown-type",
                     "unexpected server message error code " + error->code);
    return;
  }
  const protocol::ServerMessage& message = std::get<protocol::ServerMessage>(decoded);
  const std::string text = protocol::encodeServerMessage(message);
  Result<json> reparsed = protocol::parseJson(text);
  GLINT_FUZZ_CHECK(reparsed.ok(), "the server message's text does not parse: " + reparsed.error());
  auto again = protocol::decodeServerMessage(reparsed.value());
  GLINT_FUZZ_CHECK(std::holds_alternative<protocol::ServerMessage>(again),
                   "the encoded server message does not decode:\n" + text + "\n" +
                       fuzz::show(std::get<protocol::MessageError>(again).problems));
  const protocol::ServerMessage& second = std::get<protocol::ServerMessage>(again);
  GLINT_FUZZ_CHECK(second == message, "decode(encode(server message)) != message:\n" + text);
  GLINT_FUZZ_CHECK(protocol::encodeServerMessage(second) == text,
                   "encode(decode(encode(server message))) != encode(server message):\n" + text);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Result<json> parsed = protocol::parseJson(fuzz::asText(data, size));
  if (!parsed) {
    fuzz::errorReply("error", "bad-json", parsed.problems());
    return 0;
  }
  checkServerMessage(parsed.value());
  auto decoded = protocol::decodeClientMessage(parsed.value());
  if (auto* error = std::get_if<protocol::MessageError>(&decoded)) {
    GLINT_FUZZ_CHECK(!error->problems.empty(), "a message error without a problem");
    GLINT_FUZZ_CHECK(error->code == "bad-message" || error->code == "unknown-type",
                     "unexpected error code " + error->code);
    // As ws_server.cpp's handleText: an op, undo or redo with a readable seq gets a reject.
    const json& j = parsed.value();
    const bool isEdit = j.is_object() && j.contains("type") && j["type"].is_string() &&
                        (j["type"] == "op" || j["type"] == "undo" || j["type"] == "redo");
    if (isEdit && error->seq)
      fuzz::errorReply("reject", error->code, error->problems, *error->seq);
    else
      fuzz::errorReply("error", error->code, error->problems);
    return 0;
  }
  const protocol::ClientMessage& message = std::get<protocol::ClientMessage>(decoded);

  const json encoded = encodeMessage(message);
  auto again = protocol::decodeClientMessage(encoded);
  GLINT_FUZZ_CHECK(
      std::holds_alternative<protocol::ClientMessage>(again),
      "the encoded message does not decode: " + problemsOf(again) + encoded.dump(-1, ' ', true));
  const auto& second = std::get<protocol::ClientMessage>(again);
  GLINT_FUZZ_CHECK(same(second, message),
                   "decode(encode(message)) != message; " + encoded.dump(-1, ' ', true));
  GLINT_FUZZ_CHECK(encodeMessage(second) == encoded,
                   "encode(decode(encode(message))) != encode(message)");
  const std::string text = fuzz::serverDump(encoded);
  Result<json> reparsed = protocol::parseJson(text);
  GLINT_FUZZ_CHECK(reparsed.ok(), "the message's text does not parse: " + reparsed.error());
  auto fromText = protocol::decodeClientMessage(reparsed.value());
  GLINT_FUZZ_CHECK(std::holds_alternative<protocol::ClientMessage>(fromText) &&
                       same(std::get<protocol::ClientMessage>(fromText), message),
                   "the message's text does not decode to the same message:\n" + text);
  return 0;
}
