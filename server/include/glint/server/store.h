// Durable storage of documents: one SQLite database in WAL mode under the data folder.
//
// Tables: documents (id, name, tokens, current version), ops (the log: one row per version, with
// author, the client's sequence number, the op and its inverse as protocol JSON), snapshots
// (whole documents at some versions, so that loading replays only the ops after the newest),
// and images (the files uploaded into layers, kept as sent).
//
// Every write is one transaction with synchronous=FULL: when a call returns success the change
// is on disk and survives a crash (kill -9, power loss), so the server may acknowledge it. The
// Store is safe to use from several threads (one connection behind a mutex). SQLite's header
// stays in store.cpp.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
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

struct LogEntry {
  std::uint64_t version = 0;    ///< the document's version after this entry
  std::string author;           ///< the client's name (REST: "rest" or the given author)
  std::int64_t clientSeq = -1;  ///< the client's sequence number; -1 when there was none
  LogKind kind = LogKind::Op;
  std::string op;       ///< protocol JSON of what was applied (Replace: the whole document)
  std::string inverse;  ///< protocol JSON of its inverse ("" for Replace)
  std::int64_t timeMs = 0;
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

class Store {
 public:
  /// Opens (creating when needed) DATA_DIR/glint.db; the folder is created with mode 0700.
  static Result<std::unique_ptr<Store>> open(const std::string& dataDir);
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
  /// Deletes the document with its log, snapshots and images.
  Result<bool> deleteDocument(const std::string& id);

  /// Appends log entries (consecutive versions) and sets the document's version to the last
  /// one's, all in one transaction: all are durable, or none is.
  Result<bool> appendLog(const std::string& id, const std::vector<LogEntry>& entries);
  Result<bool> writeSnapshot(const std::string& id, const Snapshot& snapshot);
  /// The newest snapshot at or below `maxVersion`.
  std::optional<Snapshot> latestSnapshot(const std::string& id,
                                         std::uint64_t maxVersion = UINT64_MAX);
  /// Log entries with since < version <= until, oldest first, at most `limit`.
  std::vector<LogEntry> log(const std::string& id, std::uint64_t since = 0,
                            std::uint64_t until = UINT64_MAX, std::size_t limit = SIZE_MAX);

  Result<std::int64_t> putImage(const StoredImage& image);
  std::optional<StoredImage> image(std::int64_t id);
  /// Every stored file of a format ("obj": the uploaded meshes), oldest first.
  /// The ids of the stored files of a format ("obj"), without their bytes.
  std::vector<std::int64_t> imageIdsOfFormat(const std::string& format);

  /// SQLite's PRAGMA integrity_check: "ok" when the database is sound.
  std::string integrityCheck();
  /// The database file's path.
  const std::string& path() const;

  struct Impl;

 private:
  explicit Store(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace glint::server
