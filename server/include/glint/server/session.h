// Live documents: one authoritative Document per Session, and the Hub that loads, creates and
// finds them.
//
// Ownership and threads: a Session's state (document, undo lists, clients) is owned by its
// mutex; every change happens inside it, so ops get consecutive versions and every client
// receives them in version order. Messages are decoded at the edge (the WebSocket connection,
// the REST handler) and only typed values reach a Session. An op is committed to the Store
// before anyone hears of it: the sender's ack and the broadcast are queued after the commit.
//
// Clients are reached through ClientSink, which the WebSocket layer implements; sending never
// blocks (the sink queues on its own connection's strand). No socket or GL type appears here.
#pragma once

#include <cstdint>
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
#include "glint/server/footprint.h"
#include "glint/server/store.h"

namespace glint::server {

class FrameService;

enum class Role { None, View, Edit };
const char* roleName(Role role);

/// Which token opened a document: a document's own edit or view token, or the server's owner
/// token (which acts as every document's edit token).
enum class Grant { None, Owner, Edit, View };
Role roleOf(Grant grant);

/// The server's limits (docs/protocol.md, "Limits").
struct Limits {
  std::size_t maxMessageBytes = 16u << 20;
  std::size_t maxStrokePoints = 100'000;
  int maxClientsPerDocument = 8;
  double opsPerSecond = 100;
  double opsBurst = 200;
  int maxFrameSide = 2048;
  std::size_t maxRestBodyBytes = 32u << 20;
  int maxImageSide = 4096;
  std::size_t maxBatchOps = 1000;
  /// POST /api/fit: a stroke of maxStrokePoints points written out in full is about 5 MB.
  std::size_t maxFitBodyBytes = 8u << 20;
  /// An uploaded OBJ: its bytes, and what it may hold once parsed (about 100 bytes a triangle on
  /// the CPU and the GPU together).
  std::size_t maxObjBytes = 32u << 20;
  std::size_t maxObjTriangles = 1'000'000;
  std::size_t maxObjVertices = 1'000'000;
  /// JSON values (numbers, strings, arrays, objects) one message or body may hold: a 100,000-point
  /// stroke is 300,001. Checked while parsing, so a tree never outgrows it.
  std::size_t maxJsonValues = 1'000'000;
  /// A document's layers: its configurations times layerSize^2 texels (4 of 1024^2, 16 of 512^2;
  /// 16 bytes each in memory, colour and intensity). Checked on creation, replacement and every
  /// add-configuration.
  std::int64_t maxLayerTexels = std::int64_t{4} << 20;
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

/// How an op, undo or redo went.
struct OpOutcome {
  bool ok = false;
  std::uint64_t version = 0;      ///< after the op (ok)
  std::optional<FitReport> fit;   ///< sketch-fit
  std::optional<Op> effect;       ///< what the op set, as data (core's effectOf), when ok
  std::string code;               ///< error code (docs/protocol.md), when !ok
  std::vector<Problem> problems;  ///< when !ok
};

struct ClientEntry {
  std::int64_t id = 0;
  std::string name;
  Role role = Role::View;
  std::shared_ptr<ClientSink> sink;
  std::optional<std::int64_t> following;
  Grant grant = Grant::None;  ///< the token it joined with (None: not known, e.g. tests)
};

/// The close code of a connection whose token was revoked (docs/protocol.md).
inline constexpr int kTokenRevokedCloseCode = 4005;

class Session {
 public:
  /// A session for a document loaded from the store: `doc` is at record.version; `tail` is the
  /// end of its log (used to rebuild each user's undo and redo lists).
  /// `lastSnapshotVersion` is the version of the newest snapshot in the store (snapshots are
  /// written every kSnapshotEvery versions after it; `doc`'s version when not given).
  Session(DocumentRecord record, Document doc, const std::vector<LogEntry>& tail, Store& store,
          FrameService* frames, Limits limits = {},
          std::optional<std::uint64_t> lastSnapshotVersion = std::nullopt);

  const std::string& id() const { return record_.id; }
  /// The record (name, tokens, version), as of now.
  DocumentRecord record() const;
  /// The role a token grants (constant-time comparisons); `owner` is the server's owner token.
  Role roleFor(const std::string& token, const std::string& owner) const;
  /// Which token it is (the same comparisons).
  Grant grantFor(const std::string& token, const std::string& owner) const;
  /// Revokes the document's edit or view token (Grant::Edit or Grant::View): a new random one
  /// replaces it in the store, and every client that joined with the old one is closed with
  /// kTokenRevokedCloseCode. Returns the new token.
  Result<std::string> rotateToken(Grant which);

  /// The document as of now, shared and immutable (renderers and REST read it without a lock).
  std::shared_ptr<const Document> snapshot() const;

  /// Adds a client; returns the welcome message (JSON text, with `welcomeExtra`'s fields added)
  /// or a problem when the document already has `maxClients`. The others get "joined".
  Result<std::string> join(std::int64_t clientId, const std::string& name, Role role,
                           std::shared_ptr<ClientSink> sink, int maxClients,
                           const nlohmann::json& welcomeExtra, Grant grant = Grant::None);
  void leave(std::int64_t clientId);
  /// Closes every client (the document was deleted).
  void closeAll(int code, const std::string& reason);

  /// Applies one op for `author` (a client's name; clientId -1 for REST), commits it, then sends
  /// the client its ack and everyone else the op. A viewer's op is rejected with "read-only";
  /// rejections are the caller's to send.
  OpOutcome apply(std::int64_t clientId, const std::string& author, std::int64_t seq, Role role,
                  const Op& op);
  /// Several ops, all committed in one transaction or none applied (REST batches).
  struct BatchOutcome {
    bool ok = false;
    std::vector<std::uint64_t> versions;
    std::vector<std::optional<FitReport>> fits;
    std::string code;
    std::vector<Problem> problems;  ///< pointers start at "/ops/i"
  };
  BatchOutcome applyBatch(const std::string& author, const std::vector<Op>& ops);
  /// Undoes (or redoes) `author`'s last op (undo).
  OpOutcome undo(std::int64_t clientId, const std::string& author, std::int64_t seq, Role role,
                 bool redo);
  /// Replaces the whole document (REST PUT): a new version; undo lists end; clients get
  /// "document".
  OpOutcome replace(Document doc, const std::string& author);
  Result<bool> rename(const std::string& name);

  /// Relays a presence update (already bounded in rate by the caller) to the others.
  void presence(std::int64_t clientId, const nlohmann::json& fields);
  /// Records whom a client follows (for the clients list); frames are the FrameService's.
  void setFollowing(std::int64_t clientId, std::optional<std::int64_t> target);
  bool hasClient(std::int64_t clientId) const;
  std::size_t clientCount() const;

 private:
  struct UndoEntry {
    std::uint64_t version = 0;
    Footprint footprint;    ///< what the applied op touched
    Op inverse;             ///< what undoes it
    std::size_t bytes = 0;  ///< payload size of `inverse`, for the memory budget
  };
  struct Touch {
    std::uint64_t version = 0;
    std::string author;
    Footprint footprint;
  };

  /// Applies `op` to doc_ and builds its log entry; on failure doc_ is unchanged.
  Result<AppliedOp> applyLocked(const Op& op);
  /// Problems when `op` would take doc_ past its size budget (checkDocumentBudget).
  std::vector<Problem> budgetLocked(const Op& op) const;
  /// After a commit: undo bookkeeping, snapshot, broadcast, frames.
  /// Also sends the sender (when it is a client here) its ack, under the same lock, so that no
  /// op of a higher version can reach it first.
  void publishLocked(std::int64_t clientId, std::int64_t seq, const std::string& author,
                     const Op& op, const Op& inverse, const Op& effect, std::uint64_t version,
                     bool isUndo, const std::optional<FitReport>& fit);
  /// Right after an op is applied and before its commit: hands the frame service the new
  /// document so that drawing overlaps the commit (its frames wait for the commit).
  void renderAheadLocked(const Op& op);
  /// The commit failed and doc_ is restored: the frame service forgets the pending document.
  void cancelRenderAheadLocked();
  void broadcastLocked(const std::string& text, std::int64_t except);
  void maybeSnapshotLocked();
  void rebuildUndo(const std::vector<LogEntry>& tail);
  /// Pushes onto an undo or redo list, then keeps every list within its depth and all of them
  /// together within kMaxUndoBytes by dropping the oldest entries first.
  void pushUndoLocked(std::vector<UndoEntry>& list, std::uint64_t version, const Op& op,
                      Op inverse);
  void clearUndoLocked();
  void clearRedoLocked(const std::string& author);

  mutable std::mutex mutex_;
  DocumentRecord record_;
  Document doc_;
  std::shared_ptr<const Document> snapshot_;
  /// doc_ as applied by the op being committed (renderAheadLocked); null otherwise.
  std::shared_ptr<const Document> pending_;
  Store& store_;
  FrameService* frames_;
  std::map<std::int64_t, ClientEntry> clients_;
  std::map<std::string, std::vector<UndoEntry>> done_, undone_;
  std::size_t undoBytes_ = 0;
  std::vector<Touch> touches_;  ///< footprints of recent ops, oldest first
  std::uint64_t lastSnapshotVersion_ = 0;
  Limits limits_;
};

/// All documents: the ones in memory and the store behind them.
class Hub {
 public:
  Hub(Store& store, FrameService* frames, Limits limits, std::string ownerToken);

  const Limits& limits() const { return limits_; }
  const std::string& ownerToken() const { return owner_; }
  Store& store() { return store_; }

  /// The live session of a document, loaded from the store on first use; a problem with pointer
  /// "" and message "not-found" when there is no such document.
  Result<std::shared_ptr<Session>> open(const std::string& id);
  /// Creates a document (new id and tokens unless `id` is given).
  Result<DocumentRecord> create(const std::string& name, Document doc,
                                std::optional<std::string> id = std::nullopt);
  /// Deletes a document and closes its clients.
  Result<bool> remove(const std::string& id);
  /// On an empty store: creates the examples under their ids. Returns how many were created.
  Result<int> seedExamples();
  /// The document as it was at `version`: the newest snapshot at or below it plus the log.
  Result<Document> documentAt(const std::string& id, std::uint64_t version);

  std::int64_t nextClientId();

  /// Meshes a document may name: the procedural ones and every uploaded OBJ ("obj-N").
  void registerMesh(const std::string& name);
  bool hasMesh(const std::string& name) const;
  /// The server's own limits on an op, beyond core's validation: a stroke's length, a mesh that
  /// exists. Pointers are relative to the op.
  std::vector<Problem> checkOpLimits(const Op& op) const;

 private:
  /// The document at `untilVersion` (its newest snapshot at or below, plus the log); the
  /// snapshot's version goes to `snapshotVersion` when given.
  Result<Document> load(const std::string& id, std::uint64_t untilVersion,
                        std::uint64_t* snapshotVersion = nullptr);

  Store& store_;
  FrameService* frames_;
  Limits limits_;
  std::string owner_;
  std::mutex mutex_;
  std::map<std::string, std::shared_ptr<Session>> sessions_;
  std::int64_t nextClient_ = 1;
  mutable std::mutex meshMutex_;
  std::set<std::string> meshes_{"sphere", "torus", "vase", "plane"};
};

/// The budget of a document's size: its layers' texels (Limits::maxLayerTexels), with `extra`
/// configurations more than it has (an add-configuration about to apply). Empty when it fits.
std::vector<Problem> checkDocumentBudget(const Document& doc, const Limits& limits,
                                         int extraConfigurations = 0);

/// Ops that change no pixel of any view (renaming, selecting a configuration).
bool opChangesPixels(const Op& op);

}  // namespace glint::server
