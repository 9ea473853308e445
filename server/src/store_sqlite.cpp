// SQLite behind store.h: the default engine, one file under the data folder. One connection,
// serialised by a mutex: writes are short transactions and SQLite serialises writers anyway. What
// costs time with large payloads (finding and decoding base64, SHA-256, compression, and the
// reverse on reads) runs outside the mutex; only the statements run inside it.
//
// A write goes in four steps: cut the blobs out of the JSON texts (no lock); ask which of them
// the database lacks (lock); compress those (no lock); then one transaction (lock) inserts the
// blobs still missing (compressing any that another thread freed meanwhile), their doc_blobs
// links and the rows. A read selects the rows and the packed blobs they name (lock), then
// unpacks, checks each blob against its hash and splices the base64 back (no lock).
#include "glint/server/store.h"

#include <sqlite3.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <system_error>
#include <thread>

#include "glint/server/task_runner.h"
#include "store_common.h"

namespace glint::server {

namespace {

using namespace store_detail;

/// The schema. Tables whose rows may be large are rowid tables with a separate unique index on
/// their key: an index holds only the key, so finding a row never reads another row's payload.
/// (The first schema keyed ops and snapshots WITHOUT ROWID: the row was its own key, so every
/// comparison of a B-tree search read the whole row of the cell it compared with, overflow
/// pages and all, and one small op read hundreds of MB of other documents' layers; see
/// docs/storage.md.)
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
  id INTEGER PRIMARY KEY,
  doc_id TEXT NOT NULL REFERENCES documents(id) ON DELETE CASCADE,
  version INTEGER NOT NULL,
  author TEXT NOT NULL,
  author_name TEXT NOT NULL,
  client_seq INTEGER NOT NULL,
  kind TEXT NOT NULL,
  footprint TEXT NOT NULL,
  time_ms INTEGER NOT NULL,
  UNIQUE (doc_id, version)
);
CREATE TABLE IF NOT EXISTS op_payloads (
  op_id INTEGER PRIMARY KEY REFERENCES ops(id) ON DELETE CASCADE,
  op TEXT NOT NULL,
  inverse TEXT NOT NULL,
  effect TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS snapshots (
  id INTEGER PRIMARY KEY,
  doc_id TEXT NOT NULL REFERENCES documents(id) ON DELETE CASCADE,
  version INTEGER NOT NULL,
  document TEXT NOT NULL,
  UNIQUE (doc_id, version)
);
CREATE TABLE IF NOT EXISTS blobs (
  id INTEGER PRIMARY KEY,
  hash BLOB NOT NULL UNIQUE,
  codec INTEGER NOT NULL,
  raw_bytes INTEGER NOT NULL,
  data BLOB NOT NULL
);
CREATE TABLE IF NOT EXISTS doc_blobs (
  doc_id TEXT NOT NULL REFERENCES documents(id) ON DELETE CASCADE,
  blob_id INTEGER NOT NULL,
  PRIMARY KEY (doc_id, blob_id)
) WITHOUT ROWID;
CREATE INDEX IF NOT EXISTS doc_blobs_by_blob ON doc_blobs (blob_id);
CREATE TABLE IF NOT EXISTS images (
  id INTEGER PRIMARY KEY,
  doc_id TEXT NOT NULL REFERENCES documents(id) ON DELETE CASCADE,
  name TEXT NOT NULL,
  format TEXT NOT NULL,
  bytes BLOB NOT NULL,
  time_ms INTEGER NOT NULL,
  parts INTEGER NOT NULL DEFAULT 0
);
CREATE TABLE IF NOT EXISTS image_parts (
  id INTEGER PRIMARY KEY,
  image_id INTEGER NOT NULL REFERENCES images(id) ON DELETE CASCADE,
  part INTEGER NOT NULL,
  bytes BLOB NOT NULL,
  UNIQUE (image_id, part)
);
CREATE TABLE IF NOT EXISTS leases (
  doc_id TEXT PRIMARY KEY REFERENCES documents(id) ON DELETE CASCADE,
  holder TEXT NOT NULL,
  url TEXT NOT NULL,
  epoch INTEGER NOT NULL,
  expires_ms INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS settings (
  key TEXT PRIMARY KEY,
  value TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS webhooks (
  id INTEGER PRIMARY KEY,
  doc_id TEXT NOT NULL REFERENCES documents(id) ON DELETE CASCADE,
  url TEXT NOT NULL,
  events TEXT NOT NULL,
  secret TEXT NOT NULL,
  created_ms INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS named_versions (
  id INTEGER PRIMARY KEY,
  doc_id TEXT NOT NULL REFERENCES documents(id) ON DELETE CASCADE,
  name TEXT NOT NULL,
  version INTEGER NOT NULL,
  author TEXT NOT NULL,
  author_name TEXT NOT NULL,
  time_ms INTEGER NOT NULL,
  UNIQUE (doc_id, name)
);
CREATE TABLE IF NOT EXISTS comments (
  id INTEGER PRIMARY KEY,
  doc_id TEXT NOT NULL REFERENCES documents(id) ON DELETE CASCADE,
  version INTEGER NOT NULL,
  author TEXT NOT NULL,
  author_name TEXT NOT NULL,
  time_ms INTEGER NOT NULL,
  text TEXT NOT NULL,
  pin TEXT NOT NULL,
  resolved INTEGER NOT NULL,
  resolved_by TEXT NOT NULL,
  resolved_by_name TEXT NOT NULL,
  resolved_ms INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS comment_replies (
  id INTEGER PRIMARY KEY,
  comment_id INTEGER NOT NULL REFERENCES comments(id) ON DELETE CASCADE,
  author TEXT NOT NULL,
  author_name TEXT NOT NULL,
  time_ms INTEGER NOT NULL,
  text TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS comments_by_doc ON comments (doc_id, id);
CREATE INDEX IF NOT EXISTS replies_by_comment ON comment_replies (comment_id, id);
CREATE INDEX IF NOT EXISTS images_by_doc ON images (doc_id);
CREATE INDEX IF NOT EXISTS images_by_format ON images (format, id);
)sql";

/// PRAGMA user_version of kSchema. The first schema (version 0: ops and snapshots WITHOUT
/// ROWID, op and inverse inline in ops, no blobs) is rebuilt into it by migrateFromFirst;
/// version 2 lacks images.parts and image_parts, which version 3 adds (its rows keep their
/// bytes inline, parts 0); version 4 adds leases and settings; version 5 named_versions (an
/// older database gets the table, empty, from kSchema's CREATE TABLE IF NOT EXISTS); version 6
/// comments and comment_replies (the same way); version 7 webhooks (the same way).
constexpr int kSchemaVersion = 7;

/// Takes a lease (Store::acquireLease): ?1 document, ?2 holder, ?3 URL, ?4 now, ?5 expiry (ms
/// since the epoch). Inserts it, or takes it over when it is the holder's own or has expired;
/// the epoch goes up when the holder changes (SET reads the row as it was). Returns the epoch
/// when taken, no row when another holder's lease still runs.
constexpr const char* kAcquireLeaseSql =
    "INSERT INTO leases (doc_id, holder, url, epoch, expires_ms) VALUES (?1, ?2, ?3, 1, ?5) "
    "ON CONFLICT (doc_id) DO UPDATE SET "
    "epoch = CASE WHEN leases.holder = excluded.holder THEN leases.epoch ELSE leases.epoch + 1 "
    "END, holder = excluded.holder, url = excluded.url, expires_ms = excluded.expires_ms "
    "WHERE leases.holder = excluded.holder OR leases.expires_ms <= ?4 RETURNING epoch";

/// A file larger than this is kept in parts of this size, one transaction each
/// (Store::putImage).
constexpr std::size_t kImagePartBytes = std::size_t{1} << 20;

/// A prepared statement that finalizes itself.
class Statement {
 public:
  Statement(sqlite3* db, const char* sql) {
    rc_ = sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr);
  }
  Statement(sqlite3* db, const std::string& sql) : Statement(db, sql.c_str()) {}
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
  /// Binds bytes that stay alive and unchanged until the statement is reset or finalized
  /// (SQLite reads them in place instead of copying a layer's worth).
  Statement& bindBlob(int i, std::span<const std::uint8_t> bytes) {
    // A zero-length blob, not NULL, when empty.
    static const std::uint8_t kNothing = 0;
    sqlite3_bind_blob64(stmt_, i, bytes.empty() ? &kNothing : bytes.data(), bytes.size(),
                        SQLITE_STATIC);
    return *this;
  }
  /// SQLITE_ROW, SQLITE_DONE or an error code.
  int step() { return sqlite3_step(stmt_); }
  /// Ready to step again with new bindings.
  void reset() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }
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

}  // namespace

/// WAL pages after a commit from which the checkpointer is nudged (SQLite's automatic
/// checkpoint threshold; 8 MiB of 8 KiB pages), and from which it no longer waits for a pause
/// (64 MiB).
constexpr int kCheckpointPages = 1000;
constexpr int kForcedCheckpointPages = 8192;
/// The pause in commits a checkpoint waits for.
constexpr std::chrono::milliseconds kCheckpointPause{300};

/// Copies the WAL into the database file on a thread of its own, over a connection of its own.
/// SQLite's automatic checkpoint runs inside whichever commit pushes the WAL past 1,000 pages:
/// an import (an 18 MB file and a 9 MB layer) made that commit copy the whole WAL into the
/// database and fsync it, under the store's mutex, while a small op of another document waited
/// behind it. A PASSIVE checkpoint on another connection waits for no reader and no writer, and
/// no writer waits for it (SQLite's WAL documentation, "Checkpointing"). It still takes the disk:
/// a commit's fsync queued behind a checkpoint's writes took 20 ms instead of 3. So it runs in
/// the background (task_runner.h, and the idle I/O class), after a pause of kCheckpointPause in
/// commits, or at once when the WAL has passed kForcedCheckpointPages.
class Checkpointer {
 public:
  Checkpointer(sqlite3* db, std::function<void()> before)
      : db_(db), before_(std::move(before)), thread_([this] { loop(); }) {}
  ~Checkpointer() {
    {
      std::lock_guard lock(mutex_);
      stopping_ = true;
    }
    wake_.notify_one();
    thread_.join();
    sqlite3_close(db_);
  }
  Checkpointer(const Checkpointer&) = delete;
  Checkpointer& operator=(const Checkpointer&) = delete;

  /// A commit left `pages` in the WAL. Cheap; called inside commits (the WAL hook).
  void committed(int pages) {
    {
      std::lock_guard lock(mutex_);
      pages_ = pages;
      lastCommit_ = std::chrono::steady_clock::now();
    }
    if (pages >= kCheckpointPages) wake_.notify_one();
  }

 private:
  void loop() {
    setThisThreadPriority(ThreadPriority::Background);
    syscall(SYS_ioprio_set, 1 /* IOPRIO_WHO_PROCESS */, 0, 3 << 13 /* IOPRIO_CLASS_IDLE */);
    std::unique_lock lock(mutex_);
    for (;;) {
      wake_.wait(lock, [this] { return stopping_ || pages_ >= kCheckpointPages; });
      // Wait for a pause in commits, unless the WAL is already large.
      while (!stopping_ && pages_ < kForcedCheckpointPages &&
             std::chrono::steady_clock::now() < lastCommit_ + kCheckpointPause)
        wake_.wait_until(lock, lastCommit_ + kCheckpointPause);
      if (stopping_) return;
      pages_ = 0;
      lock.unlock();
      if (before_) before_();
      // SQLITE_BUSY (another checkpoint runs) and errors leave the pages in the WAL, where every
      // reader still finds them; the next commit past the threshold tries again.
      sqlite3_wal_checkpoint_v2(db_, nullptr, SQLITE_CHECKPOINT_PASSIVE, nullptr, nullptr);
      lock.lock();
    }
  }

  sqlite3* db_;
  std::function<void()> before_;
  std::mutex mutex_;
  std::condition_variable wake_;
  int pages_ = 0;
  std::chrono::steady_clock::time_point lastCommit_{};
  bool stopping_ = false;
  std::thread thread_;  // last: starts once the rest exists
};

/// A mutex that serves its waiters in the order they came. std::mutex lets the thread that
/// unlocks take it back at once: a file written a part per transaction (putImage) kept another
/// document's waiting commit out for 60 ms, part after part.
class FairMutex {
 public:
  void lock() {
    std::unique_lock lock(mutex_);
    const std::uint64_t ticket = next_++;
    turn_.wait(lock, [&] { return serving_ == ticket; });
  }
  void unlock() {
    {
      std::lock_guard lock(mutex_);
      ++serving_;
    }
    turn_.notify_all();
  }

 private:
  std::mutex mutex_;
  std::condition_variable turn_;
  std::uint64_t next_ = 0;
  std::uint64_t serving_ = 0;
};

struct SqliteDb {
  sqlite3* db = nullptr;
  std::string path;
  FairMutex mutex;
  std::unique_ptr<Checkpointer> checkpointer;  // none: only checkpointNow() checkpoints

  ~SqliteDb() {
    checkpointer.reset();
    sqlite3_close(db);
  }

  Problem error(const std::string& what) const {
    return Problem{"", "storage: " + what + ": " + sqlite3_errmsg(db)};
  }
  bool exec(const char* sql) {
    return sqlite3_exec(db, sql, nullptr, nullptr, nullptr) == SQLITE_OK;
  }

  /// Set by a transaction's body that refuses for a reason of its own (a fence), not SQLite's.
  std::optional<Problem> refusal;

  /// Runs `body` in a transaction; rolls back when it returns false.
  template <typename F>
  Result<bool> transaction(const std::string& what, F body) {
    if (!exec("BEGIN IMMEDIATE")) return error(what);
    refusal.reset();
    if (!body()) {
      Problem p = refusal ? *refusal : error(what);
      refusal.reset();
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

  bool hasColumn(const char* table, const char* column) {
    Statement s(db, std::string("PRAGMA table_info(") + table + ")");
    while (s.step() == SQLITE_ROW)
      if (s.text(1) == column) return true;
    return false;
  }

  std::int64_t pragma(const char* sql) {
    Statement s(db, sql);
    return s.step() == SQLITE_ROW ? s.integer(0) : -1;
  }

  /// Brings a database of any earlier schema (or none) to kSchema, in one transaction: a crash
  /// or a failure leaves it as it was, and the next open tries again.
  Result<bool> migrate() {
    return transaction("migrate " + path, [&] {
      const std::int64_t version = pragma("PRAGMA user_version");
      if (version > kSchemaVersion) return false;  // written by a newer Glint
      // The first schema had op and inverse inline in ops: move its tables aside, make the new
      // ones, copy the rows across (cutting their blobs out) and drop the old tables.
      const bool first = version < kSchemaVersion && hasColumn("ops", "op");
      if (first && !exec("ALTER TABLE ops RENAME TO ops_v0; "
                         "ALTER TABLE snapshots RENAME TO snapshots_v0;"))
        return false;
      if (!exec(kSchema)) return false;
      if (!hasColumn("images", "parts") &&
          !exec("ALTER TABLE images ADD COLUMN parts INTEGER NOT NULL DEFAULT 0"))
        return false;
      // A file whose parts were still being written when the server stopped (parts -1).
      if (!exec("DELETE FROM images WHERE parts < 0")) return false;
      if (first && !migrateFromFirstLocked()) return false;
      return exec(("PRAGMA user_version = " + std::to_string(kSchemaVersion)).c_str());
    });
  }

  /// Copies ops_v0 and snapshots_v0 (the first schema) into the new tables, then drops them.
  /// Rows of documents that no longer exist are left behind. Old rows have no effect (the
  /// loader applies their ops), no footprint, and their author as display name.
  bool migrateFromFirstLocked() {
    {
      Statement rows(db,
                     "SELECT doc_id, version, author, client_seq, kind, op, inverse, time_ms FROM "
                     "ops_v0 WHERE doc_id IN (SELECT id FROM documents) ORDER BY doc_id, version");
      int rc = SQLITE_ROW;
      while ((rc = rows.step()) == SQLITE_ROW) {
        LogEntry e;
        const std::string docId = rows.text(0);
        e.version = static_cast<std::uint64_t>(rows.integer(1));
        e.author = e.authorName = rows.text(2);
        e.clientSeq = rows.integer(3);
        e.kind = logKindFromName(rows.text(4)).value_or(LogKind::Op);
        e.timeMs = rows.integer(7);
        BlobBatch batch;
        const std::string op = batch.cut(rows.text(5));
        const std::string inverse = batch.cut(rows.text(6));
        batch.packed.resize(batch.blobs.size());
        if (!storeBlobsLocked(docId, batch) || !insertLogRowLocked(docId, e, op, inverse, ""))
          return false;
      }
      if (rc != SQLITE_DONE) return false;
    }
    {
      Statement rows(db,
                     "SELECT doc_id, version, document FROM snapshots_v0 WHERE doc_id IN (SELECT "
                     "id FROM documents)");
      int rc = SQLITE_ROW;
      while ((rc = rows.step()) == SQLITE_ROW) {
        const std::string docId = rows.text(0);
        BlobBatch batch;
        const std::string document = batch.cut(rows.text(2));
        batch.packed.resize(batch.blobs.size());
        if (!storeBlobsLocked(docId, batch) ||
            !insertSnapshotLocked(docId, static_cast<std::uint64_t>(rows.integer(1)), document,
                                  false))
          return false;
      }
      if (rc != SQLITE_DONE) return false;
    }
    return exec("DROP TABLE ops_v0; DROP TABLE snapshots_v0;");
  }

  /// Under the lock, in a transaction: one log row, its texts already cut.
  bool insertLogRowLocked(const std::string& docId, const LogEntry& e, const std::string& op,
                          const std::string& inverse, const std::string& effect) {
    Statement row(db,
                  "INSERT INTO ops (doc_id, version, author, author_name, client_seq, kind, "
                  "footprint, time_ms) VALUES (?, ?, ?, ?, ?, ?, ?, ?)");
    row.bind(1, docId).bind(2, clamped(e.version)).bind(3, e.author);
    row.bind(4, e.authorName.empty() ? e.author : e.authorName).bind(5, e.clientSeq);
    row.bind(6, std::string(logKindName(e.kind))).bind(7, e.footprint);
    row.bind(8, e.timeMs ? e.timeMs : nowMs());
    if (row.step() != SQLITE_DONE) return false;
    Statement payload(db,
                      "INSERT INTO op_payloads (op_id, op, inverse, effect) VALUES (?, ?, ?, ?)");
    payload.bind(1, sqlite3_last_insert_rowid(db)).bind(2, op).bind(3, inverse).bind(4, effect);
    return payload.step() == SQLITE_DONE;
  }

  /// Packs the blobs of `batch` that the database lacks. Takes the lock to ask, and packs
  /// without it.
  void packMissing(BlobBatch& batch) {
    batch.packed.resize(batch.blobs.size());
    if (batch.blobs.empty()) return;
    std::vector<bool> missing(batch.blobs.size(), false);
    {
      std::lock_guard lock(mutex);
      Statement s(db, "SELECT 1 FROM blobs WHERE hash = ?");
      for (std::size_t i = 0; i < batch.blobs.size(); ++i) {
        s.bindBlob(1, hashBytes(batch.blobs[i].hash));
        missing[i] = s.step() != SQLITE_ROW;
        s.reset();
      }
    }
    batch.packWhere(missing);
  }

  /// Inserts the blobs of `batch` that are missing and links all of them to `docId`. In a
  /// transaction, under the lock.
  bool storeBlobsLocked(const std::string& docId, BlobBatch& batch) {
    if (batch.blobs.empty()) return true;
    Statement find(db, "SELECT id FROM blobs WHERE hash = ?");
    Statement insert(db, "INSERT INTO blobs (hash, codec, raw_bytes, data) VALUES (?, ?, ?, ?)");
    Statement link(db, "INSERT OR IGNORE INTO doc_blobs (doc_id, blob_id) VALUES (?, ?)");
    if (!find.ok() || !insert.ok() || !link.ok()) return false;
    for (std::size_t i = 0; i < batch.blobs.size(); ++i) {
      const blob::CutBlob& b = batch.blobs[i];
      find.bindBlob(1, hashBytes(b.hash));
      std::int64_t id = 0;
      const int found = find.step();
      if (found == SQLITE_ROW) id = find.integer(0);
      find.reset();
      if (found != SQLITE_ROW) {
        if (found != SQLITE_DONE) return false;
        // Packed earlier, unless another document's deletion freed it since we asked.
        if (!batch.packed[i]) batch.packed[i] = pack(b.bytes);
        const PackedBlob& p = *batch.packed[i];
        insert.bindBlob(1, hashBytes(b.hash));
        insert.bind(2, static_cast<std::int64_t>(p.codec));
        insert.bind(3, static_cast<std::int64_t>(p.rawBytes));
        insert.bindBlob(4, p.data);
        const int inserted = insert.step();
        insert.reset();
        if (inserted != SQLITE_DONE) return false;
        id = sqlite3_last_insert_rowid(db);
      }
      link.bind(1, docId).bind(2, id);
      const int linked = link.step();
      link.reset();
      if (linked != SQLITE_DONE) return false;
    }
    return true;
  }

  /// Supplies the packed blobs `expander` wants (under the lock).
  void fetchBlobsLocked(Expander& expander) {
    if (expander.empty()) return;
    Statement s(db, "SELECT codec, raw_bytes, data FROM blobs WHERE hash = ?");
    for (const blob::Sha256& hash : expander.wanted()) {
      s.bindBlob(1, hashBytes(hash));
      if (s.step() == SQLITE_ROW)
        expander.supply(hash, PackedBlob{static_cast<blob::Codec>(s.integer(0)),
                                         static_cast<std::uint64_t>(s.integer(1)), s.blob(2)});
      s.reset();
    }
  }

  /// In a transaction, under the lock: true when `fence` is unchecked or still holds the lease
  /// of `id`; else notes the refusal.
  bool fencePassesLocked(const std::string& id, const Fence& fence) {
    if (!fence.checked()) return true;
    Statement s(db, "SELECT 1 FROM leases WHERE doc_id = ? AND holder = ? AND epoch = ?");
    s.bind(1, id).bind(2, fence.holder).bind(3, clamped(fence.epoch));
    if (s.step() == SQLITE_ROW) return true;
    refusal = fencedProblem(id, fence);
    return false;
  }
  /// One statement that changes at most one row, in a transaction behind `fence` (the caller
  /// holds `mutex`): whether it changed one (an INSERT ... DO NOTHING that found its key taken,
  /// a DELETE or UPDATE that found no such row: false, and nothing written).
  template <typename Bind>
  Result<bool> changeOneRow(const std::string& what, const std::string& id, const Fence& fence,
                            const char* sql, Bind bind) {
    bool changed = false;
    Result<bool> done = transaction(what, [&] {
      if (!fencePassesLocked(id, fence)) return false;
      Statement s(db, sql);
      bind(s);
      if (s.step() != SQLITE_DONE) return false;
      changed = sqlite3_changes(db) == 1;
      return true;
    });
    if (!done) return done.problems();
    return changed;
  }

  /// Under the lock: inserts a snapshot row (its blobs already stored).
  bool insertSnapshotLocked(const std::string& id, std::uint64_t version,
                            const std::string& document, bool replace) {
    Statement s(db, replace ? "INSERT OR REPLACE INTO snapshots (doc_id, version, document) "
                              "VALUES (?, ?, ?)"
                            : "INSERT INTO snapshots (doc_id, version, document) VALUES (?, ?, ?)");
    s.bind(1, id).bind(2, clamped(version)).bind(3, document);
    return s.step() == SQLITE_DONE;
  }

  /// Runs a log query (bound by `bind`) and expands the payloads' blobs.
  template <typename Bind>
  std::vector<LogEntry> readLog(LogColumns columns, const char* where, Bind bind) {
    std::vector<LogEntry> out;
    Expander expander;
    {
      std::lock_guard lock(mutex);
      Statement s(db, logSelectSql(columns, where));
      bind(s);
      while (s.step() == SQLITE_ROW) {
        LogEntry e;
        e.version = static_cast<std::uint64_t>(s.integer(0));
        e.author = s.text(1);
        e.authorName = s.text(2);
        e.clientSeq = s.integer(3);
        e.kind = logKindFromName(s.text(4)).value_or(LogKind::Op);
        e.footprint = s.text(5);
        e.timeMs = s.integer(6);
        e.op = s.text(7);
        e.inverse = s.text(8);
        e.effect = s.text(9);
        expander.collect(e.op);
        expander.collect(e.inverse);
        expander.collect(e.effect);
        out.push_back(std::move(e));
      }
      fetchBlobsLocked(expander);
    }
    if (expander.empty()) return out;
    expander.unpack();
    for (LogEntry& e : out) {
      e.op = expander.expand(std::move(e.op));
      e.inverse = expander.expand(std::move(e.inverse));
      e.effect = expander.expand(std::move(e.effect));
    }
    return out;
  }
};

class SqliteStore final : public Store {
 public:
  explicit SqliteStore(std::unique_ptr<SqliteDb> impl) : impl_(std::move(impl)) {}

  Result<bool> createDocument(const DocumentRecord& record,
                              const std::string& documentJson) override;
  std::vector<DocumentRecord> listDocuments() override;
  std::optional<DocumentRecord> findDocument(const std::string& id) override;
  Result<bool> renameDocument(const std::string& id, const std::string& name) override;
  Result<bool> setTokens(const std::string& id, const std::string& editToken,
                         const std::string& viewToken) override;
  Result<bool> deleteDocument(const std::string& id) override;
  Result<bool> appendLog(const std::string& id, const std::vector<LogEntry>& entries,
                         const Fence& fence) override;
  Result<bool> writeSnapshot(const std::string& id, const Snapshot& snapshot,
                             const Fence& fence) override;
  std::optional<Snapshot> latestSnapshot(const std::string& id, std::uint64_t maxVersion) override;
  std::vector<LogEntry> log(const std::string& id, std::uint64_t since, std::uint64_t until,
                            std::size_t limit, LogColumns columns) override;
  std::optional<LogEntry> logEntry(const std::string& id, std::uint64_t version) override;
  Result<std::int64_t> addWebhook(const std::string& id, const Webhook& hook) override;
  Result<bool> deleteWebhook(const std::string& id, std::int64_t hookId) override;
  std::vector<Webhook> webhooks(const std::string& id) override;
  Result<bool> addNamedVersion(const std::string& id, const NamedVersion& named,
                               const Fence& fence) override;
  Result<bool> deleteNamedVersion(const std::string& id, const std::string& name,
                                  const Fence& fence) override;
  std::vector<NamedVersion> namedVersions(const std::string& id) override;
  std::optional<NamedVersion> namedVersion(const std::string& id, const std::string& name) override;
  Result<std::int64_t> addComment(const std::string& id, const StoredComment& comment,
                                  const Fence& fence) override;
  Result<bool> addCommentReply(const std::string& id, std::int64_t commentId,
                               const StoredReply& reply, const Fence& fence) override;
  Result<bool> setCommentResolved(const std::string& id, std::int64_t commentId, bool resolved,
                                  const std::string& author, const std::string& authorName,
                                  std::int64_t timeMs, const Fence& fence) override;
  Result<bool> deleteComment(const std::string& id, std::int64_t commentId,
                             const Fence& fence) override;
  std::vector<StoredComment> comments(const std::string& id) override;
  std::optional<StoredComment> comment(const std::string& id, std::int64_t commentId) override;
  std::size_t commentCount(const std::string& id) override;
  Result<std::int64_t> putImage(const std::string& docId, const std::string& name,
                                const std::string& format, std::span<const std::uint8_t> bytes,
                                const std::function<void()>& betweenParts) override;
  Result<bool> deleteImage(std::int64_t id) override;
  std::optional<StoredImage> image(std::int64_t id) override;
  std::vector<std::int64_t> imageIdsOfFormat(const std::string& format) override;
  std::vector<StoredImage> imagesOfFormat(const std::string& format) override;
  Result<LeaseState> acquireLease(const std::string& id, const std::string& holder,
                                  const std::string& url, std::int64_t ttlMs) override;
  Result<std::vector<std::pair<std::string, std::uint64_t>>> renewLeases(
      const std::string& holder, const std::vector<std::string>& ids, std::int64_t ttlMs) override;
  Result<bool> releaseLease(const std::string& id, const Fence& fence) override;
  std::optional<LeaseState> lease(const std::string& id) override;
  Result<std::string> setting(const std::string& key, const std::string& initial) override;
  Result<bool> checkpointNow() override;
  std::string integrityCheck() override;
  BlobStats blobStats() override;
  std::uint64_t usedBytes() override;
  const std::string& location() const override { return impl_->path; }

 private:
  std::optional<LeaseState> leaseLocked(const std::string& id);
  std::unique_ptr<SqliteDb> impl_;
};

namespace store_detail {

Result<std::unique_ptr<Store>> openSqliteStore(const std::string& dataDir, StoreOptions options) {
  std::error_code ec;
  std::filesystem::create_directories(dataDir, ec);
  if (ec) return Problem{"", "cannot create the data folder " + dataDir + ": " + ec.message()};
  ::chmod(dataDir.c_str(), 0700);
  auto impl = std::make_unique<SqliteDb>();
  impl->path = (std::filesystem::path(dataDir) / "glint.db").string();
  if (sqlite3_open_v2(impl->path.c_str(), &impl->db,
                      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                      nullptr) != SQLITE_OK)
    return impl->error("cannot open " + impl->path);
  sqlite3_busy_timeout(impl->db, 5000);
  // WAL: readers never block the writer; synchronous=FULL: a committed transaction survives
  // power loss, not only a process crash, so an ack is a promise.
  // A new database's page size; an existing one keeps its own (a WAL database cannot change it
  // without a VACUUM). 8 KiB: a paint tile of incompressible texels is a 2.3 KB row, of which a
  // 4 KiB page holds one (an import's 4,096 tiles took 26 MB of pages for 18.7 MB of blobs) and
  // an 8 KiB page three (docs/storage.md).
  if (!impl->exec("PRAGMA page_size = 8192")) return impl->error("cannot prepare " + impl->path);
  if (!impl->exec("PRAGMA journal_mode=WAL") || !impl->exec("PRAGMA synchronous=FULL") ||
      !impl->exec("PRAGMA foreign_keys=ON"))
    return impl->error("cannot prepare " + impl->path);
  if (Result<bool> migrated = impl->migrate(); !migrated) {
    if (impl->pragma("PRAGMA user_version") > kSchemaVersion)
      return Problem{"", "storage: " + impl->path + " was written by a newer Glint (schema " +
                             std::to_string(impl->pragma("PRAGMA user_version")) +
                             ", this one reads " + std::to_string(kSchemaVersion) + ")"};
    return migrated.problems();
  }
  // Commits never checkpoint (Checkpointer); the WAL file is cut back to 64 MiB when it restarts.
  if (!impl->exec("PRAGMA journal_size_limit = 67108864"))
    return impl->error("cannot prepare " + impl->path);
  if (options.backgroundCheckpoints) {
    sqlite3* second = nullptr;
    if (sqlite3_open_v2(impl->path.c_str(), &second, SQLITE_OPEN_READWRITE | SQLITE_OPEN_FULLMUTEX,
                        nullptr) != SQLITE_OK) {
      sqlite3_close(second);
      return impl->error("cannot open a second connection to " + impl->path);
    }
    sqlite3_busy_timeout(second, 5000);
    // A connection knows the database is in WAL mode only once it has read it; until then its
    // checkpoints do nothing.
    if (sqlite3_exec(second, "SELECT count(*) FROM sqlite_schema", nullptr, nullptr, nullptr) !=
        SQLITE_OK) {
      sqlite3_close(second);
      return impl->error("cannot read " + impl->path + " over a second connection");
    }
    impl->checkpointer = std::make_unique<Checkpointer>(second, options.beforeCheckpoint);
  }
  sqlite3_wal_hook(
      impl->db,
      [](void* checkpointer, sqlite3*, const char*, int pages) {
        if (checkpointer) static_cast<Checkpointer*>(checkpointer)->committed(pages);
        return SQLITE_OK;
      },
      impl->checkpointer.get());
  return std::unique_ptr<Store>(new SqliteStore(std::move(impl)));
}

}  // namespace store_detail

Result<bool> SqliteStore::checkpointNow() {
  std::lock_guard lock(impl_->mutex);
  if (sqlite3_wal_checkpoint_v2(impl_->db, nullptr, SQLITE_CHECKPOINT_PASSIVE, nullptr, nullptr) !=
      SQLITE_OK)
    return impl_->error("checkpoint");
  return true;
}

Result<bool> SqliteStore::createDocument(const DocumentRecord& r, const std::string& documentJson) {
  BlobBatch batch;
  const std::string document = batch.cut(documentJson);
  impl_->packMissing(batch);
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
    return impl_->storeBlobsLocked(r.id, batch) &&
           impl_->insertSnapshotLocked(r.id, r.version, document, false);
  });
}

std::vector<DocumentRecord> SqliteStore::listDocuments() {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db,
              "SELECT id, name, edit_token, view_token, version, created_ms, updated_ms FROM "
              "documents ORDER BY updated_ms DESC, id");
  std::vector<DocumentRecord> out;
  while (s.step() == SQLITE_ROW) out.push_back(readRecord(s));
  return out;
}

std::optional<DocumentRecord> SqliteStore::findDocument(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db,
              "SELECT id, name, edit_token, view_token, version, created_ms, updated_ms FROM "
              "documents WHERE id = ?");
  s.bind(1, id);
  if (s.step() != SQLITE_ROW) return std::nullopt;
  return readRecord(s);
}

Result<bool> SqliteStore::renameDocument(const std::string& id, const std::string& name) {
  std::lock_guard lock(impl_->mutex);
  return impl_->transaction("rename " + id, [&] {
    Statement s(impl_->db, "UPDATE documents SET name = ?, updated_ms = ? WHERE id = ?");
    s.bind(1, name).bind(2, nowMs()).bind(3, id);
    return s.step() == SQLITE_DONE;
  });
}

Result<bool> SqliteStore::setTokens(const std::string& id, const std::string& editToken,
                                    const std::string& viewToken) {
  std::lock_guard lock(impl_->mutex);
  return impl_->transaction("new tokens for " + id, [&] {
    Statement s(impl_->db, "UPDATE documents SET edit_token = ?, view_token = ? WHERE id = ?");
    s.bind(1, editToken).bind(2, viewToken).bind(3, id);
    return s.step() == SQLITE_DONE;
  });
}

Result<bool> SqliteStore::deleteDocument(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  return impl_->transaction("delete " + id, [&] {
    // First the blobs only this document uses (its doc_blobs links still say which), then the
    // document, whose rows in every other table go with it (ON DELETE CASCADE).
    Statement blobs(impl_->db,
                    "DELETE FROM blobs WHERE id IN (SELECT blob_id FROM doc_blobs WHERE doc_id = "
                    "?1) AND NOT EXISTS (SELECT 1 FROM doc_blobs d WHERE d.blob_id = blobs.id "
                    "AND d.doc_id <> ?1)");
    blobs.bind(1, id);
    if (blobs.step() != SQLITE_DONE) return false;
    Statement s(impl_->db, "DELETE FROM documents WHERE id = ?");
    s.bind(1, id);
    return s.step() == SQLITE_DONE;
  });
}

Result<bool> SqliteStore::appendLog(const std::string& id, const std::vector<LogEntry>& entries,
                                    const Fence& fence) {
  if (entries.empty()) return true;
  struct Cut {
    std::string op, inverse, effect;
  };
  BlobBatch batch;
  std::vector<Cut> cut;
  cut.reserve(entries.size());
  for (const LogEntry& e : entries) {
    Cut c{batch.cut(e.op), batch.cut(e.inverse), ""};
    // The effect is often the op itself (an import's set-layer): its blobs are found once.
    c.effect = e.effect == e.op ? c.op : batch.cut(e.effect);
    cut.push_back(std::move(c));
  }
  impl_->packMissing(batch);
  std::lock_guard lock(impl_->mutex);
  sqlite3* db = impl_->db;
  return impl_->transaction("append to the log of " + id, [&] {
    if (!impl_->fencePassesLocked(id, fence)) return false;
    // The document first: the blobs' links need it.
    Statement up(db, "UPDATE documents SET version = ?, updated_ms = ? WHERE id = ?");
    up.bind(1, static_cast<std::int64_t>(entries.back().version)).bind(2, nowMs()).bind(3, id);
    if (up.step() != SQLITE_DONE || sqlite3_changes(db) != 1) return false;
    if (!impl_->storeBlobsLocked(id, batch)) return false;
    for (std::size_t i = 0; i < entries.size(); ++i)
      if (!impl_->insertLogRowLocked(id, entries[i], cut[i].op, cut[i].inverse, cut[i].effect))
        return false;
    return true;
  });
}

Result<bool> SqliteStore::writeSnapshot(const std::string& id, const Snapshot& snapshot,
                                        const Fence& fence) {
  BlobBatch batch;
  const std::string document = batch.cut(snapshot.document);
  impl_->packMissing(batch);
  std::lock_guard lock(impl_->mutex);
  return impl_->transaction("snapshot " + id, [&] {
    return impl_->fencePassesLocked(id, fence) && impl_->storeBlobsLocked(id, batch) &&
           impl_->insertSnapshotLocked(id, snapshot.version, document, true);
  });
}

std::optional<Snapshot> SqliteStore::latestSnapshot(const std::string& id,
                                                    std::uint64_t maxVersion) {
  Snapshot out;
  Expander expander;
  {
    std::lock_guard lock(impl_->mutex);
    Statement s(impl_->db,
                "SELECT version, document FROM snapshots WHERE doc_id = ? AND version <= ? ORDER "
                "BY version DESC LIMIT 1");
    s.bind(1, id).bind(2, clamped(maxVersion));
    if (s.step() != SQLITE_ROW) return std::nullopt;
    out = Snapshot{static_cast<std::uint64_t>(s.integer(0)), s.text(1)};
    expander.collect(out.document);
    impl_->fetchBlobsLocked(expander);
  }
  if (expander.empty()) return out;
  expander.unpack();
  out.document = expander.expand(std::move(out.document));
  return out;
}

std::vector<LogEntry> SqliteStore::log(const std::string& id, std::uint64_t since,
                                       std::uint64_t until, std::size_t limit, LogColumns columns) {
  return impl_->readLog(columns,
                        "WHERE o.doc_id = ? AND o.version > ? AND o.version <= ? ORDER BY "
                        "o.version LIMIT ?",
                        [&](Statement& s) {
                          s.bind(1, id).bind(2, clamped(since)).bind(3, clamped(until));
                          s.bind(4, clamped(limit));
                        });
}

std::optional<LogEntry> SqliteStore::logEntry(const std::string& id, std::uint64_t version) {
  std::vector<LogEntry> one =
      impl_->readLog(LogColumns::All, "WHERE o.doc_id = ? AND o.version = ?",
                     [&](Statement& s) { s.bind(1, id).bind(2, clamped(version)); });
  if (one.empty()) return std::nullopt;
  return std::move(one.front());
}

// ---- webhooks ---------------------------------------------------------------------------------

Result<std::int64_t> SqliteStore::addWebhook(const std::string& id, const Webhook& hook) {
  std::lock_guard lock(impl_->mutex);
  std::int64_t added = 0;
  Result<bool> done = impl_->transaction("register a webhook on " + id, [&] {
    Statement s(impl_->db,
                "INSERT INTO webhooks (doc_id, url, events, secret, created_ms) VALUES (?, ?, ?, "
                "?, ?)");
    s.bind(1, id).bind(2, hook.url).bind(3, joinWebhookEvents(hook.events)).bind(4, hook.secret);
    s.bind(5, hook.createdMs ? hook.createdMs : nowMs());
    if (s.step() != SQLITE_DONE) return false;
    added = sqlite3_last_insert_rowid(impl_->db);
    return true;
  });
  if (!done) return done.problems();
  return added;
}

Result<bool> SqliteStore::deleteWebhook(const std::string& id, std::int64_t hookId) {
  std::lock_guard lock(impl_->mutex);
  return impl_->changeOneRow("delete a webhook of " + id, id, Fence{},
                             "DELETE FROM webhooks WHERE doc_id = ? AND id = ?",
                             [&](Statement& s) { s.bind(1, id).bind(2, hookId); });
}

std::vector<Webhook> SqliteStore::webhooks(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db,
              "SELECT id, url, events, secret, created_ms FROM webhooks WHERE doc_id = ? ORDER "
              "BY id");
  s.bind(1, id);
  std::vector<Webhook> out;
  while (s.step() == SQLITE_ROW)
    out.push_back(
        {s.integer(0), id, s.text(1), splitWebhookEvents(s.text(2)), s.text(3), s.integer(4)});
  return out;
}

Result<bool> SqliteStore::addNamedVersion(const std::string& id, const NamedVersion& named,
                                          const Fence& fence) {
  std::lock_guard lock(impl_->mutex);
  return impl_->changeOneRow(
      "name a version of " + id, id, fence,
      "INSERT INTO named_versions (doc_id, name, version, author, author_name, time_ms) "
      "VALUES (?, ?, ?, ?, ?, ?) ON CONFLICT (doc_id, name) DO NOTHING",
      [&](Statement& s) {
        s.bind(1, id).bind(2, named.name).bind(3, clamped(named.version)).bind(4, named.author);
        s.bind(5, named.authorName).bind(6, named.timeMs ? named.timeMs : nowMs());
      });
}

Result<bool> SqliteStore::deleteNamedVersion(const std::string& id, const std::string& name,
                                             const Fence& fence) {
  std::lock_guard lock(impl_->mutex);
  return impl_->changeOneRow("unname a version of " + id, id, fence,
                             "DELETE FROM named_versions WHERE doc_id = ? AND name = ?",
                             [&](Statement& s) { s.bind(1, id).bind(2, name); });
}

namespace {

NamedVersion readNamedVersion(const Statement& s) {
  return {s.text(0), static_cast<std::uint64_t>(s.integer(1)), s.text(2), s.text(3), s.integer(4)};
}

}  // namespace

std::vector<NamedVersion> SqliteStore::namedVersions(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db,
              "SELECT name, version, author, author_name, time_ms FROM named_versions WHERE "
              "doc_id = ? ORDER BY version, name");
  s.bind(1, id);
  std::vector<NamedVersion> out;
  while (s.step() == SQLITE_ROW) out.push_back(readNamedVersion(s));
  return out;
}

std::optional<NamedVersion> SqliteStore::namedVersion(const std::string& id,
                                                      const std::string& name) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db,
              "SELECT name, version, author, author_name, time_ms FROM named_versions WHERE "
              "doc_id = ? AND name = ?");
  s.bind(1, id).bind(2, name);
  if (s.step() != SQLITE_ROW) return std::nullopt;
  return readNamedVersion(s);
}

// ---- comments ----------------------------------------------------------------------------------

Result<std::int64_t> SqliteStore::addComment(const std::string& id, const StoredComment& comment,
                                             const Fence& fence) {
  std::lock_guard lock(impl_->mutex);
  std::int64_t added = 0;
  Result<bool> done = impl_->transaction("comment on " + id, [&] {
    if (!impl_->fencePassesLocked(id, fence)) return false;
    Statement s(impl_->db,
                "INSERT INTO comments (doc_id, version, author, author_name, time_ms, text, pin, "
                "resolved, resolved_by, resolved_by_name, resolved_ms) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    s.bind(1, id).bind(2, clamped(comment.version)).bind(3, comment.author);
    s.bind(4, comment.authorName).bind(5, comment.timeMs ? comment.timeMs : nowMs());
    s.bind(6, comment.text).bind(7, comment.pin).bind(8, std::int64_t{comment.resolved});
    s.bind(9, comment.resolvedBy).bind(10, comment.resolvedByName).bind(11, comment.resolvedMs);
    if (s.step() != SQLITE_DONE) return false;
    added = sqlite3_last_insert_rowid(impl_->db);
    Statement reply(impl_->db,
                    "INSERT INTO comment_replies (comment_id, author, author_name, time_ms, text) "
                    "VALUES (?, ?, ?, ?, ?)");
    for (const StoredReply& r : comment.replies) {
      reply.bind(1, added).bind(2, r.author).bind(3, r.authorName);
      reply.bind(4, r.timeMs ? r.timeMs : nowMs()).bind(5, r.text);
      if (reply.step() != SQLITE_DONE) return false;
      reply.reset();
    }
    return true;
  });
  if (!done) return done.problems();
  return added;
}

Result<bool> SqliteStore::addCommentReply(const std::string& id, std::int64_t commentId,
                                          const StoredReply& reply, const Fence& fence) {
  std::lock_guard lock(impl_->mutex);
  bool added = false;
  Result<bool> done = impl_->transaction("reply on " + id, [&] {
    if (!impl_->fencePassesLocked(id, fence)) return false;
    // Only into a comment of this document: another document's id adds nothing.
    Statement s(impl_->db,
                "INSERT INTO comment_replies (comment_id, author, author_name, time_ms, text) "
                "SELECT id, ?, ?, ?, ? FROM comments WHERE id = ? AND doc_id = ?");
    s.bind(1, reply.author).bind(2, reply.authorName);
    s.bind(3, reply.timeMs ? reply.timeMs : nowMs()).bind(4, reply.text);
    s.bind(5, commentId).bind(6, id);
    if (s.step() != SQLITE_DONE) return false;
    added = sqlite3_changes(impl_->db) == 1;
    return true;
  });
  if (!done) return done.problems();
  return added;
}

Result<bool> SqliteStore::setCommentResolved(const std::string& id, std::int64_t commentId,
                                             bool resolved, const std::string& author,
                                             const std::string& authorName, std::int64_t timeMs,
                                             const Fence& fence) {
  std::lock_guard lock(impl_->mutex);
  return impl_->changeOneRow(
      "resolve a comment on " + id, id, fence,
      "UPDATE comments SET resolved = ?, resolved_by = ?, resolved_by_name = ?, resolved_ms = ? "
      "WHERE id = ? AND doc_id = ?",
      [&](Statement& s) {
        s.bind(1, std::int64_t{resolved}).bind(2, author).bind(3, authorName);
        s.bind(4, timeMs ? timeMs : nowMs()).bind(5, commentId).bind(6, id);
      });
}

Result<bool> SqliteStore::deleteComment(const std::string& id, std::int64_t commentId,
                                        const Fence& fence) {
  std::lock_guard lock(impl_->mutex);
  return impl_->changeOneRow("delete a comment on " + id, id, fence,
                             "DELETE FROM comments WHERE id = ? AND doc_id = ?",
                             [&](Statement& s) { s.bind(1, commentId).bind(2, id); });
}

namespace {

constexpr const char* kCommentColumns =
    "SELECT id, version, author, author_name, time_ms, text, pin, resolved, resolved_by, "
    "resolved_by_name, resolved_ms FROM comments ";

StoredComment readComment(const Statement& s) {
  StoredComment c;
  c.id = s.integer(0);
  c.version = static_cast<std::uint64_t>(s.integer(1));
  c.author = s.text(2);
  c.authorName = s.text(3);
  c.timeMs = s.integer(4);
  c.text = s.text(5);
  c.pin = s.text(6);
  c.resolved = s.integer(7) != 0;
  c.resolvedBy = s.text(8);
  c.resolvedByName = s.text(9);
  c.resolvedMs = s.integer(10);
  return c;
}

}  // namespace

std::vector<StoredComment> SqliteStore::comments(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  std::vector<StoredComment> out;
  {
    Statement s(impl_->db, std::string(kCommentColumns) + "WHERE doc_id = ? ORDER BY id");
    s.bind(1, id);
    while (s.step() == SQLITE_ROW) out.push_back(readComment(s));
  }
  Statement r(impl_->db,
              "SELECT r.comment_id, r.author, r.author_name, r.time_ms, r.text FROM "
              "comment_replies r JOIN comments c ON c.id = r.comment_id WHERE c.doc_id = ? "
              "ORDER BY r.comment_id, r.id");
  r.bind(1, id);
  std::size_t at = 0;
  while (r.step() == SQLITE_ROW) {
    const std::int64_t commentId = r.integer(0);
    while (at < out.size() && out[at].id != commentId) ++at;
    if (at == out.size()) break;  // both sorted by comment id
    out[at].replies.push_back({r.text(1), r.text(2), r.integer(3), r.text(4)});
  }
  return out;
}

std::optional<StoredComment> SqliteStore::comment(const std::string& id, std::int64_t commentId) {
  std::lock_guard lock(impl_->mutex);
  std::optional<StoredComment> out;
  {
    Statement s(impl_->db, std::string(kCommentColumns) + "WHERE id = ? AND doc_id = ?");
    s.bind(1, commentId).bind(2, id);
    if (s.step() != SQLITE_ROW) return std::nullopt;
    out = readComment(s);
  }
  Statement r(impl_->db,
              "SELECT author, author_name, time_ms, text FROM comment_replies WHERE comment_id = "
              "? ORDER BY id");
  r.bind(1, commentId);
  while (r.step() == SQLITE_ROW)
    out->replies.push_back({r.text(0), r.text(1), r.integer(2), r.text(3)});
  return out;
}

std::size_t SqliteStore::commentCount(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db, "SELECT count(*) FROM comments WHERE doc_id = ?");
  s.bind(1, id);
  if (s.step() != SQLITE_ROW) return 0;
  return static_cast<std::size_t>(s.integer(0));
}

Result<std::int64_t> SqliteStore::putImage(const std::string& docId, const std::string& name,
                                           const std::string& format,
                                           std::span<const std::uint8_t> bytes,
                                           const std::function<void()>& betweenParts) {
  const bool parted = bytes.size() > kImagePartBytes;
  std::int64_t id = 0;
  {
    std::lock_guard lock(impl_->mutex);
    Result<bool> done = impl_->transaction("store image", [&] {
      Statement s(impl_->db,
                  "INSERT INTO images (doc_id, name, format, bytes, time_ms, parts) VALUES (?, ?, "
                  "?, ?, ?, ?)");
      s.bind(1, docId).bind(2, name).bind(3, format);
      s.bindBlob(4, parted ? std::span<const std::uint8_t>() : bytes);
      s.bind(5, nowMs()).bind(6, parted ? -1 : 0);
      if (s.step() != SQLITE_DONE) return false;
      id = sqlite3_last_insert_rowid(impl_->db);
      return true;
    });
    if (!done) return done.problems();
  }
  if (!parted) return id;
  // One transaction per part, the lock taken for each: another document's commit waits for one
  // part at most, never for the whole file (an 18 MB upload held every commit for 150 ms). The
  // row says -1 parts until the last one is in, and a file left so by a stop is deleted on open.
  const std::size_t count = (bytes.size() + kImagePartBytes - 1) / kImagePartBytes;
  for (std::size_t part = 0; part < count; ++part) {
    if (betweenParts) betweenParts();
    std::unique_lock lock(impl_->mutex);
    Result<bool> done = impl_->transaction("store image " + std::to_string(id), [&] {
      const std::size_t at = part * kImagePartBytes;
      Statement s(impl_->db, "INSERT INTO image_parts (image_id, part, bytes) VALUES (?, ?, ?)");
      s.bind(1, id).bind(2, static_cast<std::int64_t>(part));
      s.bindBlob(3, bytes.subspan(at, std::min(kImagePartBytes, bytes.size() - at)));
      if (s.step() != SQLITE_DONE) return false;
      if (part + 1 < count) return true;
      Statement whole(impl_->db, "UPDATE images SET parts = ? WHERE id = ? AND parts = -1");
      whole.bind(1, static_cast<std::int64_t>(count)).bind(2, id);
      return whole.step() == SQLITE_DONE && sqlite3_changes(impl_->db) == 1;
    });
    lock.unlock();
    if (!done) {
      (void)deleteImage(id);
      return done.problems();
    }
  }
  return id;
}

Result<bool> SqliteStore::deleteImage(std::int64_t id) {
  std::lock_guard lock(impl_->mutex);
  return impl_->transaction("delete image " + std::to_string(id), [&] {
    Statement s(impl_->db, "DELETE FROM images WHERE id = ?");
    s.bind(1, id);
    return s.step() == SQLITE_DONE;
  });
}

std::optional<StoredImage> SqliteStore::image(std::int64_t id) {
  std::lock_guard lock(impl_->mutex);
  Statement s(
      impl_->db,
      "SELECT id, doc_id, name, format, bytes, parts FROM images WHERE id = ? AND parts >= 0");
  s.bind(1, id);
  if (s.step() != SQLITE_ROW) return std::nullopt;
  StoredImage out{s.integer(0), s.text(1), s.text(2), s.text(3), s.blob(4)};
  const std::int64_t parts = s.integer(5);
  if (parts == 0) return out;
  Statement p(impl_->db, "SELECT part, bytes FROM image_parts WHERE image_id = ? ORDER BY part");
  p.bind(1, id);
  std::int64_t expected = 0;
  while (p.step() == SQLITE_ROW) {
    if (p.integer(0) != expected++) return std::nullopt;  // a part missing: not this file
    const std::vector<std::uint8_t> bytes = p.blob(1);
    out.bytes.insert(out.bytes.end(), bytes.begin(), bytes.end());
  }
  if (expected != parts) return std::nullopt;
  return out;
}

std::vector<std::int64_t> SqliteStore::imageIdsOfFormat(const std::string& format) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db, "SELECT id FROM images WHERE format = ? AND parts >= 0 ORDER BY id");
  s.bind(1, format);
  std::vector<std::int64_t> out;
  while (s.step() == SQLITE_ROW) out.push_back(s.integer(0));
  return out;
}

std::vector<StoredImage> SqliteStore::imagesOfFormat(const std::string& format) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db,
              "SELECT id, doc_id, name, format FROM images WHERE format = ? AND parts >= 0 "
              "ORDER BY id");
  s.bind(1, format);
  std::vector<StoredImage> out;
  while (s.step() == SQLITE_ROW) out.push_back({s.integer(0), s.text(1), s.text(2), s.text(3), {}});
  return out;
}

Result<LeaseState> SqliteStore::acquireLease(const std::string& id, const std::string& holder,
                                             const std::string& url, std::int64_t ttlMs) {
  std::lock_guard lock(impl_->mutex);
  std::optional<LeaseState> taken;
  bool missing = false;
  Result<bool> done = impl_->transaction("lease " + id, [&] {
    Statement exists(impl_->db, "SELECT 1 FROM documents WHERE id = ?");
    exists.bind(1, id);
    const int found = exists.step();
    if (found == SQLITE_DONE) missing = true;
    if (found != SQLITE_ROW) return false;
    const std::int64_t now = nowMs();
    Statement s(impl_->db, kAcquireLeaseSql);
    s.bind(1, id).bind(2, holder).bind(3, url).bind(4, now).bind(5, now + ttlMs);
    const int rc = s.step();
    if (rc == SQLITE_ROW)
      taken = LeaseState{true, static_cast<std::uint64_t>(s.integer(0)), holder, url, ttlMs};
    return rc == SQLITE_ROW || rc == SQLITE_DONE;
  });
  if (missing) return Problem{"", "not-found"};
  if (!done) return done.problems();
  if (taken) return *taken;
  std::optional<LeaseState> other = leaseLocked(id);
  if (!other) return impl_->error("lease " + id);
  return *other;
}

std::optional<LeaseState> SqliteStore::leaseLocked(const std::string& id) {
  Statement s(impl_->db, "SELECT holder, url, epoch, expires_ms FROM leases WHERE doc_id = ?");
  s.bind(1, id);
  if (s.step() != SQLITE_ROW) return std::nullopt;
  return LeaseState{false, static_cast<std::uint64_t>(s.integer(2)), s.text(0), s.text(1),
                    s.integer(3) - nowMs()};
}

std::optional<LeaseState> SqliteStore::lease(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  return leaseLocked(id);
}

Result<std::vector<std::pair<std::string, std::uint64_t>>> SqliteStore::renewLeases(
    const std::string& holder, const std::vector<std::string>& ids, std::int64_t ttlMs) {
  std::lock_guard lock(impl_->mutex);
  std::vector<std::pair<std::string, std::uint64_t>> held;
  Result<bool> done = impl_->transaction("renew leases", [&] {
    Statement s(impl_->db,
                "UPDATE leases SET expires_ms = ? WHERE doc_id = ? AND holder = ? RETURNING epoch");
    const std::int64_t until = nowMs() + ttlMs;
    for (const std::string& id : ids) {
      s.bind(1, until).bind(2, id).bind(3, holder);
      int rc = s.step();
      if (rc == SQLITE_ROW) {
        held.emplace_back(id, static_cast<std::uint64_t>(s.integer(0)));
        rc = s.step();
      }
      s.reset();
      if (rc != SQLITE_DONE) return false;
    }
    return true;
  });
  if (!done) return done.problems();
  return held;
}

Result<bool> SqliteStore::releaseLease(const std::string& id, const Fence& fence) {
  std::lock_guard lock(impl_->mutex);
  return impl_->transaction("release the lease of " + id, [&] {
    Statement s(impl_->db,
                "UPDATE leases SET expires_ms = 0 WHERE doc_id = ? AND holder = ? AND epoch = ?");
    s.bind(1, id).bind(2, fence.holder).bind(3, clamped(fence.epoch));
    return s.step() == SQLITE_DONE;
  });
}

Result<std::string> SqliteStore::setting(const std::string& key, const std::string& initial) {
  std::lock_guard lock(impl_->mutex);
  std::string value;
  Result<bool> done = impl_->transaction("setting " + key, [&] {
    Statement put(impl_->db, "INSERT OR IGNORE INTO settings (key, value) VALUES (?, ?)");
    put.bind(1, key).bind(2, initial);
    if (put.step() != SQLITE_DONE) return false;
    Statement get(impl_->db, "SELECT value FROM settings WHERE key = ?");
    get.bind(1, key);
    if (get.step() != SQLITE_ROW) return false;
    value = get.text(0);
    return true;
  });
  if (!done) return done.problems();
  return value;
}

std::string SqliteStore::integrityCheck() {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db, "PRAGMA integrity_check");
  std::string out;
  while (s.step() == SQLITE_ROW) out += (out.empty() ? "" : "\n") + s.text(0);
  return out;
}

BlobStats SqliteStore::blobStats() {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db,
              "SELECT COUNT(*), COALESCE(SUM(raw_bytes), 0), COALESCE(SUM(LENGTH(data)), 0) FROM "
              "blobs");
  if (s.step() != SQLITE_ROW) return {};
  return {static_cast<std::uint64_t>(s.integer(0)), static_cast<std::uint64_t>(s.integer(1)),
          static_cast<std::uint64_t>(s.integer(2))};
}

std::uint64_t SqliteStore::usedBytes() {
  std::lock_guard lock(impl_->mutex);
  auto pragma = [&](const char* sql) -> std::int64_t {
    Statement s(impl_->db, sql);
    return s.step() == SQLITE_ROW ? s.integer(0) : 0;
  };
  const std::int64_t pages = pragma("PRAGMA page_count") - pragma("PRAGMA freelist_count");
  return static_cast<std::uint64_t>(std::max<std::int64_t>(pages, 0) * pragma("PRAGMA page_size"));
}

}  // namespace glint::server
