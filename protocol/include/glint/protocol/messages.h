// The WebSocket messages a client sends the server (docs/protocol.md, "WebSocket"): decoded here,
// at the edge, into plain structs, with every problem named by its JSON pointer, so the server's
// session code only ever sees well-typed values. The messages the server sends back are in
// server_messages.h.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "glint/core/document.h"
#include "glint/core/ops.h"
#include "glint/core/result.h"
#include "glint/core/types.h"
#include "glint/protocol/limits.h"

namespace glint::protocol {

/// Longest client name and presence tool name.
inline constexpr std::size_t kMaxClientName = limits::kMaxDisplayNameBytes;
inline constexpr std::size_t kMaxToolName = 32;
/// Frame sides a view may ask for (limits.h).
inline constexpr int kMinFrameSide = limits::kMinFrameSide;
inline constexpr int kMaxFrameSide = limits::kMaxFrameSide;

/// Longest author key a hello may carry.
inline constexpr std::size_t kMaxAuthorKey = 128;
/// The longest `drag` id an op message may carry (docs/protocol.md, "Drags").
inline constexpr std::size_t kMaxDragId = 64;

struct HelloMessage {
  int protocol = 0;
  std::string doc;
  std::string token;
  std::string name = "anonymous";
  /// "author_key": the secret that identifies the client's author across connections (the one
  /// a welcome's `author.key` issued to it earlier): 1 to kMaxAuthorKey characters, each of
  /// A-Z, a-z, 0-9, '_' and '-'. Unset: the client has none yet.
  std::optional<std::string> authorKey;
};

/// "set-name": the client's new display name, 1 to kMaxClientName bytes of valid UTF-8.
struct SetNameMessage {
  std::string name;
};

/// An op, undo or redo; `seq` is the client's own counter, echoed in ack and reject.
struct OpMessage {
  std::int64_t seq = 0;
  Op op;
  /// "drag": the id of the pointer drag this op is one step of (1 to kMaxDragId characters of
  /// A-Z, a-z, 0-9, '_' and '-'). Consecutive ops of one author with the same id are one undo
  /// step (docs/protocol.md, "Drags"). Unset: an op of its own.
  std::optional<std::string> drag;
};
struct UndoMessage {
  std::int64_t seq = 0;
  bool redo = false;
};
/// "restore": make the document as it was at `version` the current one, as a new version (one
/// set-document op by this client's author, answered and undone as an op is).
struct RestoreMessage {
  std::int64_t seq = 0;
  std::uint64_t version = 0;
};

/// A point of the model a comment is pinned to, as `pick` answers it (world space).
struct SurfacePoint {
  Vec3 position{0, 0, 0};  ///< "position"
  Vec3 normal{0, 0, 1};    ///< "normal": a direction (non-zero, finite; types.h)
  bool operator==(const SurfacePoint&) const = default;
};

/// Where a comment was written (docs/protocol.md, "Comments"): the light and the camera the
/// writer saw the look under, and optionally the point they meant.
struct CommentPin {
  /// "light": the light in the local frame (normal z, tangent x), as a view's `localLight`;
  /// a direction by core's rule (types.h).
  Vec3 light{0, 0, 1};
  Camera camera;  ///< "camera": the 3D view's orbit camera (yaw, pitch, distance, fovY)
  /// "point": a point of the model (a pick's position and normal); at most one of point, plane.
  std::optional<SurfacePoint> point;
  /// "plane": a point [x, y] on the sketching plane (the plane view's coordinates).
  std::optional<Vec2> plane;
  bool operator==(const CommentPin&) const = default;
};

/// "comment": a new comment on the document, pinned to `pin`, by the client's author. Refused
/// by `reject` (by seq); else every client, the sender too, gets `comment-added`.
struct CommentMessage {
  std::int64_t seq = 0;
  std::string text;  ///< "text": 1 to limits::kMaxCommentBytes bytes of UTF-8
  CommentPin pin;    ///< "pin"
};
/// "reply": a reply in the thread of comment `comment`; everyone gets `comment-updated`.
struct ReplyMessage {
  std::int64_t seq = 0;
  std::int64_t comment = 0;  ///< "comment": the comment's id
  std::string text;          ///< "text": as a comment's
};
/// "delete-comment": deletes comment `comment` and its thread: the client's author's own, or
/// any with the edit capability; everyone gets `comment-deleted`.
struct DeleteCommentMessage {
  std::int64_t seq = 0;
  std::int64_t comment = 0;  ///< "comment"
};
/// "resolve": resolves (`resolved` true) or reopens (false) comment `comment`; everyone gets
/// `comment-updated`.
struct ResolveMessage {
  std::int64_t seq = 0;
  std::int64_t comment = 0;  ///< "comment"
  bool resolved = true;      ///< "resolved"
};

enum class ViewKind { Model, Plane };
enum class FrameQuality { Auto, Lossy, Exact };
enum class LossyFormat { Webp, Jpeg };

struct ViewMessage {
  std::vector<ViewKind> views;
  int width = 512;
  int height = 512;
  std::optional<Camera> camera;
  std::optional<Vec3> light;
  Vec3 localLight{0, 0, 1};
  /// Plane view: half the width of the square shown, in plane units (1: the unit disk fills it).
  double planeExtent = 1.0;
  /// Plane view: its frames' side (square); unset: width x height, as the model view.
  std::optional<int> planeSize;
  FrameQuality quality = FrameQuality::Auto;
  LossyFormat format = LossyFormat::Webp;
  /// "ladder": while the light, the camera or a drag moves, frames may be drawn at 1/2, 1/3 or
  /// 1/4 of each side to hold the frame rate (docs/protocol.md, "Binary frames"); false: always
  /// full size.
  bool ladder = true;
  bool operator==(const ViewMessage&) const = default;
};

struct FollowMessage {
  std::optional<std::int64_t> client;  ///< unset: stop following
};

/// "present": the sender starts (`on` true) or stops (false) presenting (docs/protocol.md,
/// "Presenting"). Only a client with the edit capability may present, and one at a time.
struct PresentMessage {
  bool on = true;  ///< "on": required
};

enum class CursorArea { Plane, Model };
struct Cursor {
  CursorArea area = CursorArea::Plane;
  double x = 0;
  double y = 0;
  bool operator==(const Cursor&) const = default;
};
struct PresenceMessage {
  std::optional<Cursor> cursor;
  std::optional<int> config;
  std::string tool;
};

struct PickMessage {
  std::int64_t seq = 0;
  int x = 0;
  int y = 0;
};

struct PingMessage {
  double t = 0;
};

/// The blend weights of the keys for a light in the local frame (the light widget's readout).
struct WeightsMessage {
  std::int64_t seq = 0;
  Vec3 light{0, 0, 1};
};

using ClientMessage = std::variant<HelloMessage, OpMessage, UndoMessage, ViewMessage, FollowMessage,
                                   PresenceMessage, PickMessage, PingMessage, WeightsMessage,
                                   SetNameMessage, RestoreMessage, CommentMessage, ReplyMessage,
                                   ResolveMessage, DeleteCommentMessage, PresentMessage>;

/// A decode failure: `code` is "unknown-type" for a type this version does not know, else
/// "bad-message"; `seq` is set when the message carried a readable one (so an op's reject can
/// echo it).
struct MessageError {
  std::string code;
  std::vector<Problem> problems;
  std::optional<std::int64_t> seq;
};

/// Decodes one client message (already parsed JSON). Pointers are absolute ("/op/points/3").
std::variant<ClientMessage, MessageError> decodeClientMessage(const nlohmann::json& json);

/// Wire names of views: "model", "plane" (the client-message fuzz target re-encodes what it
/// decoded with these and encodeCamera, and checks the round trip).
const char* viewKindName(ViewKind kind);
/// A cursor as presence carries it (server_messages.cpp relays it).
nlohmann::json encodeCursor(const Cursor& cursor);
/// Decodes a Cursor object (the inverse of encodeCursor); pointers relative to it.
Result<Cursor> decodeCursor(const nlohmann::json& json);
/// A camera as documents and view messages carry it.
nlohmann::json encodeCamera(const Camera& camera);
/// A comment's pin as JSON (the form the store keeps and the messages carry), and back; the
/// decoder checks what a `comment` message's pin must satisfy (directions, at most one point),
/// pointers relative to the pin.
nlohmann::json encodeCommentPin(const CommentPin& pin);
Result<CommentPin> decodeCommentPin(const nlohmann::json& json);
/// Why `text` cannot be a comment's or reply's text (empty when it can): 1 to
/// limits::kMaxCommentBytes bytes of valid UTF-8, not only white space. Pointers are "".
std::vector<Problem> commentTextProblems(const std::string& text);

}  // namespace glint::protocol
