// SQLite behind store.h. One connection, serialised by a mutex: writes are short transactions
// and SQLite serialises writers anyway; reads are small (the server keeps live documents in
// memory and reads the log only to load a document or answer a history query).
#include "glint/server/store.h"

#include <sqlite3.h>
#include <sys/stat.h>

#include <chrono>
#include <filesystem>
#include <mutex>
#include <system_error>

namespace glint::server {

namespace {

std::int64_t nowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS documents (
  id TEXT PRIMARY KEY,
  name TEXT NOT NULL,
  edit_token TEXT NOT NULL,
  view_token TEXT NOT NULL,
  version INTEGER NOT NULL,
  created_ms INTEGER NOT NULL,
  updated_ms INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS ops (
  doc_id TEXT NOT NULL REFERENCES documents(id) ON DELETE CASCADE,
  version INTEGER NOT NULL,
  author TEXT NOT NULL,
  client_seq INTEGER NOT NULL,
  kind TEXT NOT NULL,
  op TEXT NOT NULL,
  inverse TEXT NOT NULL,
  time_ms INTEGER NOT NULL,
  PRIMARY KEY (doc_id, version)
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS snapshots (
  doc_id TEXT NOT NULL REFERENCES documents(id) ON DELETE CASCADE,
  version INTEGER NOT NULL,
  document TEXT NOT NULL,
  PRIMARY KEY (doc_id, version)
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS images (
  id INTEGER PRIMARY KEY,
  doc_id TEXT NOT NULL REFERENCES documents(id) ON DELETE CASCADE,
  name TEXT NOT NULL,
  format TEXT NOT NULL,
  bytes BLOB NOT NULL,
  time_ms INTEGER NOT NULL
);
)sql";

/// A prepared statement that finalizes itself.
class Statement {
 public:
  Statement(sqlite3* db, const char* sql) {
    rc_ = sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr);
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  bool ok() const { return rc_ == SQLITE_OK; }
  Statement& bind(int i, const std::string& s) {
    sqlite3_bind_text(stmt_, i, s.data(), static_cast<int>(s.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Statement& bind(int i, std::int64_t v) {
    sqlite3_bind_int64(stmt_, i, v);
    return *this;
  }
  Statement& bindBlob(int i, const std::vector<std::uint8_t>& bytes) {
    sqlite3_bind_blob(stmt_, i, bytes.data(), static_cast<int>(bytes.size()), SQLITE_TRANSIENT);
    return *this;
  }
  /// SQLITE_ROW, SQLITE_DONE or an error code.
  int step() { return sqlite3_step(stmt_); }
  std::string text(int col) const {
    const auto* p = sqlite3_column_text(stmt_, col);
    return p ? std::string(reinterpret_cast<const char*>(p),
                           static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col)))
             : std::string();
  }
  std::int64_t integer(int col) const { return sqlite3_column_int64(stmt_, col); }
  std::vector<std::uint8_t> blob(int col) const {
    const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(stmt_, col));
    return p ? std::vector<std::uint8_t>(
                   p, p + static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col)))
             : std::vector<std::uint8_t>();
  }

 private:
  sqlite3_stmt* stmt_ = nullptr;
  int rc_ = SQLITE_ERROR;
};

DocumentRecord readRecord(const Statement& s) {
  DocumentRecord r;
  r.id = s.text(0);
  r.name = s.text(1);
  r.editToken = s.text(2);
  r.viewToken = s.text(3);
  r.version = static_cast<std::uint64_t>(s.integer(4));
  r.createdMs = s.integer(5);
  r.updatedMs = s.integer(6);
  return r;
}

std::optional<LogKind> logKindFromName(const std::string& name) {
  for (LogKind k : {LogKind::Op, LogKind::Undo, LogKind::Redo, LogKind::Replace})
    if (name == logKindName(k)) return k;
  return std::nullopt;
}

}  // namespace

const char* logKindName(LogKind kind) {
  switch (kind) {
    case LogKind::Op:
      return "op";
    case LogKind::Undo:
      return "undo";
    case LogKind::Redo:
      return "redo";
    case LogKind::Replace:
      return "replace";
  }
  return "op";
}

struct Store::Impl {
  sqlite3* db = nullptr;
  std::string path;
  std::mutex mutex;

  ~Impl() { sqlite3_close(db); }

  Problem error(const std::string& what) const {
    return Problem{"", "storage: " + what + ": " + sqlite3_errmsg(db)};
  }
  bool exec(const char* sql) {
    return sqlite3_exec(db, sql, nullptr, nullptr, nullptr) == SQLITE_OK;
  }

  /// Runs `body` in a transaction; rolls back when it returns false.
  template <typename F>
  Result<bool> transaction(const std::string& what, F body) {
    if (!exec("BEGIN IMMEDIATE")) return error(what);
    if (!body()) {
      Problem p = error(what);
      exec("ROLLBACK");
      return p;
    }
    if (!exec("COMMIT")) {
      Problem p = error(what);
      exec("ROLLBACK");
      return p;
    }
    return true;
  }
};

Store::Store(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Store::~Store() = default;

Result<std::unique_ptr<Store>> Store::open(const std::string& dataDir) {
  std::error_code ec;
  std::filesystem::create_directories(dataDir, ec);
  if (ec) return Problem{"", "cannot create the data folder " + dataDir + ": " + ec.message()};
  ::chmod(dataDir.c_str(), 0700);
  auto impl = std::make_unique<Impl>();
  impl->path = (std::filesystem::path(dataDir) / "glint.db").string();
  if (sqlite3_open_v2(impl->path.c_str(), &impl->db,
                      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                      nullptr) != SQLITE_OK)
    return impl->error("cannot open " + impl->path);
  sqlite3_busy_timeout(impl->db, 5000);
  // WAL: readers never block the writer; synchronous=FULL: a committed transaction survives
  // power loss, not only a process crash, so an ack is a promise.
  if (!impl->exec("PRAGMA journal_mode=WAL") || !impl->exec("PRAGMA synchronous=FULL") ||
      !impl->exec("PRAGMA foreign_keys=ON") || !impl->exec(kSchema))
    return impl->error("cannot prepare " + impl->path);
  return std::unique_ptr<Store>(new Store(std::move(impl)));
}

const std::string& Store::path() const {
  return impl_->path;
}

Result<bool> Store::createDocument(const DocumentRecord& r, const std::string& documentJson) {
  std::lock_guard lock(impl_->mutex);
  sqlite3* db = impl_->db;
  return impl_->transaction("create document " + r.id, [&] {
    Statement ins(db,
                  "INSERT INTO documents (id, name, edit_token, view_token, version, created_ms, "
                  "updated_ms) VALUES (?, ?, ?, ?, ?, ?, ?)");
    const std::int64_t now = nowMs();
    ins.bind(1, r.id).bind(2, r.name).bind(3, r.editToken).bind(4, r.viewToken);
    ins.bind(5, static_cast<std::int64_t>(r.version)).bind(6, now).bind(7, now);
    if (ins.step() != SQLITE_DONE) return false;
    Statement snap(db, "INSERT INTO snapshots (doc_id, version, document) VALUES (?, ?, ?)");
    snap.bind(1, r.id).bind(2, static_cast<std::int64_t>(r.version)).bind(3, documentJson);
    return snap.step() == SQLITE_DONE;
  });
}

std::vector<DocumentRecord> Store::listDocuments() {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db,
              "SELECT id, name, edit_token, view_token, version, created_ms, updated_ms FROM "
              "documents ORDER BY updated_ms DESC, id");
  std::vector<DocumentRecord> out;
  while (s.step() == SQLITE_ROW) out.push_back(readRecord(s));
  return out;
}

std::optional<DocumentRecord> Store::findDocument(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db,
              "SELECT id, name, edit_token, view_token, version, created_ms, updated_ms FROM "
              "documents WHERE id = ?");
  s.bind(1, id);
  if (s.step() != SQLITE_ROW) return std::nullopt;
  return readRecord(s);
}

Result<bool> Store::renameDocument(const std::string& id, const std::string& name) {
  std::lock_guard lock(impl_->mutex);
  return impl_->transaction("rename " + id, [&] {
    Statement s(impl_->db, "UPDATE documents SET name = ?, updated_ms = ? WHERE id = ?");
    s.bind(1, name).bind(2, nowMs()).bind(3, id);
    return s.step() == SQLITE_DONE;
  });
}

Result<bool> Store::setTokens(const std::string& id, const std::string& editToken,
                              const std::string& viewToken) {
  std::lock_guard lock(impl_->mutex);
  return impl_->transaction("new tokens for " + id, [&] {
    Statement s(impl_->db, "UPDATE documents SET edit_token = ?, view_token = ? WHERE id = ?");
    s.bind(1, editToken).bind(2, viewToken).bind(3, id);
    return s.step() == SQLITE_DONE;
  });
}

Result<bool> Store::deleteDocument(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  return impl_->transaction("delete " + id, [&] {
    Statement s(impl_->db, "DELETE FROM documents WHERE id = ?");
    s.bind(1, id);
    return s.step() == SQLITE_DONE;
  });
}

Result<bool> Store::appendLog(const std::string& id, const std::vector<LogEntry>& entries) {
  if (entries.empty()) return true;
  std::lock_guard lock(impl_->mutex);
  sqlite3* db = impl_->db;
  return impl_->transaction("append to the log of " + id, [&] {
    for (const LogEntry& e : entries) {
      Statement one(db,
                    "INSERT INTO ops (doc_id, version, author, client_seq, kind, op, inverse, "
                    "time_ms) VALUES (?, ?, ?, ?, ?, ?, ?, ?)");
      one.bind(1, id).bind(2, static_cast<std::int64_t>(e.version)).bind(3, e.author);
      one.bind(4, e.clientSeq).bind(5, std::string(logKindName(e.kind))).bind(6, e.op);
      one.bind(7, e.inverse).bind(8, e.timeMs ? e.timeMs : nowMs());
      if (one.step() != SQLITE_DONE) return false;
    }
    Statement up(db, "UPDATE documents SET version = ?, updated_ms = ? WHERE id = ?");
    up.bind(1, static_cast<std::int64_t>(entries.back().version)).bind(2, nowMs()).bind(3, id);
    return up.step() == SQLITE_DONE && sqlite3_changes(db) == 1;
  });
}

Result<bool> Store::writeSnapshot(const std::string& id, const Snapshot& snapshot) {
  std::lock_guard lock(impl_->mutex);
  return impl_->transaction("snapshot " + id, [&] {
    Statement s(impl_->db,
                "INSERT OR REPLACE INTO snapshots (doc_id, version, document) VALUES (?, ?, ?)");
    s.bind(1, id).bind(2, static_cast<std::int64_t>(snapshot.version)).bind(3, snapshot.document);
    return s.step() == SQLITE_DONE;
  });
}

std::optional<Snapshot> Store::latestSnapshot(const std::string& id, std::uint64_t maxVersion) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db,
              "SELECT version, document FROM snapshots WHERE doc_id = ? AND version <= ? ORDER BY "
              "version DESC LIMIT 1");
  s.bind(1, id).bind(2, static_cast<std::int64_t>(std::min<std::uint64_t>(maxVersion, INT64_MAX)));
  if (s.step() != SQLITE_ROW) return std::nullopt;
  return Snapshot{static_cast<std::uint64_t>(s.integer(0)), s.text(1)};
}

std::vector<LogEntry> Store::log(const std::string& id, std::uint64_t since, std::uint64_t until,
                                 std::size_t limit) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db,
              "SELECT version, author, client_seq, kind, op, inverse, time_ms FROM ops WHERE "
              "doc_id = ? AND version > ? AND version <= ? ORDER BY version LIMIT ?");
  s.bind(1, id).bind(2, static_cast<std::int64_t>(std::min<std::uint64_t>(since, INT64_MAX)));
  s.bind(3, static_cast<std::int64_t>(std::min<std::uint64_t>(until, INT64_MAX)));
  s.bind(4, static_cast<std::int64_t>(std::min<std::size_t>(limit, INT64_MAX)));
  std::vector<LogEntry> out;
  while (s.step() == SQLITE_ROW) {
    LogEntry e;
    e.version = static_cast<std::uint64_t>(s.integer(0));
    e.author = s.text(1);
    e.clientSeq = s.integer(2);
    e.kind = logKindFromName(s.text(3)).value_or(LogKind::Op);
    e.op = s.text(4);
    e.inverse = s.text(5);
    e.timeMs = s.integer(6);
    out.push_back(std::move(e));
  }
  return out;
}

Result<std::int64_t> Store::putImage(const StoredImage& image) {
  std::lock_guard lock(impl_->mutex);
  std::int64_t id = 0;
  Result<bool> done = impl_->transaction("store image", [&] {
    Statement s(impl_->db,
                "INSERT INTO images (doc_id, name, format, bytes, time_ms) VALUES (?, ?, ?, ?, ?)");
    s.bind(1, image.docId).bind(2, image.name).bind(3, image.format).bindBlob(4, image.bytes);
    s.bind(5, nowMs());
    if (s.step() != SQLITE_DONE) return false;
    id = sqlite3_last_insert_rowid(impl_->db);
    return true;
  });
  if (!done) return done.problems();
  return id;
}

std::optional<StoredImage> Store::image(std::int64_t id) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db, "SELECT id, doc_id, name, format, bytes FROM images WHERE id = ?");
  s.bind(1, id);
  if (s.step() != SQLITE_ROW) return std::nullopt;
  return StoredImage{s.integer(0), s.text(1), s.text(2), s.text(3), s.blob(4)};
}

std::vector<std::int64_t> Store::imageIdsOfFormat(const std::string& format) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db, "SELECT id FROM images WHERE format = ? ORDER BY id");
  s.bind(1, format);
  std::vector<std::int64_t> out;
  while (s.step() == SQLITE_ROW) out.push_back(s.integer(0));
  return out;
}

std::string Store::integrityCheck() {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db, "PRAGMA integrity_check");
  std::string out;
  while (s.step() == SQLITE_ROW) out += (out.empty() ? "" : "\n") + s.text(0);
  return out;
}

}  // namespace glint::server
