// Live documents: each one an actor (Session) that owns its Document, and the Hub, the registry
// that loads, creates, finds and evicts them.
//
// The actor. A Session's state (the document, the undo lists, the clients) belongs to its
// mailbox: every command (a client joining, an op, an undo, a REST batch, a rename) is queued
// with `post` from any thread and runs later on a thread of the actor pool (TaskRunner), one at a
// time and in the order posted, never on an I/O thread. Commands answer by events: what a
// client must hear (welcome, ack, reject, op, joined, ...) goes to its ClientSink, which queues
// on its own connection and never blocks; REST handlers, which must answer their request, wait
// for a reply with `call`. So no socket waits for a fit, a commit or an fsync, and one document's
// work never delays another's beyond sharing the pool's threads.
//
// Group commit. Ops that wait in the mailbox together are applied one by one (each validated,
// applied, its inverse and effect kept), then committed in one transaction (one fsync), then
// published: the senders' acks and everyone's op messages, in version order. A failed commit
// restores the document exactly (the inverses in reverse) and rejects them all with `storage`;
// nothing unacknowledged is ever visible. Other commands first commit what is waiting.
//
// Lanes. A command whose payload is large (an import's whole layer, a configuration added with
// its layers: kHeavyPayloadBytes) runs on the actor's heavy lane, a pool of background threads
// that yield to frames (task_runner.h), so that encoding, hashing and packing its megabytes
// leaves the cores to other documents' small ops and frames. It is the same actor: one mailbox, its
// commands in the order posted, never two at once; a drain runs the commands at the front of the
// mailbox that belong to its lane and hands the actor over to the other lane's pool when the next
// one does not.
//
// Identity. Undo, redo and authorship are keyed by the author id (publicIdOf of the author key a
// client holds, or of the REST token), never by the display name, which anyone may choose.
//
// No socket or GL type appears here.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "glint/core/document.h"
#include "glint/core/fit.h"
#include "glint/core/ops.h"
#include "glint/core/result.h"
#include "glint/protocol/limits.h"
#include "glint/protocol/server_messages.h"
#include "glint/server/document_events.h"
#include "glint/server/footprint.h"
#include "glint/server/store.h"
#include "glint/server/task_runner.h"

namespace glint::server {

enum class Role { None, View, Edit };
const char* roleName(Role role);

/// Which token opened a document: a document's own edit or view token, or the server's owner
/// token (which acts as every document's edit token).
enum class Grant { None, Owner, Edit, View };
Role roleOf(Grant grant);

/// The server's limits (docs/protocol.md, "Limits"), each by default the one of the limits table
/// (protocol/limits.h); tests and `glint serve` flags may set some otherwise.
struct Limits {
  std::size_t maxMessageBytes = protocol::limits::kMaxMessageBytes;
  std::size_t maxStrokePoints = protocol::limits::kMaxServedStrokePoints;
  int maxClientsPerDocument = 8;
  double opsPerSecond = 100;
  double opsBurst = 200;
  int maxFrameSide = protocol::limits::kMaxFrameSide;
  std::size_t maxRestBodyBytes = protocol::limits::kMaxRestBodyBytes;
  int maxImageSide = protocol::limits::kMaxImageSide;
  std::size_t maxBatchOps = protocol::limits::kMaxBatchOps;
  /// POST /api/fit: a stroke of maxStrokePoints points written out in full is about 5 MB.
  std::size_t maxFitBodyBytes = protocol::limits::kMaxFitBodyBytes;
  /// An uploaded OBJ: its bytes, and what it may hold once parsed (about 100 bytes a triangle on
  /// the CPU and the GPU together).
  std::size_t maxObjBytes = protocol::limits::kMaxObjBytes;
  std::size_t maxObjTriangles = 1'000'000;
  std::size_t maxObjVertices = 1'000'000;
  /// JSON values (numbers, strings, arrays, objects) one message or body may hold: a 100,000-point
  /// stroke is 300,001. Checked while parsing, so a tree never outgrows it.
  std::size_t maxJsonValues = protocol::limits::kMaxJsonValues;
  /// A document's layers: its configurations times layerSize^2 texels (4 of 1024^2, 16 of 512^2;
  /// 16 bytes each in memory, colour and intensity). Checked on creation, replacement and every
  /// add-configuration.
  std::int64_t maxLayerTexels = protocol::limits::kMaxLayerTexels;
};

/// Who made a change: `id` keys undo, redo and authorship (an author key's public id, or a REST
/// token's); `name` is for display only.
struct Author {
  std::string id;
  std::string name;
  Author() = default;
  Author(std::string authorId, std::string displayName)
      : id(std::move(authorId)), name(std::move(displayName)) {}
  /// Tests and tools where the id is also the name.
  Author(const char* idAndName) : id(idAndName), name(idAndName) {}
  Author(const std::string& idAndName) : id(idAndName), name(idAndName) {}
};

/// What a Session tells a client. Implementations queue and return at once; they may be called
/// from any thread.
class ClientSink {
 public:
  virtual ~ClientSink() = default;
  virtual void sendText(std::shared_ptr<const std::string> text) = 0;
  /// A frame for view 0 (model) or 1 (plane): replaces a frame of that view that still waits.
  virtual void sendFrame(int view, std::shared_ptr<const std::vector<std::uint8_t>> frame) = 0;
  /// True when no frame of that view waits to be sent (the renderer skips views nobody can take).
  virtual bool frameSlotFree(int view) const = 0;
  /// Closes the connection with a WebSocket close code.
  virtual void close(int code, std::string reason) = 0;
};

/// Which of an actor's pools runs a command (Lanes, above).
enum class Lane { Normal, Heavy };
/// A command whose ops hold at least this many bytes of payload runs on the heavy lane.
inline constexpr std::size_t kHeavyPayloadBytes = std::size_t{1} << 20;
inline Lane laneFor(std::size_t payloadBytes) {
  return payloadBytes >= kHeavyPayloadBytes ? Lane::Heavy : Lane::Normal;
}

/// The error code of a REST write whose If-Match names another version than the document's
/// (HTTP 412 Precondition Failed).
inline constexpr const char* kPreconditionFailed = "precondition-failed";

/// A write's precondition on the document's version (REST If-Match): none, or that the version
/// be one of `anyOf`. Checked on the actor, with nothing staged before it, so that no other edit
/// can come between the check and the write.
struct VersionPrecondition {
  std::optional<std::vector<std::uint64_t>> anyOf;
  bool holds(std::uint64_t version) const;
  /// The problem a write refused at `version` answers.
  std::vector<Problem> problemsAt(std::uint64_t version) const;
};

/// How an op, undo or redo went.
struct OpOutcome {
  bool ok = false;
  std::uint64_t version = 0;           ///< after the op (ok)
  std::optional<FitReport> fit;        ///< sketch-fit
  std::optional<Op> effect;            ///< what the op set, as data (core's effectOf), when ok
  std::vector<std::uint64_t> skipped;  ///< undo/redo: versions of the author's ops passed over
  std::string code;                    ///< error code (docs/protocol.md), when !ok
  std::vector<Problem> problems;       ///< when !ok
};

/// How naming a version, or taking a name off one, went.
struct NameOutcome {
  bool ok = false;
  NamedVersion named;             ///< the name as stored (naming) or as it was (unnaming), when ok
  std::string code;               ///< error code (docs/protocol.md), when !ok
  std::vector<Problem> problems;  ///< when !ok; pointers name the REST body's fields
};

/// The code of a name another version of the document has already (HTTP 409).
inline constexpr const char* kNameTaken = "name-taken";

/// Why `name` cannot name a version (empty when it can): 1 to kMaxVersionNameBytes bytes of
/// UTF-8, no control character, no space at either end, and not digits alone (so that a
/// `version=` query tells a version number from a name). Pointers are "" (the caller's field).
std::vector<Problem> versionNameProblems(const std::string& name);

/// How a comment command went (docs/protocol.md, "Comments").
struct CommentOutcome {
  bool ok = false;
  protocol::Comment comment;      ///< the comment as stored now (as it was: deleting), when ok
  std::string code;               ///< error code (docs/protocol.md), when !ok
  std::vector<Problem> problems;  ///< when !ok; pointers name the request's fields
};

/// The `comment` capability (docs/protocol.md, "Capabilities"): writing comments and replies,
/// resolving and reopening them, deleting one's own. Every token that opens a document holds it
/// (its view token included: a view-only reviewer comments, and still cannot edit); deleting
/// another person's comment takes the edit (or owner) token.
inline bool mayComment(Role role) {
  return role == Role::View || role == Role::Edit;
}
inline bool mayDeleteAnyComment(Role role) {
  return role == Role::Edit;
}

/// The comment as the protocol carries it, from its stored row; a pin the store holds that no
/// longer decodes reads as the default pin (it cannot: only decoded pins are written).
protocol::Comment commentOf(const StoredComment& stored);
/// The stored row of a comment (its id aside), its pin encoded as protocol JSON text.
StoredComment storedCommentOf(const protocol::Comment& comment);

/// Who asked for a comment command: a client's id and its message's seq (client -1: a REST
/// request), so that its own copy of the broadcast answers it by seq.
struct CommentRequester {
  std::int64_t client = -1;
  std::int64_t seq = 0;
};

struct ClientEntry {
  std::int64_t id = 0;
  Author author;
  Role role = Role::View;
  std::shared_ptr<ClientSink> sink;
  std::optional<std::int64_t> following;
  Grant grant = Grant::None;  ///< the token it joined with (None: not known, e.g. tests)
  /// The configuration this client has selected (its presence): its own, never the document's.
  std::optional<int> selected;
};

/// The close code of a connection whose token was revoked (docs/protocol.md).
inline constexpr int kTokenRevokedCloseCode = 4005;
/// The close code of the clients of a document that was deleted.
inline constexpr int kDocumentDeletedCloseCode = 4004;
/// The close code of the clients of a document that another server took over (its lease was
/// lost): they reconnect, and land on the new owner.
inline constexpr int kDocumentMovedCloseCode = 4011;
/// The problem message, and the error code, of a document that does not exist (Hub::open and
/// friends): compared as this constant, never as a literal.
inline constexpr const char* kNotFound = "not-found";
/// The problem Hub::open answers for a document another live server owns (Hub::ownerOf says
/// where), and the code of the error or reject a client hears.
inline constexpr const char* kMoved = "moved";

/// How this process shares its store with other processes: a cluster on one PostgreSQL
/// (docs/cluster.md). Each document is owned by one process at a time through its lease
/// (store.h, "Ownership").
struct Ownership {
  /// The name this process's leases carry: unique per process (the node id and a random
  /// incarnation), so that a restarted node is fenced from its former self.
  std::string holder;
  /// Where clients reach this process: its REST base URL and its WebSocket base URL (the
  /// document's socket is WS_URL/ws/ID).
  std::string restUrl;
  std::string wsUrl;
  /// How long a lease runs without renewal; renewed every third of it.
  std::chrono::milliseconds lease{3000};
};

/// Where the owner of a document is reached, as its lease names it.
struct OwnerAddress {
  std::string holder;
  std::string restUrl;  ///< "" when unknown
  std::string wsUrl;
};

/// An InlineRunner runs each task at once on the caller's thread: the default of a Hub built
/// without runners (tests, tools), where every command completes before post returns.
class InlineRunner final : public TaskRunner {
 public:
  void post(std::function<void()> task) override { task(); }
};

class Session : public std::enable_shared_from_this<Session> {
 public:
  /// A session for a document loaded from the store: `doc` is at record.version; `tail` is the
  /// end of its log (used to rebuild each author's undo and redo lists). `lastSnapshotVersion`
  /// is the version of the newest snapshot in the store (snapshots are written every
  /// kSnapshotEvery versions after it; `doc`'s version when not given). The actor's commands run
  /// on `runner`.
  /// Heavy commands (kHeavyPayloadBytes) run on `heavyRunner` when given (session.h, "Lanes").
  Session(DocumentRecord record, Document doc, const std::vector<LogEntry>& tail, Store& store,
          DocumentListener* listener, TaskRunner& runner, Limits limits = {},
          std::optional<std::uint64_t> lastSnapshotVersion = std::nullopt,
          TaskRunner* heavyRunner = nullptr);

  // ---- any thread, answered at once (short lock, never behind the actor's work) ----

  const std::string& id() const { return id_; }
  /// The record (name, tokens, version), as of now.
  DocumentRecord record() const;
  /// The role a token grants (constant-time comparisons); `owner` is the server's owner token.
  Role roleFor(const std::string& token, const std::string& owner) const;
  /// Which token it is (the same comparisons).
  Grant grantFor(const std::string& token, const std::string& owner) const;
  /// The document as of the last commit, shared and immutable (renderers and REST read it
  /// without waiting for the actor).
  std::shared_ptr<const Document> snapshot() const;
  /// Clients joined now.
  std::size_t clientCount() const { return clientCount_.load(); }
  /// When the last client left or the last command ran (eviction).
  std::chrono::steady_clock::time_point lastActive() const;
  /// True when no command waits or runs.
  bool quiet() const;

  // ---- commands: queued to the actor, answered through the client's sink ----

  struct JoinRequest {
    std::int64_t clientId = 0;
    Author author;
    Role role = Role::View;
    Grant grant = Grant::None;
    std::shared_ptr<ClientSink> sink;
    int maxClients = 8;
    /// What the welcome tells this client beside the document: the limits it is held to and
    /// the author identity issued to it (the key only to this client).
    protocol::ServerLimits limits;
    std::optional<protocol::AuthorIdentity> identity;
  };
  /// Adds a client: it gets `welcome` (with the document as committed) before any later op;
  /// the others get `joined`. `done` (any thread) hears whether it joined, with the problem
  /// when the document already has maxClients.
  void postJoin(JoinRequest request, std::function<void(Result<bool>)> done);
  void postLeave(std::int64_t clientId);
  /// An op of a joined client: its ack or reject (by seq) goes to its sink, in order. `drag`:
  /// the pointer drag it is a step of (consecutive ops of one author and drag are one undo
  /// step; docs/protocol.md, "Drags").
  void postOp(std::int64_t clientId, std::int64_t seq, Op op,
              std::optional<std::string> drag = std::nullopt);
  /// Undoes or redoes the client's author's last op.
  void postUndo(std::int64_t clientId, std::int64_t seq, bool redo);
  /// Makes the document as it was at `version` the current one: one set-document op of the
  /// client's author (its ack or reject by seq; the others get `op`; undone as any op). Runs on
  /// the heavy lane (it reads the version from the store and carries every layer); a version
  /// past the document's is rejected with `not-found` (/version).
  void postRestore(std::int64_t clientId, std::int64_t seq, std::uint64_t version);
  /// Relays a presence update (already bounded in rate by the caller) to the others, and keeps
  /// the client's selected configuration.
  /// `presence` as the client sent it (tool, cursor, config); client and name are filled in.
  void postPresence(std::int64_t clientId, protocol::PeerPresenceMessage presence);
  /// Whom a client follows (unset: nobody); a target not in this document answers `not-found`.
  void postFollow(std::int64_t clientId, std::optional<std::int64_t> target);
  /// Presenting (docs/protocol.md, "Presenting"): `on` makes the client the document's presenter,
  /// and every client (it too) gets `presenter`; a joiner's welcome names the presenter. Only a
  /// client with the edit role may present (a viewer gets `error` `read-only`), and one at a time
  /// (another's `on` while someone presents gets `error` `conflict`, at /on). `on` false from the
  /// presenter, or the presenter leaving, ends the presentation: everyone gets `presenter`
  /// without a client. Who follows the presenter is each client's own `follow`; the session
  /// starts and ends no follow for it (a follow of a client that left ends as always).
  void postPresent(std::int64_t clientId, bool on);
  /// A client's new display name: everyone gets `name`.
  void postSetName(std::int64_t clientId, std::string name);
  /// Closes every client (the document was deleted).
  void postCloseAll(int code, std::string reason);

  // ---- commands that wait for their answer (REST handlers, tests; never an I/O thread) ----

  /// Applies one op for `author`, commits it, then sends everyone the op. A viewer's op is
  /// rejected with "read-only". `clientId` is the sender when it is a client here (it gets the
  /// ack), -1 otherwise.
  OpOutcome apply(std::int64_t clientId, const Author& author, std::int64_t seq, Role role,
                  const Op& op, const std::optional<std::string>& drag = std::nullopt);
  /// Several ops, all committed in one transaction or none applied (REST batches).
  struct BatchOutcome {
    bool ok = false;
    std::vector<std::uint64_t> versions;
    std::vector<std::optional<FitReport>> fits;
    std::string code;
    std::vector<Problem> problems;  ///< pointers start at "/ops/i"
  };
  BatchOutcome applyBatch(const Author& author, const std::vector<Op>& ops,
                          const VersionPrecondition& precondition = {});
  /// Undoes (or redoes) `author`'s last op.
  OpOutcome undo(std::int64_t clientId, const Author& author, std::int64_t seq, Role role,
                 bool redo);
  /// Replaces the whole document (REST PUT): a new version; undo lists end; clients get
  /// "document".
  /// The document's name becomes the record's (the list's) name too.
  OpOutcome replace(Document doc, const Author& author,
                    const VersionPrecondition& precondition = {});
  /// Renames the document: the record (the list's name) and the document's own `name`, which
  /// never differ; no new version. Its clients get `renamed`.
  OpOutcome rename(const std::string& name, const VersionPrecondition& precondition = {});
  /// DELETE's If-Match, checked where nothing can come between it and the removal: on the actor,
  /// after every staged write is committed. When it holds, the session takes no write again
  /// (each is refused as a moved document's are; a retry finds the document gone) and Hub::remove
  /// may delete it; otherwise kPreconditionFailed and nothing changes.
  OpOutcome retireForDeletion(const VersionPrecondition& precondition);
  /// Names version `version` (at most the document's version now) for `author`: stored, then
  /// every client gets `version-named`; no version is made. Refused, storing nothing, with
  /// `bad-message` (/name: versionNameProblems), `not-found` (/version), kNameTaken (/name: names
  /// are unique per document), `too-large` (/name: the document has kMaxNamedVersions),
  /// kPreconditionFailed, kMoved or `storage`. Unset `version`: the document's version now.
  NameOutcome nameVersion(const std::string& name, std::optional<std::uint64_t> version,
                          const Author& author, const VersionPrecondition& precondition = {});
  /// Takes a name off its version: every client gets `version-unnamed`. `not-found` (/name)
  /// when the document has no such name.
  NameOutcome unnameVersion(const std::string& name, const VersionPrecondition& precondition = {});
  // Comments (docs/protocol.md, "Comments"). Each is stored (with the lease's fence, after what
  // is staged) and then told to every client of the document (comment-added, comment-updated,
  // comment-deleted); no document version is made. `author` is the server's identity of the
  // writer (a client's author, a REST token's `t-...`), never one a request named. Refused,
  // storing nothing, with `bad-message` (/text: protocol::commentTextProblems), `not-found`
  // (/comment: no such comment in this document), `too-large` (/comment or /replies: the
  // kMaxComments or kMaxCommentReplies budget, checked before the write), `forbidden`
  // (deleting another's comment without the edit token), kMoved or `storage`.

  /// A new comment, written on the document's version now.
  CommentOutcome addComment(const Author& author, const std::string& text,
                            const protocol::CommentPin& pin);
  /// A reply at the end of comment `commentId`'s thread.
  CommentOutcome replyToComment(const Author& author, std::int64_t commentId,
                                const std::string& text);
  /// Resolves (`resolved`) or reopens a comment; who and when are recorded.
  CommentOutcome resolveComment(const Author& author, std::int64_t commentId, bool resolved);
  /// Deletes a comment and its thread: its own author may, and so may anyone whose `role`
  /// mayDeleteAnyComment.
  CommentOutcome deleteComment(const Author& author, Role role, std::int64_t commentId);
  /// The WebSocket forms of the three above, for a joined client (its author and role): its
  /// answer is the comment-added or comment-updated that everyone gets, its own copy carrying
  /// its `seq`, or a `reject` by `seq` to it alone, after what it sent before.
  void postComment(std::int64_t clientId, protocol::CommentMessage message);
  void postReply(std::int64_t clientId, protocol::ReplyMessage message);
  void postResolve(std::int64_t clientId, protocol::ResolveMessage message);
  /// A client's delete-comment: its author's own comment, or any for a client with the edit
  /// capability (mayDeleteAnyComment); everyone gets comment-deleted, its own copy with its seq.
  void postDeleteComment(std::int64_t clientId, protocol::DeleteCommentMessage message);

  /// Revokes the document's edit or view token (Grant::Edit or Grant::View): a new random one
  /// replaces it in the store, and every client that joined with the old one is closed with
  /// kTokenRevokedCloseCode. Returns the new token.
  Result<std::string> rotateToken(Grant which);
  /// Tells the clients that joined with `grant` (the token that submitted a render job) that
  /// the job finished (`job-finished`); nobody else hears of it. Grant::None tells nobody.
  void postJobFinished(Grant grant, protocol::JobFinishedMessage message);
  /// Blocking join for tests: as postJoin.
  Result<bool> join(std::int64_t clientId, const Author& author, Role role,
                    std::shared_ptr<ClientSink> sink, int maxClients, Grant grant = Grant::None);
  void leave(std::int64_t clientId);
  bool hasClient(std::int64_t clientId);

  /// Runs `task` on the actor and waits for its result. Never call it from the actor's own
  /// commands (it would wait for itself).
  template <typename F>
  auto call(F task, Lane lane = Lane::Normal) -> decltype(task()) {
    using R = decltype(task());
    auto promise = std::make_shared<std::promise<R>>();
    std::future<R> result = promise->get_future();
    post(lane, [promise, task = std::move(task)]() mutable {
      try {
        if constexpr (std::is_void_v<R>) {
          task();
          promise->set_value();
        } else {
          promise->set_value(task());
        }
      } catch (...) {
        promise->set_exception(std::current_exception());
      }
    });
    return result.get();
  }

 private:
  /// The comment commands' work, on the actor; what they change is told to every client (the
  /// requester's copy with its seq: tellComment).
  CommentOutcome addCommentNow(const Author& author, const std::string& text,
                               const protocol::CommentPin& pin, CommentRequester requester = {});
  CommentOutcome replyNow(const Author& author, std::int64_t commentId, const std::string& text,
                          CommentRequester requester = {});
  CommentOutcome resolveNow(const Author& author, std::int64_t commentId, bool resolved,
                            CommentRequester requester = {});
  CommentOutcome deleteNow(const Author& author, Role role, std::int64_t commentId,
                           CommentRequester requester = {});
  /// comment-added (`added`) or comment-updated to every client, the requester's with its seq.
  void tellComment(const protocol::Comment& comment, bool added, CommentRequester requester);
  /// A client's comment command: runs `work` for its author unless its role may not comment,
  /// and answers a refusal with a reject by `seq`.
  void postCommentCommand(std::int64_t clientId, std::int64_t seq,
                          std::function<CommentOutcome(const Author&, CommentRequester)> work);

  /// What the inverse of a drag's first op puts back, so that it also undoes the drag's later
  /// ops (docs/protocol.md, "Drags"): one control point (an edit-control-point's inverse sets
  /// all three of its numbers), every curve (a shape op whose inverse is set-curves), or some
  /// tiles of one layer (a paint op's restore-tiles: the tiles it changed, sorted).
  struct DragCover {
    enum Kind { None, Point, Curves, Tiles } kind = None;
    int config = 0;
    int index = 0;
    LayerKind layer = LayerKind::Color;
    std::vector<std::uint32_t> tiles;
  };
  struct UndoEntry {
    std::uint64_t version = 0;  ///< the version of its (last) op
    Footprint footprint;        ///< what the applied op touched
    /// What undoes it: held in memory while the budget allows, else read back from the log
    /// row of `version` when an undo needs it (a document loads its undo lists from the log's
    /// metadata and footprints alone).
    std::optional<Op> inverse;
    std::size_t bytes = 0;  ///< payload size of `inverse` in memory, for the memory budget
    /// An undo found it overwritten by someone else (`conflict`): later undos pass over it.
    bool conflicted = false;
    /// A drag's ops folded into this one entry: the drag's id (unset after a reload), the
    /// versions of its earlier ops, the log row whose inverse undoes them all (its first op's;
    /// `version` when nothing was folded) and what that inverse puts back.
    std::optional<std::string> drag;
    std::vector<std::uint64_t> folded;
    std::uint64_t inverseVersion = 0;
    DragCover cover;
  };
  struct Touch {
    std::uint64_t version = 0;
    std::string authorId;
    std::string authorName;
    Footprint footprint;
  };
  /// An edit applied to doc_ and waiting for the group's commit.
  struct Staged {
    std::int64_t clientId = -1;
    std::int64_t seq = -1;
    Author author;
    LogKind kind = LogKind::Op;
    Op op;
    Op inverse;
    Op effect;
    std::optional<FitReport> fit;
    std::vector<std::uint64_t> skipped;
    std::uint64_t version = 0;
    /// An op of a drag (its id), and when it folds into its author's last undo entry (that
    /// drag's), the version of the log row whose inverse undoes the whole drag.
    std::optional<std::string> drag;
    std::optional<std::uint64_t> amends;
    /// Undo and redo: the version of the list entry they consume (moved to the other list once
    /// committed).
    std::uint64_t undoes = 0;
    /// Hears the outcome once the group is committed or refused (REST, tests).
    std::function<void(const OpOutcome&)> done;
  };
  /// A refusal that waits for the staged edits before it, so each client hears its answers in
  /// the order it sent the requests.
  struct Refusal {
    std::int64_t clientId = -1;
    std::int64_t seq = -1;
    OpOutcome outcome;
    std::function<void(const OpOutcome&)> done;
  };
  using Reply = std::variant<Staged, Refusal>;

  /// Queues a command; the actor runs the mailbox on its lane's runner.
  void post(Lane lane, std::function<void()> command);
  void post(std::function<void()> command) { post(Lane::Normal, std::move(command)); }
  void schedule(Lane lane);
  void drain(Lane lane);

  // ---- on the actor only ----
  /// Validates and applies `op` for the author; stages it for the group's commit, or queues
  /// the refusal.
  void stageOp(std::int64_t clientId, std::int64_t seq, const Author& author, Role role,
               const Op& op, std::function<void(const OpOutcome&)> done,
               std::optional<std::string> drag = std::nullopt);
  /// A later step of `author`'s gradient drag that folds into the drag's undo entry, drawn once,
  /// over its layer as the entry's inverse holds it from before the drag: `applied` is the
  /// gradient's application there, `changed` the tiles that differ from the previous step (those
  /// put back and those drawn: the step's effect names them all).
  struct GradientDragStep {
    AppliedOp applied;
    RestoreTilesOp changed;
  };
  /// Draws such a step into the document (stageOp's part for it); the refusal when it cannot be
  /// (`storage`: the entry unreadable; `conflict`: it no longer applies; `invalid-op`), and then
  /// nothing of the step stays.
  std::optional<OpOutcome> drawGradientDragStep(const Author& author, const GradientOp& op,
                                                GradientDragStep& step);
  /// The version of the log row whose inverse undoes `author`'s last undo entry together with
  /// `op` (just applied with `inverse`), when `op` is the next step of that entry's drag and
  /// nobody else changed its part since; unset otherwise.
  std::optional<std::uint64_t> foldsInto(const std::string& authorId, const std::string& drag,
                                         const Op& op, const Op& inverse) const;
  /// A paint op folded into `entry` (a drag's): its tiles join the entry's footprint, and its
  /// saved tiles that the entry's inverse lacks join that inverse (when in memory; an undo
  /// reading it back from the log composes it from the drag's rows).
  void foldTiles(UndoEntry& entry, const Footprint& footprint, const Op* inverse);
  /// Forgets the touches of a drag's folded ops (an undo of the whole drag hands them back).
  void forgetFolded(const UndoEntry& entry);
  /// `entry`'s inverse, read back from the log first when it is not in memory (a drag's: its
  /// first row's, with the tiles its later rows saved that the first did not); a problem when a
  /// row cannot be read back.
  Result<const Op*> entryInverse(UndoEntry& entry);
  void stageUndo(std::int64_t clientId, std::int64_t seq, const Author& author, Role role,
                 bool redo, std::function<void(const OpOutcome&)> done);
  /// Commits what is staged in one transaction, then publishes it (or restores and refuses).
  void flush();
  /// Applies `op` to doc_; on failure doc_ is unchanged.
  Result<AppliedOp> applyToDocument(const Op& op);
  /// Problems when `op` would take doc_ past its size budget (checkDocumentBudget).
  std::vector<Problem> budgetOf(const Op& op) const;
  void publish(const Staged& staged, const protocol::OpTexts& texts);
  /// Tells the listener (if any) an event of this document.
  void notify(const DocumentEvent& event) const;
  /// Encodes a server message once (protocol/server_messages.h) for a client or for all but
  /// `except` (-1: everyone).
  void sendTo(std::int64_t clientId, const protocol::ServerMessage& message);
  void broadcast(const protocol::ServerMessage& message, std::int64_t except);
  /// The same with the encoding given: run only when someone is there to hear it.
  void sendEncoded(std::int64_t clientId, const std::function<std::string()>& encode);
  void broadcastEncoded(const std::function<std::string()>& encode, std::int64_t except);
  void maybeSnapshot();
  void rebuildUndo(const std::vector<LogEntry>& tail);
  /// Pushes onto an undo or redo list, then keeps every list within its depth and all of them
  /// together within kMaxUndoBytes by dropping the oldest entries first.
  /// Returns the entry pushed.
  UndoEntry& pushUndo(std::vector<UndoEntry>& list, std::uint64_t version, Footprint footprint,
                      std::optional<Op> inverse);
  /// Keeps the footprint of a committed change for later undos' conflict checks (an undo
  /// removes its op's instead).
  void recordTouch(LogKind kind, std::uint64_t version, std::uint64_t undoes, const Author& author,
                   Footprint footprint);
  void clearUndo();
  void clearRedo(const std::string& authorId);
  /// The first later change by someone else (or by the author's own conflicted ops) that
  /// overlaps `entry`, if any.
  /// `list[index]` is the entry; the conflicted entries above it stay applied, so they count.
  /// Returns what overwrote it, said for the author.
  std::optional<std::string> conflictOf(const std::vector<UndoEntry>& list, std::size_t index,
                                        const std::string& authorId) const;
  void setSnapshot(std::shared_ptr<const Document> doc);

  const std::string id_;
  Store& store_;
  DocumentListener* listener_;  ///< the frame service (may be null)
  TaskRunner& runner_;
  TaskRunner& heavyRunner_;
  const Limits limits_;

  // The mailbox.
  struct Command {
    Lane lane = Lane::Normal;
    std::function<void()> run;
  };
  mutable std::mutex mailboxMutex_;
  std::deque<Command> mailbox_;
  bool scheduled_ = false;
  bool running_ = false;
  std::chrono::steady_clock::time_point lastActive_ = std::chrono::steady_clock::now();
  std::atomic<std::size_t> clientCount_{0};

  // Read from any thread under stateMutex_; written by the actor.
  mutable std::mutex stateMutex_;
  DocumentRecord record_;
  std::shared_ptr<const Document> snapshot_;

  // The actor's own.
  Document doc_;
  std::vector<Reply> staged_;
  std::map<std::int64_t, ClientEntry> clients_;
  std::optional<std::int64_t> presenter_;  ///< the client presenting now (postPresent)
  std::map<std::string, std::vector<UndoEntry>> done_, undone_;  ///< by author id
  std::size_t undoBytes_ = 0;
  std::vector<Touch> touches_;  ///< footprints of recent ops, oldest first
  std::uint64_t lastSnapshotVersion_ = 0;

  // Ownership (a cluster; unchecked otherwise): the fence every log and snapshot write carries,
  // set by the Hub before the session is shared. Once a write is fenced (or a renewal finds
  // the lease taken) the session is lost: every edit is refused with kMoved, its clients are
  // closed with kDocumentMovedCloseCode, and the Hub forgets it.
  Fence fence_;
  bool lost_ = false;             ///< the actor's own
  std::function<void()> onLost_;  ///< set by the Hub before the session is shared
  /// On the actor: refuses from now on, tells the clients where the document went, closes them.
  void loseOwnership();

  friend class Hub;
  bool evicted_ = false;  ///< guarded by the Hub's mutex
};

/// All documents: the ones in memory and the store behind them.
class Hub {
 public:
  /// Actors run on `actors` (their heavy lane on `heavyActors`, else on `actors` too), loads on
  /// `loaders`; without them everything runs inline on the caller's thread (tests, tools). Every
  /// session publishes its events (document_events.h) to `listener`.
  Hub(Store& store, DocumentListener* listener, Limits limits, std::string ownerToken,
      TaskRunner* actors = nullptr, TaskRunner* loaders = nullptr,
      TaskRunner* heavyActors = nullptr);

  const Limits& limits() const { return limits_; }
  const std::string& ownerToken() const { return owner_; }
  Store& store() { return store_; }

  /// The live session of a document, loaded from the store on first use (the caller waits;
  /// concurrent openers of one id wait for the same load, and nobody else waits at all); a
  /// problem with pointer "" and message kNotFound when there is no such document.
  Result<std::shared_ptr<Session>> open(const std::string& id);
  /// As open, without waiting: `done` runs when the session is there (at once when it is live,
  /// else on a loader thread).
  void openAsync(const std::string& id, std::function<void(Result<std::shared_ptr<Session>>)> done);
  /// As open for a request that only reads: in a cluster, the live session when this process
  /// owns the document, else a copy read from the store that takes no lease and is not kept
  /// (any node answers reads; edits go to the owner).
  Result<std::shared_ptr<Session>> openForReading(const std::string& id);
  /// Creates a document (new id and tokens unless `id` is given).
  Result<DocumentRecord> create(const std::string& name, Document doc,
                                std::optional<std::string> id = std::nullopt);
  /// Deletes a document and closes its clients; its session leaves memory at once. With a
  /// precondition (DELETE's If-Match), a live session checks it first (retireForDeletion) and a
  /// stale one answers its refusal (`refused`), deleting nothing.
  Result<bool> remove(const std::string& id, const VersionPrecondition& precondition = {},
                      OpOutcome* refused = nullptr);
  /// On an empty store: creates the examples under their ids. Returns how many were created.
  Result<int> seedExamples();
  /// The document as it was at `version`: the newest snapshot at or below it plus the log.
  Result<Document> documentAt(const std::string& id, std::uint64_t version);
  /// Sessions with no client and nothing to do for at least `idleFor` leave memory (their
  /// frame-service state too). Returns how many went.
  int evictIdle(std::chrono::steady_clock::duration idleFor);
  /// Sessions in memory now.
  std::size_t liveCount() const;
  /// The session of `id` when it is in memory and loaded, else null (nothing is loaded for it).
  std::shared_ptr<Session> liveSession(const std::string& id) const;

  // ---- ownership (a cluster: docs/cluster.md) ----

  /// Shares the store with other processes: from now on a document is loaded only once this
  /// process holds its lease (waiting up to one lease for a holder that stopped renewing), every
  /// write carries the lease's fence, and a document another live process holds answers
  /// kMoved. Call before the first open; the leases are renewed by renewLeases.
  void shareStore(Ownership ownership);
  bool sharesStore() const { return ownership_.has_value(); }
  /// Renews the leases of the documents in memory; those taken over meanwhile are lost (their
  /// clients closed with kDocumentMovedCloseCode) and forgotten. When the store cannot be
  /// reached for longer than a lease, every document is let go the same way. Returns how many
  /// were lost. Called every third of a lease (serve.cpp).
  int renewLeases();
  /// Lets every lease this process holds expire now (a clean stop), so that the next owner need
  /// not wait.
  void releaseLeases();
  /// Where the owner of `id` is reached (its lease), if anyone holds it.
  std::optional<OwnerAddress> ownerOf(const std::string& id);

  std::int64_t nextClientId();

  /// Meshes a document may name: the procedural ones and the OBJ files uploaded to it
  /// ("obj-N", registered with the document they were uploaded to).
  void registerMesh(const std::string& name, const std::string& docId);
  /// Whether `docId` may make `name` its mesh.
  bool hasMesh(const std::string& name, const std::string& docId) const;
  /// The server's own limits on an op of document `docId`, beyond core's validation: a stroke's
  /// length, a mesh that exists and is the document's own. Pointers are relative to the op.
  std::vector<Problem> checkOpLimits(const Op& op, const std::string& docId) const;

 private:
  using Loaded = Result<std::shared_ptr<Session>>;
  struct Slot {
    std::shared_future<Loaded> loaded;
  };
  /// The document at `untilVersion` (its newest snapshot at or below, plus the log); the
  /// snapshot's version goes to `snapshotVersion` when given.
  Result<Document> load(const std::string& id, std::uint64_t untilVersion,
                        std::uint64_t* snapshotVersion = nullptr);
  /// A session of `id` from the store; a replica (a read on a server that does not own it) takes
  /// no lease and refuses every edit with kMoved.
  Loaded loadSession(const std::string& id, bool replica = false);
  /// Takes the lease of `id` for this process (shareStore), waiting while another holder's
  /// lease runs out; kMoved when that holder renews it meanwhile (it is alive).
  Result<Fence> claim(const std::string& id);
  /// Forgets a lost session (Session::loseOwnership), if it is still the one in memory.
  void forgetLost(const std::string& id, const Session* session);
  /// The ready, loaded sessions in memory now.
  std::vector<std::shared_ptr<Session>> liveSessions() const;
  /// The slot of `id` and whether this caller must run its load.
  std::pair<std::shared_future<Loaded>, std::shared_ptr<std::promise<Loaded>>> slotFor(
      const std::string& id);
  void finishLoad(const std::string& id, const std::shared_ptr<std::promise<Loaded>>& promise);

  Store& store_;
  DocumentListener* listener_;
  Limits limits_;
  std::string owner_;
  InlineRunner inline_;
  TaskRunner& actors_;
  TaskRunner& loaders_;
  TaskRunner& heavyActors_;
  mutable std::mutex mutex_;
  std::map<std::string, Slot> sessions_;
  std::atomic<std::int64_t> nextClient_{1};
  mutable std::mutex meshMutex_;
  /// Uploaded meshes: name -> the document they were uploaded to.
  std::map<std::string, std::string> meshes_;
  std::optional<Ownership> ownership_;
  /// When renewLeases last reached the store (steady clock).
  std::chrono::steady_clock::time_point lastRenewal_ = std::chrono::steady_clock::now();
};

/// The budget of a document's size: its layers' texels (Limits::maxLayerTexels), with `extra`
/// configurations more than it has (an add-configuration about to apply). Empty when it fits.
std::vector<Problem> checkDocumentBudget(const Document& doc, const Limits& limits,
                                         int extraConfigurations = 0);

/// Ops that change no pixel of any view (renaming, selecting a configuration).
bool opChangesPixels(const Op& op);

}  // namespace glint::server
