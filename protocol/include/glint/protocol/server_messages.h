// The WebSocket text messages the server sends a client (docs/protocol.md, "WebSocket"): one
// struct per message kind, each named on the wire by its `kType`, its fields listed once (in
// server_messages.cpp) for both encoding and decoding, as the client's messages are
// (messages.h). The server builds these structs and encodes them at the edge with
// encodeServerMessage; decodeServerMessage is the reading side, for tests, benches and clients
// written in C++.
//
// The wire form: a JSON object whose "type" is the struct's kType and whose other members are
// its fields, under the names given with each field below (snake_case where the wire has it).
// Optional fields (std::optional) are left out when empty, except where a field says it is
// written as null. Ids and versions are integers below 2^53, so JavaScript reads them exactly;
// a seq is echoed as the client sent it.
//
// Who gets what:
//   - to the client that sent a request: welcome (hello), ack and reject (op, undo, redo),
//     error (a message that could not be served), pick, weights, pong;
//   - to the document's other clients: joined, presence, and op (an edit by a client or over
//     REST; the editing client gets its ack instead);
//   - to every client of the document: left, name (the renamed client too), document, renamed,
//     version-named, version-unnamed, comment-added, comment-updated, comment-deleted.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "glint/core/document.h"
#include "glint/core/fit.h"
#include "glint/core/ops.h"
#include "glint/core/types.h"
#include "glint/protocol/codec.h"
#include "glint/protocol/messages.h"

namespace glint::protocol {

/// What a client's token lets it do: "edit" (change the document) or "view" (watch it).
enum class ClientRole { Edit, View };

/// "edit" or "view".
const char* clientRoleName(ClientRole role);

/// One client of the document, as a welcome lists the others.
struct ClientInfo {
  std::int64_t client = 0;  ///< "client": its connection id
  std::string name;         ///< "name": its display name
  ClientRole role = ClientRole::View;
  /// "following": the client whose view it follows; unset when it follows nobody.
  std::optional<std::int64_t> following;
  /// "author": its author's public id (never the key), once it has one.
  std::optional<std::string> author;
  /// "config": the key (configuration index) it has selected, once it said so.
  std::optional<int> config;
  bool operator==(const ClientInfo&) const = default;
};

/// welcome.limits: the limits this server holds a client to (docs/protocol.md, "Limits").
struct ServerLimits {
  std::uint64_t maxMessageBytes = 0;  ///< "max_message_bytes": the largest text message
  std::uint64_t maxStrokePoints = 0;  ///< "max_stroke_points": the most points of a stroke
  int maxClients = 0;                 ///< "max_clients": clients per document
  double opsPerSecond = 0;            ///< "ops_per_second": the sustained op rate per client
  double opsBurst = 0;                ///< "ops_burst": ops a client may send at once
  int maxFrameSide = 0;               ///< "max_frame_side": a view's widest side, in pixels
  bool operator==(const ServerLimits&) const = default;
};

/// welcome.author: the author identity issued to this client.
struct AuthorIdentity {
  /// "id": public; the others see it in joined, welcome.clients and op.author_id.
  std::string id;
  /// "key": secret, sent to this client only: a later hello's author_key names the same author
  /// again (its undo list, its ops).
  std::string key;
  bool operator==(const AuthorIdentity&) const = default;
};

/// "welcome": the answer to a hello that opened the document. Everything a client needs to
/// start: the document as it is now, who else is there, and the limits it must keep to. The
/// first message a client gets; the ops that follow are those after `version`.
struct WelcomeMessage {
  static constexpr std::string_view kType = "welcome";
  int protocol = kProtocolVersion;  ///< "protocol": the version the server speaks
  std::int64_t client = 0;          ///< "client": this connection's id
  ClientRole role = ClientRole::View;
  Document document;                ///< "document": as encodeDocument writes it
  std::uint64_t version = 0;        ///< "version": the document's version
  std::vector<ClientInfo> clients;  ///< "clients": the others, not this client
  ServerLimits limits;              ///< "limits"
  std::optional<AuthorIdentity> author;
  /// "selected": the key (configuration index) a new client starts on.
  std::optional<int> selected;
  /// "presenter": the client presenting now (docs/protocol.md, "Presenting"); unset when nobody
  /// presents. A joiner follows it by default: the client sends `follow` itself.
  std::optional<std::int64_t> presenter;
  bool operator==(const WelcomeMessage&) const = default;
};

/// "ack": the sender's op, undo or redo is committed (it survives a crash from now on).
struct AckMessage {
  static constexpr std::string_view kType = "ack";
  std::int64_t seq = 0;       ///< "seq": the request's, echoed
  std::uint64_t version = 0;  ///< "version": the document version the edit made
  /// "effect": what the edit set, as an op of plain data (core's effectOf); the client applies
  /// it to its copy of the document.
  Op effect;
  /// "fit": the fit report, after a sketch-fit.
  std::optional<FitReport> fit;
  /// "skipped": after an undo, the versions of this author's ops that it skipped because a
  /// later edit of someone else conflicts with them.
  std::optional<std::vector<std::uint64_t>> skipped;
  /// Equal fields; fit reports are compared by their JSON (FitReport has no operator==).
  bool operator==(const AckMessage&) const;
};

/// "reject": the sender's op, undo or redo was refused and changed nothing. `code` is one of the
/// error codes of docs/protocol.md ("invalid-op", "conflict", "rate-limited", ...); `message`
/// and `pointer` are its first problem.
struct RejectMessage {
  static constexpr std::string_view kType = "reject";
  std::int64_t seq = 0;  ///< "seq": the request's, echoed as it was sent
  std::string code;
  std::string message;
  std::string pointer;  ///< JSON pointer into the request ("" for the whole message)
  bool operator==(const RejectMessage&) const = default;
};

/// "error": a message other than an edit could not be served (bad JSON, an unknown type, no
/// hello yet, a bad view, ...); `message` and `pointer` are its first problem. Some codes close
/// the connection after it (docs/protocol.md, close codes).
struct ErrorMessage {
  static constexpr std::string_view kType = "error";
  std::string code;
  std::string message;
  std::string pointer;
  /// "seq": when the message answered carried a readable one (pick, weights, an oversized
  /// message whose seq came first).
  std::optional<std::int64_t> seq;
  /// "location": code "moved" only, where the document is served now (its WebSocket URL) when
  /// known.
  std::optional<std::string> location;
  bool operator==(const ErrorMessage&) const = default;
};

/// "op": someone else's edit, committed: sent to every client except the one that made it, in
/// version order.
struct PeerOpMessage {
  static constexpr std::string_view kType = "op";
  std::int64_t author = 0;  ///< "author": the editing client's id; -1 for an edit over REST
  std::string name;         ///< "name": the editor's display name
  /// "author_id": the editor's public author id.
  std::optional<std::string> authorId;
  std::uint64_t version = 0;  ///< "version": the version it made
  Op op;                      ///< "op": the op as applied (an undo: the inverse it applied)
  Op effect;                  ///< "effect": as in AckMessage
  bool undo = false;          ///< "undo": true when it undid or redid an op
  bool operator==(const PeerOpMessage&) const = default;
};

/// "joined": a client joined the document (sent to the others).
struct JoinedMessage {
  static constexpr std::string_view kType = "joined";
  std::int64_t client = 0;
  std::string name;
  ClientRole role = ClientRole::View;
  std::optional<std::string> author;  ///< "author": its public author id
  bool operator==(const JoinedMessage&) const = default;
};

/// "left": a client left the document (its connection closed).
struct LeftMessage {
  static constexpr std::string_view kType = "left";
  std::int64_t client = 0;
  std::string name;
  std::optional<ClientRole> role;
  bool operator==(const LeftMessage&) const = default;
};

/// "presenter": who presents now, sent to every client of the document (the presenter too) when
/// a presentation starts or ends; `client` unset: nobody presents (the presenter stopped or
/// left).
struct PresenterMessage {
  static constexpr std::string_view kType = "presenter";
  std::optional<std::int64_t> client;  ///< "client": the presenter
  bool operator==(const PresenterMessage&) const = default;
};

/// "job-finished": a render job (POST /api/jobs) of this document finished; sent only to the
/// clients that joined with the token that submitted it (a job is told to nobody else), so that
/// a pipeline holding a WebSocket need not poll GET /api/jobs/{id}.
struct JobFinishedMessage {
  static constexpr std::string_view kType = "job-finished";
  std::string id;      ///< "id": the job's
  std::string status;  ///< "status": "done" (its GET answered 2xx) or "failed"
  int httpStatus = 0;  ///< "http_status": the GET's status
  bool operator==(const JobFinishedMessage&) const = default;
};

/// "presence": another client's cursor, tool and selected key, as its presence message gave
/// them (sent to the others, at most 20 a second per client).
struct PeerPresenceMessage {
  static constexpr std::string_view kType = "presence";
  std::int64_t client = 0;
  std::string name;
  std::string tool;
  std::optional<Cursor> cursor;  ///< "cursor": always written; null when it has none
  std::optional<int> config;     ///< "config": always written; null when it has none
  bool operator==(const PeerPresenceMessage&) const = default;
};

/// "name": a client changed its display name (set-name); sent to every client of the document,
/// the one that changed it too.
struct NameMessage {
  static constexpr std::string_view kType = "name";
  std::int64_t client = 0;
  std::string name;  ///< "name": the new name
  bool operator==(const NameMessage&) const = default;
};

/// "document": the document was replaced (over REST): every client starts again from this one,
/// dropping its copy; undo lists end.
struct DocumentMessage {
  static constexpr std::string_view kType = "document";
  Document document;
  std::uint64_t version = 0;
  std::string reason;  ///< "reason": human-readable ("replaced by ann")
  bool operator==(const DocumentMessage&) const = default;
};

/// "renamed": the document itself was renamed.
struct RenamedMessage {
  static constexpr std::string_view kType = "renamed";
  std::string name;  ///< "name": the document's new name
  bool operator==(const RenamedMessage&) const = default;
};

/// "version-named": a version of the document was given a name (over REST: POST
/// /api/docs/{id}/named-versions); sent to every client of the document. No version is made.
struct VersionNamedMessage {
  static constexpr std::string_view kType = "version-named";
  std::string name;           ///< "name": unique in the document
  std::uint64_t version = 0;  ///< "version": the version it names
  std::string author;         ///< "author": the namer's author id (a REST token's: `t-...`)
  std::string authorName;     ///< "author_name": the namer's display name
  std::int64_t timeMs = 0;    ///< "time_ms": when, ms since the Unix epoch
  bool operator==(const VersionNamedMessage&) const = default;
};

/// "version-unnamed": a name was taken off a version (DELETE
/// /api/docs/{id}/named-versions/{name}); sent to every client of the document.
struct VersionUnnamedMessage {
  static constexpr std::string_view kType = "version-unnamed";
  std::string name;           ///< "name": the name that went
  std::uint64_t version = 0;  ///< "version": the version it named
  bool operator==(const VersionUnnamedMessage&) const = default;
};

/// Who did something to a comment, and when: an author's public id (a WebSocket client's `a-...`,
/// a REST token's `t-...`: assigned by the server, never taken from the request), the display
/// name they had then, and the time in ms since the Unix epoch.
struct CommentMark {
  std::string author;       ///< "author"
  std::string authorName;   ///< "author_name"
  std::int64_t timeMs = 0;  ///< "time_ms"
  bool operator==(const CommentMark&) const = default;
};

/// One reply in a comment's thread.
struct CommentReply {
  CommentMark by;    ///< "author", "author_name", "time_ms" (flat, beside "text")
  std::string text;  ///< "text"
  bool operator==(const CommentReply&) const = default;
};

/// A comment on a document (docs/protocol.md, "Comments"), as REST lists it and the comment
/// messages carry it.
struct Comment {
  std::int64_t id = 0;        ///< "id": unique in the server (the store numbers comments)
  std::uint64_t version = 0;  ///< "version": the document version it was written on
  CommentMark by;             ///< "author", "author_name", "time_ms" (flat)
  std::string text;           ///< "text"
  CommentPin pin;             ///< "pin": the light, camera and point it was written at
  bool resolved = false;      ///< "resolved"
  /// "resolution": who last resolved or reopened it, and when; unset while nobody has.
  std::optional<CommentMark> resolution;
  std::vector<CommentReply> replies;  ///< "replies": oldest first
  bool operator==(const Comment&) const = default;
};

/// "comment-added": a comment was written (a `comment` message or POST .../comments); sent to
/// every client of the document, the writer too. No document version is made.
struct CommentAddedMessage {
  static constexpr std::string_view kType = "comment-added";
  Comment comment;  ///< "comment"
  /// "seq": only in the copy the writer's own client gets, the seq of its `comment` message (so
  /// that every request it sends is answered by its seq: this, or a reject).
  std::optional<std::int64_t> seq;
  bool operator==(const CommentAddedMessage&) const = default;
};

/// "comment-updated": a reply was added, or the comment resolved or reopened: the comment as it
/// is now, to every client of the document.
struct CommentUpdatedMessage {
  static constexpr std::string_view kType = "comment-updated";
  Comment comment;                  ///< "comment"
  std::optional<std::int64_t> seq;  ///< "seq": as comment-added's (a `reply` or `resolve`)
  bool operator==(const CommentUpdatedMessage&) const = default;
};

/// "comment-deleted": comment `id` and its thread are gone; to every client of the document.
struct CommentDeletedMessage {
  static constexpr std::string_view kType = "comment-deleted";
  std::int64_t id = 0;              ///< "id"
  std::optional<std::int64_t> seq;  ///< "seq": as comment-added's (a `delete-comment`)
  bool operator==(const CommentDeletedMessage&) const = default;
};

/// Encodes a comment as REST lists it (the "comment" of the messages above), and decodes one
/// (an export bundle's `comments`): every field's type and range, at most
/// limits::kMaxCommentReplies replies, the pin as decodeCommentPin; pointers relative to the
/// comment. Texts are not judged here (commentTextProblems).
nlohmann::json encodeComment(const Comment& comment);
Result<Comment> decodeComment(const nlohmann::json& json);

/// What a picked pixel of the model view shows (its fields travel in the pick message itself).
struct PickHit {
  Vec3 position{0, 0, 0};       ///< "position": world space
  Vec3 normal{0, 0, 1};         ///< "normal": the shading frame's, world space
  Vec3 tangent{1, 0, 0};        ///< "tangent"
  int dominant = -1;            ///< "dominant": the configuration with the largest weight
  std::vector<double> weights;  ///< "weights": one per configuration
  Vec2 plane{0, 0};             ///< "plane": [x, y] on the sketch plane
  bool inside = false;          ///< "inside": within the highlight's curve
  Rgb color{0, 0, 0};           ///< "color": the blended colour layer, linear RGB
  double intensity = 0;         ///< "intensity": the blended intensity layer
  Rgb highlight{0, 0, 0};       ///< "highlight": the highlight's colour there, linear RGB
  bool operator==(const PickHit&) const = default;
};

/// "pick": the answer to a pick. On the wire "hit" is true or false; when true, the PickHit's
/// fields follow at the top level.
struct PickResultMessage {
  static constexpr std::string_view kType = "pick";
  std::int64_t seq = 0;
  std::optional<PickHit> hit;  ///< unset: the pixel shows no model
  /// "reason": why nothing could be picked, when it was not a plain miss ("outside the view",
  /// "send a view message first", a render error).
  std::optional<std::string> reason;
  bool operator==(const PickResultMessage&) const = default;
};

/// "weights": the answer to a weights request: the keys' blend weights for its light.
struct WeightsResultMessage {
  static constexpr std::string_view kType = "weights";
  std::int64_t seq = 0;
  std::uint64_t version = 0;    ///< "version": the document version they were computed on
  std::vector<double> weights;  ///< "weights": one per configuration
  int dominant = -1;            ///< "dominant": the largest weight's configuration; -1: none
  bool operator==(const WeightsResultMessage&) const = default;
};

/// "pong": the answer to a ping.
struct PongMessage {
  static constexpr std::string_view kType = "pong";
  double t = 0;         ///< "t": the ping's, echoed
  double serverMs = 0;  ///< "server_ms": the server's clock, ms since the Unix epoch
  bool operator==(const PongMessage&) const = default;
};

using ServerMessage =
    std::variant<WelcomeMessage, AckMessage, RejectMessage, ErrorMessage, PeerOpMessage,
                 JoinedMessage, LeftMessage, PeerPresenceMessage, NameMessage, DocumentMessage,
                 RenamedMessage, PickResultMessage, WeightsResultMessage, PongMessage,
                 VersionNamedMessage, VersionUnnamedMessage, CommentAddedMessage,
                 CommentUpdatedMessage, CommentDeletedMessage, PresenterMessage,
                 JobFinishedMessage>;

/// The message's JSON text, as the server sends it. Never throws on any content (strings that
/// are not valid UTF-8 are repaired by dumpJson), so it can run where nothing could answer.
std::string encodeServerMessage(const ServerMessage& message);

/// Op texts already at hand: dumpJson(encodeOp(op)) of a message's "op" and "effect", as a log
/// row holds them.
struct OpTexts {
  std::string_view op;
  std::string_view effect;
};
/// encodeServerMessage of an ack or op message whose op and effect are given as text: they are
/// spliced in, not encoded again (an import's op is 17 MB of base64, once in the log row, once
/// as the op and once as the effect of every client's message). The message's own `op` and
/// `effect` are ignored (leave them default). The text is the same JSON, members in another
/// order.
std::string encodeServerMessage(const AckMessage& message, const OpTexts& texts);
std::string encodeServerMessage(const PeerOpMessage& message, const OpTexts& texts);

/// Decodes one server message (already parsed JSON), as strictly as decodeClientMessage decodes
/// a client's: every problem named by its absolute JSON pointer, unknown fields included;
/// documents are validated as decodeDocument does. MessageError's `code` is "unknown-type" for a
/// type this version does not know, else "bad-message"; its `seq` is the message's "seq" when
/// that reads as an integer.
std::variant<ServerMessage, MessageError> decodeServerMessage(const nlohmann::json& json);

}  // namespace glint::protocol
