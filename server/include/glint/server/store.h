// Durable storage of documents: one SQLite database in WAL mode under the data folder
// (docs/storage.md has the schema, the blob format and the measurements behind them).
//
// Tables: documents (id, name, tokens, current version); ops (the log: one row per version with
// its metadata: author id and display name, the client's sequence number, kind, the session's
// undo footprint, time); op_payloads (each row's op, inverse and effect as protocol JSON, apart
// from the metadata so that reading the metadata never drags a payload); snapshots (whole
// documents at some versions, so that loading replays only the log after the newest); blobs
// (large texel payloads cut out of all of those, stored once by SHA-256 and compressed:
// blob_text.h, blob_codec.h); doc_blobs (which document uses which blob, so that deleting a
// document frees the blobs no other one uses); images (the files uploaded into layers, kept as
// sent).
//
// The API speaks protocol JSON text: what a caller writes is what it reads back, byte for byte;
// the blobs are cut out on the way in and put back on the way out, inside the Store.
//
// Every write is one transaction with synchronous=FULL: when a call returns success the change
// is on disk and survives a crash (kill -9, power loss), so the server may acknowledge it. The
// Store is safe to use from several threads (one connection behind a mutex; hashing,
// compression and base64 run outside it). SQLite's header stays in store.cpp.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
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

struct StoreOptions {
  /// Copy the WAL into the database on a background thread once it passes 1,000 pages (the
  /// server). Off: only checkpointNow() and the last close do (tests). No commit checkpoints.
  bool backgroundCheckpoints = true;
  /// Runs on the checkpointer's thread before each checkpoint (the server yields to frames).
  std::function<void()> beforeCheckpoint;
};

class Store {
 public:
  /// Opens (creating when needed) DATA_DIR/glint.db; the folder is created with mode 0700.
  static Result<std::unique_ptr<Store>> open(const std::string& dataDir, StoreOptions options = {});
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  /// Inserts a document with its first snapshot (at record.version).
  Result<bool> createDocument(const DocumentRecord& record, const std::string& documentJson);
  std::vector<DocumentRecord> listDocuments();
  std::optional<DocumentRecord> findDocument(const std::string& id);
  Result<bool> renameDocument(const std::string& id, const std::string& name);
  /// Replaces a document's capability tokens (a share link revoked).
  Result<bool> setTokens(const std::string& id, const std::string& editToken,
                         const std::string& viewToken);
  /// Deletes the document with its log, snapshots and images, and the blobs no other document
  /// uses.
  Result<bool> deleteDocument(const std::string& id);

  /// Appends log entries (consecutive versions) and sets the document's version to the last
  /// one's, all in one transaction: all are durable, or none is.
  Result<bool> appendLog(const std::string& id, const std::vector<LogEntry>& entries);
  Result<bool> writeSnapshot(const std::string& id, const Snapshot& snapshot);
  /// The newest snapshot at or below `maxVersion`.
  std::optional<Snapshot> latestSnapshot(const std::string& id,
                                         std::uint64_t maxVersion = UINT64_MAX);
  /// Log entries with since < version <= until, oldest first, at most `limit`, with the
  /// payloads `columns` asks for (each costs reading and expanding its blobs).
  std::vector<LogEntry> log(const std::string& id, std::uint64_t since = 0,
                            std::uint64_t until = UINT64_MAX, std::size_t limit = SIZE_MAX,
                            LogColumns columns = LogColumns::All);
  /// One whole log row (every payload), or nullopt when there is none at that version.
  std::optional<LogEntry> logEntry(const std::string& id, std::uint64_t version);

  /// Keeps a file as sent (an upload); its id. A file over 1 MiB is written a part of 1 MiB per
  /// transaction, so that other commits wait for one part at most; `betweenParts` runs before
  /// each (the server's imports yield to frames there).
  Result<std::int64_t> putImage(const std::string& docId, const std::string& name,
                                const std::string& format, std::span<const std::uint8_t> bytes,
                                const std::function<void()>& betweenParts = {});
  Result<bool> deleteImage(std::int64_t id);
  std::optional<StoredImage> image(std::int64_t id);
  /// The ids of the stored files of a format ("obj"), without their bytes.
  std::vector<std::int64_t> imageIdsOfFormat(const std::string& format);

  /// Copies the WAL's committed pages into the database file now (a PASSIVE checkpoint).
  Result<bool> checkpointNow();
  /// SQLite's PRAGMA integrity_check: "ok" when the database is sound.
  std::string integrityCheck();
  /// What the blobs table holds.
  BlobStats blobStats();
  /// Bytes of the database in use (pages in use times the page size, the WAL's included).
  std::uint64_t usedBytes();
  /// The database file's path.
  const std::string& path() const;

  struct Impl;

 private:
  explicit Store(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace glint::server
