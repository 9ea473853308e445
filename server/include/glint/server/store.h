// Durable storage of documents behind one interface, with two engines: SQLite in WAL mode under
// the data folder (the default, store_sqlite.cpp) and PostgreSQL, shared by the nodes of a cluster
// (store_postgres.cpp). docs/storage.md has the schema, the blob format and the measurements
// behind them; docs/cluster.md the leases.
//
// Tables: documents (id, name, tokens, current version); ops (the log: one row per version with
// its metadata: author id and display name, the client's sequence number, kind, the session's
// undo footprint, time); op_payloads (each row's op, inverse and effect as protocol JSON, apart
// from the metadata so that reading the metadata never drags a payload); snapshots (whole
// documents at some versions, so that loading replays only the log after the newest); blobs
// (large texel payloads cut out of all of those, stored once by SHA-256 and compressed:
// blob_text.h, blob_codec.h); doc_blobs (which document uses which blob, so that deleting a
// document frees the blobs no other one uses); images (the files uploaded into layers, kept as
// sent); leases (which server process owns which document, and since which epoch); settings
// (values every process of a cluster shares); named_versions (names given to versions of a
// document, "approved for shot 12": unique per document, deleted with it); comments and
// comment_replies (review comments pinned to a light, a camera and a point, with their threads:
// deleted with their document, replies with their comment).
//
// The API speaks protocol JSON text: what a caller writes is what it reads back, byte for byte;
// the blobs are cut out on the way in and put back on the way out, inside the Store.
//
// Every write is one transaction, durable when the call returns (SQLite: synchronous=FULL;
// PostgreSQL: its WAL flushed at commit), so the server may acknowledge it. A Store is safe to
// use from several threads (hashing, compression and base64 run outside its lock). The engines'
// headers stay in their own translation units.
//
// Ownership (a cluster: several processes on one PostgreSQL). A process holds a document through
// a lease: a row naming the holder, an epoch, and an expiry on the database's clock. Taking a
// lease that another holder let expire raises the epoch. Writes of a document's log and
// snapshots carry the writer's Fence (holder and epoch), and the transaction refuses them unless
// the lease row still names that holder at that epoch; the row is locked for the transaction, so
// a takeover waits for a commit in progress and then sees it. A process that was paused past its
// lease (SIGSTOP, a long GC, a network split) and wakes up after another took over can therefore
// never write again (the fencing tokens of Kleppmann's "How to do distributed locking", 2016).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "glint/core/result.h"

namespace glint::server {

struct DocumentRecord {
  std::string id;
  std::string name;
  std::string editToken;
  std::string viewToken;
  std::uint64_t version = 0;
  std::int64_t createdMs = 0;
  std::int64_t updatedMs = 0;
};

/// What a log row records.
enum class LogKind { Op, Undo, Redo, Replace };
const char* logKindName(LogKind kind);

/// One row of the log. The fields after timeMs came later; they are last so that older
/// brace-initialised entries keep their meaning.
struct LogEntry {
  std::uint64_t version = 0;    ///< the document's version after this entry
  std::string author;           ///< the author's stable id (rows from before ids: the name)
  std::int64_t clientSeq = -1;  ///< the client's sequence number; -1 when there was none
  LogKind kind = LogKind::Op;
  std::string op;       ///< protocol JSON of what was applied (Replace: the whole document)
  std::string inverse;  ///< protocol JSON of its inverse ("" for Replace)
  std::int64_t timeMs = 0;
  /// Protocol JSON of the op's effect (core's effectOf: its result as data, e.g. set-curves for
  /// a sketch-fit), which a load applies instead of the op; "" for Replace and for rows written
  /// before effects were stored.
  std::string effect;
  /// The author's display name when the row was written; rows from before display names, and
  /// rows written with none, read back `author`.
  std::string authorName;
  /// Opaque JSON text the session writes (its undo footprint); "" when none.
  std::string footprint;
};

/// Which payloads a log read returns. The metadata (version, author, authorName, clientSeq,
/// kind, footprint, timeMs) always comes; a payload not asked for is "".
enum class LogColumns : unsigned {
  Metadata = 0,
  Op = 1u << 0,
  Inverse = 1u << 1,
  Effect = 1u << 2,
  /// The effect, and the op only where there is no effect (Replace rows, rows written before
  /// effects were stored): what replaying the log needs.
  Replay = 1u << 3,
  All = Op | Inverse | Effect,
};
constexpr LogColumns operator|(LogColumns a, LogColumns b) {
  return static_cast<LogColumns>(static_cast<unsigned>(a) | static_cast<unsigned>(b));
}
constexpr bool has(LogColumns set, LogColumns c) {
  return (static_cast<unsigned>(set) & static_cast<unsigned>(c)) != 0;
}

/// What the blobs table holds.
struct BlobStats {
  std::uint64_t blobs = 0;
  std::uint64_t rawBytes = 0;     ///< their bytes as written
  std::uint64_t storedBytes = 0;  ///< compressed, as stored
};

struct Snapshot {
  std::uint64_t version = 0;
  std::string document;  ///< protocol JSON
};

struct StoredImage {
  std::int64_t id = 0;
  std::string docId;
  std::string name;
  std::string format;
  std::vector<std::uint8_t> bytes;
};

/// A pipeline's hook on a document (webhooks; webhooks.h delivers its events).
struct Webhook {
  std::int64_t id = 0;  ///< numbered by the store (ignored on a write)
  std::string docId;
  std::string url;                  ///< where its events are POSTed
  std::vector<std::string> events;  ///< the events it asks for (kWebhookEvents)
  std::string secret;               ///< the key of its deliveries' signatures
  std::int64_t createdMs = 0;       ///< when it was registered (0 on a write: now)
  bool operator==(const Webhook&) const = default;
};

/// A name given to a version of a document (named_versions).
struct NamedVersion {
  std::string name;           ///< unique within its document
  std::uint64_t version = 0;  ///< the version it names
  std::string author;         ///< the namer's author id
  std::string authorName;     ///< the namer's display name then
  std::int64_t timeMs = 0;    ///< when it was named (0 on a write: now)
  bool operator==(const NamedVersion&) const = default;
};

/// A reply in a comment's thread (comment_replies).
struct StoredReply {
  std::string author;       ///< the author's public id (assigned by the server)
  std::string authorName;   ///< their display name then
  std::int64_t timeMs = 0;  ///< when (0 on a write: now)
  std::string text;
  bool operator==(const StoredReply&) const = default;
};

/// A comment on a document (comments), with its thread. The store keeps the pin as the protocol
/// JSON text it is given (protocol::encodeCommentPin), byte for byte, and judges none of it.
struct StoredComment {
  std::int64_t id = 0;        ///< numbered by the store, unique in it (ignored on a write)
  std::uint64_t version = 0;  ///< the document version it was written on
  std::string author;         ///< the writer's public id
  std::string authorName;     ///< their display name then
  std::int64_t timeMs = 0;    ///< when (0 on a write: now)
  std::string text;
  std::string pin;  ///< protocol JSON text of the light, camera and point
  bool resolved = false;
  /// Who last resolved or reopened it, their name then and when; empty and 0 while nobody has.
  std::string resolvedBy;
  std::string resolvedByName;
  std::int64_t resolvedMs = 0;
  std::vector<StoredReply> replies;  ///< oldest first
  bool operator==(const StoredComment&) const = default;
};

struct StoreOptions {
  /// SQLite: copy the WAL into the database on a background thread once it passes 1,000 pages
  /// (the server). Off: only checkpointNow() and the last close do (tests). No commit
  /// checkpoints. PostgreSQL checkpoints on its own.
  bool backgroundCheckpoints = true;
  /// Runs on the checkpointer's thread before each checkpoint (the server yields to frames).
  std::function<void()> beforeCheckpoint;
};

/// The writer of a document's log, for the lease check (see the header's "Ownership"). Epoch 0:
/// no check (a single process that owns every document of its store).
struct Fence {
  std::string holder;
  std::uint64_t epoch = 0;
  bool checked() const { return epoch != 0; }
};

/// The pointer of the problem a fenced write answers (the lease is another holder's now).
inline constexpr const char* kFencedPointer = "/lease";
/// True when `problems` say the write was refused by its fence.
bool wasFenced(const std::vector<Problem>& problems);

/// What asking for a lease found.
struct LeaseState {
  bool held = false;             ///< true: the caller holds it now, at `epoch`
  std::uint64_t epoch = 0;       ///< the lease's epoch (the caller's when held)
  std::string holder;            ///< who holds it ("" when nobody ever did)
  std::string url;               ///< where the holder is reached (its advertised URL)
  std::int64_t expiresInMs = 0;  ///< until it expires, on the database's clock (<= 0: expired)
};

class Store {
 public:
  /// Opens the store at `location`: a postgresql:// (or postgres://) URL, whose schema is
  /// brought up to date in one transaction; anything else is a data folder, in which
  /// glint.db is opened (created when needed; the folder gets mode 0700).
  static Result<std::unique_ptr<Store>> open(const std::string& location,
                                             StoreOptions options = {});
  /// True when `location` names a PostgreSQL database rather than a folder.
  static bool isDatabaseUrl(const std::string& location);

  virtual ~Store() = default;
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  /// Inserts a document with its first snapshot (at record.version).
  virtual Result<bool> createDocument(const DocumentRecord& record,
                                      const std::string& documentJson) = 0;
  virtual std::vector<DocumentRecord> listDocuments() = 0;
  virtual std::optional<DocumentRecord> findDocument(const std::string& id) = 0;
  virtual Result<bool> renameDocument(const std::string& id, const std::string& name) = 0;
  /// Replaces a document's capability tokens (a share link revoked).
  virtual Result<bool> setTokens(const std::string& id, const std::string& editToken,
                                 const std::string& viewToken) = 0;
  /// Deletes the document with its log, snapshots, images and lease, and the blobs no other
  /// document uses.
  virtual Result<bool> deleteDocument(const std::string& id) = 0;

  /// Appends log entries (consecutive versions) and sets the document's version to the last
  /// one's, all in one transaction: all are durable, or none is. A checked fence that is no
  /// longer the lease's answers a problem at kFencedPointer and writes nothing.
  virtual Result<bool> appendLog(const std::string& id, const std::vector<LogEntry>& entries,
                                 const Fence& fence = {}) = 0;
  virtual Result<bool> writeSnapshot(const std::string& id, const Snapshot& snapshot,
                                     const Fence& fence = {}) = 0;
  /// The newest snapshot at or below `maxVersion`.
  virtual std::optional<Snapshot> latestSnapshot(const std::string& id,
                                                 std::uint64_t maxVersion = UINT64_MAX) = 0;
  /// Log entries with since < version <= until, oldest first, at most `limit`, with the
  /// payloads `columns` asks for (each costs reading and expanding its blobs).
  virtual std::vector<LogEntry> log(const std::string& id, std::uint64_t since = 0,
                                    std::uint64_t until = UINT64_MAX, std::size_t limit = SIZE_MAX,
                                    LogColumns columns = LogColumns::All) = 0;
  /// One whole log row (every payload), or nullopt when there is none at that version.
  virtual std::optional<LogEntry> logEntry(const std::string& id, std::uint64_t version) = 0;

  // ---- webhooks ----

  /// Registers a hook on document `id` (whose record must exist): its id.
  virtual Result<std::int64_t> addWebhook(const std::string& id, const Webhook& hook) = 0;
  /// Deletes hook `hookId` of document `id`: false when the document has no such hook.
  virtual Result<bool> deleteWebhook(const std::string& id, std::int64_t hookId) = 0;
  /// The document's hooks, oldest first.
  virtual std::vector<Webhook> webhooks(const std::string& id) = 0;

  // ---- named versions ----

  /// Names a version of document `id`: true once stored; false, storing nothing, when the
  /// document has a version of that name already (names are unique per document). Carries the
  /// writer's fence as log writes do (a checked fence that is no longer the lease's answers a
  /// problem at kFencedPointer). Whether the version exists is the caller's to check.
  virtual Result<bool> addNamedVersion(const std::string& id, const NamedVersion& named,
                                       const Fence& fence = {}) = 0;
  /// Takes a name off: true when it was there, false when the document has no such name.
  virtual Result<bool> deleteNamedVersion(const std::string& id, const std::string& name,
                                          const Fence& fence = {}) = 0;
  /// The document's named versions, by version, then name.
  virtual std::vector<NamedVersion> namedVersions(const std::string& id) = 0;
  /// One of them, by its name.
  virtual std::optional<NamedVersion> namedVersion(const std::string& id,
                                                   const std::string& name) = 0;

  // ---- comments ----
  //
  // Writes carry the writer's fence as log writes do (a checked fence that is no longer the
  // lease's answers a problem at kFencedPointer). The budgets (limits::kMaxComments,
  // kMaxCommentReplies) are the caller's to check, before it writes.

  /// Stores a comment of document `id` with the replies it holds (an import brings its threads;
  /// a new comment has none): its id. A document that does not exist is a problem.
  virtual Result<std::int64_t> addComment(const std::string& id, const StoredComment& comment,
                                          const Fence& fence = {}) = 0;
  /// Adds `reply` to the end of comment `commentId`'s thread: false, storing nothing, when
  /// document `id` has no such comment.
  virtual Result<bool> addCommentReply(const std::string& id, std::int64_t commentId,
                                       const StoredReply& reply, const Fence& fence = {}) = 0;
  /// Resolves (`resolved`) or reopens comment `commentId`, recording who (`author`, `authorName`)
  /// and when (`timeMs`, 0: now); false when document `id` has no such comment.
  virtual Result<bool> setCommentResolved(const std::string& id, std::int64_t commentId,
                                          bool resolved, const std::string& author,
                                          const std::string& authorName, std::int64_t timeMs,
                                          const Fence& fence = {}) = 0;
  /// Deletes a comment and its thread: false when document `id` has no such comment.
  virtual Result<bool> deleteComment(const std::string& id, std::int64_t commentId,
                                     const Fence& fence = {}) = 0;
  /// The document's comments with their threads, oldest first (by id).
  virtual std::vector<StoredComment> comments(const std::string& id) = 0;
  /// One of them, when document `id` has it.
  virtual std::optional<StoredComment> comment(const std::string& id, std::int64_t commentId) = 0;
  /// How many comments document `id` holds (the kMaxComments budget).
  virtual std::size_t commentCount(const std::string& id) = 0;

  /// Keeps a file as sent (an upload); its id. A file over 1 MiB is written a part of 1 MiB per
  /// transaction, so that other commits wait for one part at most; `betweenParts` runs before
  /// each (the server's imports yield to frames there).
  virtual Result<std::int64_t> putImage(const std::string& docId, const std::string& name,
                                        const std::string& format,
                                        std::span<const std::uint8_t> bytes,
                                        const std::function<void()>& betweenParts = {}) = 0;
  virtual Result<bool> deleteImage(std::int64_t id) = 0;
  virtual std::optional<StoredImage> image(std::int64_t id) = 0;
  /// The ids of the stored files of a format ("obj"), without their bytes.
  virtual std::vector<std::int64_t> imageIdsOfFormat(const std::string& format) = 0;
  /// The stored files of a format, with their document, name and format but without their bytes.
  virtual std::vector<StoredImage> imagesOfFormat(const std::string& format) = 0;

  // ---- leases (see "Ownership" above) ----

  /// Takes the lease of document `id` for `holder` for `ttlMs` from now, when nobody holds it,
  /// its holder let it expire, or `holder` holds it already (then it is renewed at the same
  /// epoch). A new holder gets the epoch after the last one. Otherwise `held` is false and the
  /// state names the live holder. A problem: no such document, or the database failed.
  virtual Result<LeaseState> acquireLease(const std::string& id, const std::string& holder,
                                          const std::string& url, std::int64_t ttlMs) = 0;
  /// Extends the leases of `ids` that `holder` still holds by `ttlMs` from now, in one
  /// transaction; answers those it holds, with their epochs (a document missing from the answer
  /// was taken over, or deleted).
  virtual Result<std::vector<std::pair<std::string, std::uint64_t>>> renewLeases(
      const std::string& holder, const std::vector<std::string>& ids, std::int64_t ttlMs) = 0;
  /// renewLeases for one lease: false when `fence` no longer holds it.
  Result<bool> renewLease(const std::string& id, const Fence& fence, std::int64_t ttlMs);
  /// Lets a held lease expire now (a clean stop, an eviction), so that the next node need not
  /// wait for it. Its epoch stays.
  virtual Result<bool> releaseLease(const std::string& id, const Fence& fence) = 0;
  /// The lease of `id` as it is now (held is always false here).
  virtual std::optional<LeaseState> lease(const std::string& id) = 0;

  /// The value of a setting the store keeps for every process that opens it (the cluster's
  /// owner token); `initial` is written first when there is none yet, by whichever process
  /// asks first.
  virtual Result<std::string> setting(const std::string& key, const std::string& initial) = 0;

  // ---- upkeep and inspection ----

  /// SQLite: copies the WAL's committed pages into the database file now (a PASSIVE
  /// checkpoint). PostgreSQL: nothing to do.
  virtual Result<bool> checkpointNow() = 0;
  /// "ok" when the database is sound (SQLite's PRAGMA integrity_check; PostgreSQL: every log row
  /// has its payload and every link its blob).
  virtual std::string integrityCheck() = 0;
  /// What the blobs table holds.
  virtual BlobStats blobStats() = 0;
  /// Bytes the database holds (SQLite: pages in use, the WAL's included; PostgreSQL: the
  /// tables' and indexes' sizes).
  virtual std::uint64_t usedBytes() = 0;
  /// Where it is: the database file's path, or the URL without its password.
  virtual const std::string& location() const = 0;

 protected:
  Store() = default;
};

}  // namespace glint::server
