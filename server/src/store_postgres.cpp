// PostgreSQL behind store.h (libpq): the store the nodes of a cluster share (docs/cluster.md).
// The same tables as SQLite's (store_sqlite.cpp), the same blobs cut out of the texts
// (store_common.h), and the leases that fence stale owners (store.h, "Ownership").
//
// Connections: a small pool, one connection per caller at a time (a libpq connection is not
// shared between threads), so that two documents' commits run side by side where SQLite
// serialises them. A connection that broke (the server restarted, a network blip) is reset
// before its next use; the call that found it broken answers a storage problem and writes
// nothing, as any failed transaction does.
//
// Round trips. On loopback a statement costs some tens of microseconds before the commit's WAL
// flush, so writes that touch many blobs (an import's thousands of paint tiles) send them as
// arrays in one statement (unnest), and reads fetch every blob a read names in one statement.
// bytea goes both ways in libpq's binary format (text would double it in hex).
//
// Clocks. Lease expiries are on the database's clock, the one clock every node shares; the
// rows' times (created, updated, each op's) are the writer's, as with SQLite.
//
// Migrations. Numbered SQL scripts, applied in order at open in one transaction each under an
// advisory lock (nodes starting together apply each once); schema_migrations records them.
#include <arpa/inet.h>
#include <libpq-fe.h>

#include <algorithm>
#include <condition_variable>
#include <cstring>
#include <mutex>
#include <set>
#include <utility>

#include "glint/server/store.h"
#include "store_common.h"

namespace glint::server {

namespace {

using namespace store_detail;

/// The schema's migrations, in order; each runs once (schema_migrations). Never edit one that
/// shipped: add the next.
constexpr const char* kMigrations[] = {
    // 1: the tables of SQLite's schema 4.
    R"sql(
CREATE TABLE documents (
  id TEXT PRIMARY KEY,
  name TEXT NOT NULL,
  edit_token TEXT NOT NULL,
  view_token TEXT NOT NULL,
  version BIGINT NOT NULL,
  created_ms BIGINT NOT NULL,
  updated_ms BIGINT NOT NULL
);
CREATE TABLE ops (
  id BIGSERIAL PRIMARY KEY,
  doc_id TEXT NOT NULL REFERENCES documents(id) ON DELETE CASCADE,
  version BIGINT NOT NULL,
  author TEXT NOT NULL,
  author_name TEXT NOT NULL,
  client_seq BIGINT NOT NULL,
  kind TEXT NOT NULL,
  footprint TEXT NOT NULL,
  time_ms BIGINT NOT NULL,
  UNIQUE (doc_id, version)
);
CREATE TABLE op_payloads (
  op_id BIGINT PRIMARY KEY REFERENCES ops(id) ON DELETE CASCADE,
  op TEXT NOT NULL,
  inverse TEXT NOT NULL,
  effect TEXT NOT NULL
);
CREATE TABLE snapshots (
  id BIGSERIAL PRIMARY KEY,
  doc_id TEXT NOT NULL REFERENCES documents(id) ON DELETE CASCADE,
  version BIGINT NOT NULL,
  document TEXT NOT NULL,
  UNIQUE (doc_id, version)
);
CREATE TABLE blobs (
  id BIGSERIAL PRIMARY KEY,
  hash BYTEA NOT NULL UNIQUE,
  codec INTEGER NOT NULL,
  raw_bytes BIGINT NOT NULL,
  data BYTEA NOT NULL
);
-- Blobs are compressed already: PostgreSQL's own TOAST compression would only cost time.
ALTER TABLE blobs ALTER COLUMN data SET STORAGE EXTERNAL;
CREATE TABLE doc_blobs (
  doc_id TEXT NOT NULL REFERENCES documents(id) ON DELETE CASCADE,
  blob_id BIGINT NOT NULL,
  PRIMARY KEY (doc_id, blob_id)
);
CREATE INDEX doc_blobs_by_blob ON doc_blobs (blob_id);
CREATE TABLE images (
  id BIGSERIAL PRIMARY KEY,
  doc_id TEXT NOT NULL REFERENCES documents(id) ON DELETE CASCADE,
  name TEXT NOT NULL,
  format TEXT NOT NULL,
  bytes BYTEA NOT NULL,
  time_ms BIGINT NOT NULL,
  parts INTEGER NOT NULL DEFAULT 0
);
ALTER TABLE images ALTER COLUMN bytes SET STORAGE EXTERNAL;
CREATE TABLE image_parts (
  id BIGSERIAL PRIMARY KEY,
  image_id BIGINT NOT NULL REFERENCES images(id) ON DELETE CASCADE,
  part INTEGER NOT NULL,
  bytes BYTEA NOT NULL,
  UNIQUE (image_id, part)
);
ALTER TABLE image_parts ALTER COLUMN bytes SET STORAGE EXTERNAL;
-- A document write's first statement (PostgresStore::write): the writer's fence, then the
-- document's version. The lease row is locked until the commit, so a takeover waits for this
-- write and then sees it. Its own SQLSTATEs: GL001 fenced, GL003 no such document.
CREATE FUNCTION glint_begin_write(doc TEXT, new_version BIGINT, now_ms BIGINT, writer TEXT,
                                  writer_epoch BIGINT) RETURNS void LANGUAGE plpgsql AS $$
BEGIN
  IF writer_epoch <> 0 THEN
    PERFORM 1 FROM leases WHERE doc_id = doc AND holder = writer AND epoch = writer_epoch
      FOR SHARE;
    IF NOT FOUND THEN
      RAISE EXCEPTION 'fenced' USING ERRCODE = 'GL001';
    END IF;
  END IF;
  IF new_version >= 0 THEN
    UPDATE documents SET version = new_version, updated_ms = now_ms WHERE id = doc;
    IF NOT FOUND THEN
      RAISE EXCEPTION 'no document %', doc USING ERRCODE = 'GL003';
    END IF;
  END IF;
END $$;
-- Locks the blobs a write links (FOR SHARE: no deletion frees them before the commit); GL002 when
-- one of them is not there (a deletion freed it after the writer asked which were missing).
CREATE FUNCTION glint_lock_blobs(hashes BYTEA[]) RETURNS void LANGUAGE plpgsql AS $$
DECLARE
  present BIGINT;
BEGIN
  SELECT count(*) INTO present FROM (SELECT 1 FROM blobs WHERE hash = ANY(hashes) FOR SHARE) s;
  IF present <> cardinality(hashes) THEN
    RAISE EXCEPTION 'a blob went' USING ERRCODE = 'GL002';
  END IF;
END $$;
CREATE TABLE settings (
  key TEXT PRIMARY KEY,
  value TEXT NOT NULL
);
CREATE INDEX images_by_doc ON images (doc_id);
CREATE INDEX images_by_format ON images (format, id);
CREATE TABLE leases (
  doc_id TEXT PRIMARY KEY REFERENCES documents(id) ON DELETE CASCADE,
  holder TEXT NOT NULL,
  url TEXT NOT NULL,
  epoch BIGINT NOT NULL,
  expires_ms BIGINT NOT NULL
);
)sql",
    // 2: named_versions (SQLite's schema 5).
    R"sql(
CREATE TABLE named_versions (
  id BIGSERIAL PRIMARY KEY,
  doc_id TEXT NOT NULL REFERENCES documents(id) ON DELETE CASCADE,
  name TEXT NOT NULL,
  version BIGINT NOT NULL,
  author TEXT NOT NULL,
  author_name TEXT NOT NULL,
  time_ms BIGINT NOT NULL,
  UNIQUE (doc_id, name)
);
)sql",
    // 3: comments and comment_replies (SQLite's schema 6).
    R"sql(
CREATE TABLE comments (
  id BIGSERIAL PRIMARY KEY,
  doc_id TEXT NOT NULL REFERENCES documents(id) ON DELETE CASCADE,
  version BIGINT NOT NULL,
  author TEXT NOT NULL,
  author_name TEXT NOT NULL,
  time_ms BIGINT NOT NULL,
  text TEXT NOT NULL,
  pin TEXT NOT NULL,
  resolved BIGINT NOT NULL,
  resolved_by TEXT NOT NULL,
  resolved_by_name TEXT NOT NULL,
  resolved_ms BIGINT NOT NULL
);
CREATE TABLE comment_replies (
  id BIGSERIAL PRIMARY KEY,
  comment_id BIGINT NOT NULL REFERENCES comments(id) ON DELETE CASCADE,
  author TEXT NOT NULL,
  author_name TEXT NOT NULL,
  time_ms BIGINT NOT NULL,
  text TEXT NOT NULL
);
CREATE INDEX comments_by_doc ON comments (doc_id, id);
CREATE INDEX replies_by_comment ON comment_replies (comment_id, id);
)sql",
    // 4: webhooks (SQLite's schema 7).
    R"sql(
CREATE TABLE webhooks (
  id BIGSERIAL PRIMARY KEY,
  doc_id TEXT NOT NULL REFERENCES documents(id) ON DELETE CASCADE,
  url TEXT NOT NULL,
  events TEXT NOT NULL,
  secret TEXT NOT NULL,
  created_ms BIGINT NOT NULL
);
)sql",
};

/// The database's clock in milliseconds since the epoch (clock_timestamp: now, not the
/// transaction's start).
constexpr const char* kDbNowMs = "(extract(epoch FROM clock_timestamp()) * 1000)::bigint";

/// The key of the advisory lock migrations run under ("glint" in ASCII).
constexpr std::int64_t kMigrationLock = 0x676c696e74;

/// Connections a store opens.
constexpr int kConnections = 4;

/// A write with more blobs than this asks which the database lacks before it packs them (an
/// import's thousands of tiles: its inverse's are there already); fewer are packed whatever.
constexpr std::size_t kAskAboveBlobs = 16;

/// A file larger than this is kept in parts (as with SQLite).
constexpr std::size_t kImagePartBytes = std::size_t{1} << 20;

/// A query's result, cleared when it goes.
class PgResult {
 public:
  explicit PgResult(PGresult* r = nullptr) : r_(r) {}
  ~PgResult() { PQclear(r_); }
  PgResult(PgResult&& o) noexcept : r_(std::exchange(o.r_, nullptr)) {}
  PgResult& operator=(PgResult&& o) noexcept {
    std::swap(r_, o.r_);
    return *this;
  }
  PgResult(const PgResult&) = delete;
  PgResult& operator=(const PgResult&) = delete;

  PGresult* get() const { return r_; }
  bool ok() const {
    const ExecStatusType s = PQresultStatus(r_);
    return s == PGRES_COMMAND_OK || s == PGRES_TUPLES_OK;
  }
  int rows() const { return PQntuples(r_); }
  std::string affected() const { return PQcmdTuples(r_); }
  std::string text(int row, int col) const {
    return std::string(PQgetvalue(r_, row, col),
                       static_cast<std::size_t>(PQgetlength(r_, row, col)));
  }
  std::int64_t integer(int row, int col) const {
    if (PQfformat(r_, col) == 1) {  // binary: big-endian int8 or int4
      const char* p = PQgetvalue(r_, row, col);
      if (PQgetlength(r_, row, col) == 4) {
        std::uint32_t v;
        std::memcpy(&v, p, 4);
        return static_cast<std::int32_t>(ntohl(v));
      }
      std::uint32_t hi, lo;
      std::memcpy(&hi, p, 4);
      std::memcpy(&lo, p + 4, 4);
      return static_cast<std::int64_t>((std::uint64_t{ntohl(hi)} << 32) | ntohl(lo));
    }
    return std::strtoll(PQgetvalue(r_, row, col), nullptr, 10);
  }
  /// A bytea column of a binary result.
  std::vector<std::uint8_t> bytes(int row, int col) const {
    const auto* p = reinterpret_cast<const std::uint8_t*>(PQgetvalue(r_, row, col));
    return {p, p + PQgetlength(r_, row, col)};
  }
  std::string error() const {
    std::string e = PQresultErrorMessage(r_);
    while (!e.empty() && (e.back() == '\n' || e.back() == ' ')) e.pop_back();
    return e;
  }
  /// The SQLSTATE of an error ("" when none).
  std::string state() const {
    const char* s = PQresultErrorField(r_, PG_DIAG_SQLSTATE);
    return s ? s : "";
  }

 private:
  PGresult* r_;
};

/// Parameters of one statement: text, or binary for bytea and arrays.
class Params {
 public:
  Params& text(std::string v) {
    values_.push_back(std::move(v));
    formats_.push_back(0);
    return *this;
  }
  Params& integer(std::int64_t v) { return text(std::to_string(v)); }
  Params& bytes(std::span<const std::uint8_t> v) {
    values_.emplace_back(reinterpret_cast<const char*>(v.data()), v.size());
    formats_.push_back(1);
    return *this;
  }
  /// A one-dimensional bytea[] in PostgreSQL's binary array format (array_recv): dimensions,
  /// a has-null flag, the element type's oid (bytea: 17), the length and lower bound, then each
  /// element as its length and bytes (-1: NULL).
  Params& byteaArray(const std::vector<std::optional<std::span<const std::uint8_t>>>& items) {
    std::string out;
    auto put = [&](std::int32_t v) {
      const std::uint32_t n = htonl(static_cast<std::uint32_t>(v));
      out.append(reinterpret_cast<const char*>(&n), 4);
    };
    bool hasNull = false;
    for (const auto& item : items) hasNull = hasNull || !item;
    put(1);
    put(hasNull ? 1 : 0);
    put(17);
    put(static_cast<std::int32_t>(items.size()));
    put(1);
    for (const auto& item : items) {
      if (!item) {
        put(-1);
        continue;
      }
      put(static_cast<std::int32_t>(item->size()));
      out.append(reinterpret_cast<const char*>(item->data()), item->size());
    }
    values_.push_back(std::move(out));
    formats_.push_back(1);
    return *this;
  }
  /// An array of integers, in text ("{1,2,3}").
  Params& integerArray(const std::vector<std::int64_t>& items) {
    std::string out = "{";
    for (std::size_t i = 0; i < items.size(); ++i) out += (i ? "," : "") + std::to_string(items[i]);
    return text(out + "}");
  }

  int count() const { return static_cast<int>(values_.size()); }
  std::vector<const char*> pointers() const {
    std::vector<const char*> out;
    for (const std::string& v : values_) out.push_back(v.data());
    return out;
  }
  std::vector<int> lengths() const {
    std::vector<int> out;
    for (const std::string& v : values_) out.push_back(static_cast<int>(v.size()));
    return out;
  }
  const std::vector<int>& formats() const { return formats_; }

 private:
  std::vector<std::string> values_;
  std::vector<int> formats_;
};

/// One connection, used by one caller at a time.
class Connection {
 public:
  explicit Connection(PGconn* conn) : conn_(conn) {}
  ~Connection() { PQfinish(conn_); }
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  /// Runs one statement; binary results when `binary`.
  PgResult run(const char* sql, const Params& params = {}, bool binary = false) {
    const std::vector<const char*> values = params.pointers();
    const std::vector<int> lengths = params.lengths();
    return PgResult(PQexecParams(conn_, sql, params.count(), nullptr, values.data(), lengths.data(),
                                 params.formats().data(), binary ? 1 : 0));
  }
  bool exec(const char* sql) { return run(sql).ok(); }
  /// Runs several statements separated by semicolons, without parameters (a migration).
  PgResult script(const char* sql) { return PgResult(PQexec(conn_, sql)); }
  /// One statement of a pipeline.
  struct Statement {
    std::string sql;
    Params params;
  };
  /// Sends `statements` at once in libpq's pipeline mode and reads their results, in order: one
  /// round trip for all of them. After a statement fails the server skips the rest
  /// (PGRES_PIPELINE_ABORTED) up to the pipeline's end. Fewer results than statements: the
  /// connection failed (it is reset before its next use).
  std::vector<PgResult> pipeline(const std::vector<Statement>& statements) {
    std::vector<PgResult> out;
    if (PQenterPipelineMode(conn_) != 1) {
      broken_ = true;
      return out;
    }
    bool sent = true;
    for (const Statement& st : statements) {
      const std::vector<const char*> values = st.params.pointers();
      const std::vector<int> lengths = st.params.lengths();
      if (PQsendQueryParams(conn_, st.sql.c_str(), st.params.count(), nullptr, values.data(),
                            lengths.data(), st.params.formats().data(), 0) != 1) {
        sent = false;
        break;
      }
    }
    if (sent && PQpipelineSync(conn_) == 1) {
      for (std::size_t i = 0; i < statements.size(); ++i) {
        PGresult* r = PQgetResult(conn_);
        if (!r) break;
        out.emplace_back(r);
        while (PGresult* rest = PQgetResult(conn_)) PQclear(rest);  // up to the command's end
      }
      if (out.size() == statements.size()) PQclear(PQgetResult(conn_));  // PGRES_PIPELINE_SYNC
    }
    if (out.size() != statements.size() || PQexitPipelineMode(conn_) != 1) {
      out.clear();
      broken_ = true;
    }
    return out;
  }
  /// Resets a connection that broke; true when it is usable.
  bool healthy() {
    if (PQstatus(conn_) == CONNECTION_OK && !broken_) return true;
    broken_ = false;
    PQreset(conn_);
    return PQstatus(conn_) == CONNECTION_OK;
  }
  std::string error() const {
    std::string e = PQerrorMessage(conn_);
    while (!e.empty() && (e.back() == '\n' || e.back() == ' ')) e.pop_back();
    return e;
  }

 private:
  PGconn* conn_;
  bool broken_ = false;  ///< a pipeline failed halfway: reset before the next use
};

/// The URL as shown: its password, if any, left out.
std::string withoutPassword(const std::string& url) {
  const std::size_t scheme = url.find("://");
  const std::size_t at = url.find('@', scheme == std::string::npos ? 0 : scheme + 3);
  if (scheme == std::string::npos || at == std::string::npos) return url;
  const std::size_t colon = url.find(':', scheme + 3);
  if (colon == std::string::npos || colon > at) return url;
  return url.substr(0, colon) + url.substr(at);
}

class PostgresStore final : public Store {
 public:
  PostgresStore(std::vector<std::unique_ptr<Connection>> connections, std::string location)
      : location_(std::move(location)) {
    for (auto& c : connections) free_.push_back(std::move(c));
  }

  Result<bool> createDocument(const DocumentRecord& r, const std::string& documentJson) override {
    BlobBatch batch;
    const std::string document = batch.cut(documentJson);
    const std::int64_t now = nowMs();
    return write("create document " + r.id, r.id, {}, -1, batch,
                 {{"INSERT INTO snapshots (doc_id, version, document) VALUES ($1, $2, $3)",
                   Params().text(r.id).integer(clamped(r.version)).text(document)}},
                 {{"INSERT INTO documents (id, name, edit_token, view_token, version, "
                   "created_ms, updated_ms) VALUES ($1, $2, $3, $4, $5, $6, $6)",
                   Params()
                       .text(r.id)
                       .text(r.name)
                       .text(r.editToken)
                       .text(r.viewToken)
                       .integer(clamped(r.version))
                       .integer(now)}});
  }

  std::vector<DocumentRecord> listDocuments() override {
    return readRecords(
        "SELECT id, name, edit_token, view_token, version, created_ms, updated_ms FROM documents "
        "ORDER BY updated_ms DESC, id",
        {});
  }

  std::optional<DocumentRecord> findDocument(const std::string& id) override {
    std::vector<DocumentRecord> one = readRecords(
        "SELECT id, name, edit_token, view_token, version, created_ms, updated_ms FROM documents "
        "WHERE id = $1",
        Params().text(id));
    if (one.empty()) return std::nullopt;
    return std::move(one.front());
  }

  Result<bool> renameDocument(const std::string& id, const std::string& name) override {
    return transaction("rename " + id, [&](Connection& c) {
      return check(c.run("UPDATE documents SET name = $1, updated_ms = $2 WHERE id = $3",
                         Params().text(name).integer(nowMs()).text(id)));
    });
  }

  Result<bool> setTokens(const std::string& id, const std::string& editToken,
                         const std::string& viewToken) override {
    return transaction("new tokens for " + id, [&](Connection& c) {
      return check(c.run("UPDATE documents SET edit_token = $1, view_token = $2 WHERE id = $3",
                         Params().text(editToken).text(viewToken).text(id)));
    });
  }

  Result<bool> deleteDocument(const std::string& id) override {
    return transaction("delete " + id, [&](Connection& c) {
      // As with SQLite: first the blobs only this document uses, then the document, whose rows
      // in every other table go with it (ON DELETE CASCADE). The blobs another writer is
      // linking right now are locked by it (glint_lock_blobs) and wait for it.
      return check(c.run(
                 "DELETE FROM blobs WHERE id IN (SELECT blob_id FROM doc_blobs WHERE doc_id = $1) "
                 "AND NOT EXISTS (SELECT 1 FROM doc_blobs d WHERE d.blob_id = blobs.id AND "
                 "d.doc_id <> $1)",
                 Params().text(id))) &&
             check(c.run("DELETE FROM documents WHERE id = $1", Params().text(id)));
    });
  }

  Result<bool> appendLog(const std::string& id, const std::vector<LogEntry>& entries,
                         const Fence& fence) override {
    if (entries.empty()) return true;
    struct Cut {
      std::string op, inverse, effect;
    };
    BlobBatch batch;
    std::vector<Cut> cut;
    cut.reserve(entries.size());
    for (const LogEntry& e : entries) {
      Cut one{batch.cut(e.op), batch.cut(e.inverse), ""};
      one.effect = e.effect == e.op ? one.op : batch.cut(e.effect);
      cut.push_back(std::move(one));
    }
    std::vector<Connection::Statement> rows;
    for (std::size_t i = 0; i < entries.size(); ++i) {
      const LogEntry& e = entries[i];
      rows.push_back(
          {"WITH o AS (INSERT INTO ops (doc_id, version, author, author_name, client_seq, kind, "
           "footprint, time_ms) VALUES ($1, $2, $3, $4, $5, $6, $7, $8) RETURNING id) "
           "INSERT INTO op_payloads (op_id, op, inverse, effect) SELECT id, $9, $10, $11 FROM o",
           Params()
               .text(id)
               .integer(clamped(e.version))
               .text(e.author)
               .text(e.authorName.empty() ? e.author : e.authorName)
               .integer(e.clientSeq)
               .text(logKindName(e.kind))
               .text(e.footprint)
               .integer(e.timeMs ? e.timeMs : nowMs())
               .text(cut[i].op)
               .text(cut[i].inverse)
               .text(cut[i].effect)});
    }
    return write("append to the log of " + id, id, fence,
                 static_cast<std::int64_t>(clamped(entries.back().version)), batch, rows);
  }

  Result<bool> writeSnapshot(const std::string& id, const Snapshot& snapshot,
                             const Fence& fence) override {
    BlobBatch batch;
    const std::string document = batch.cut(snapshot.document);
    return write("snapshot " + id, id, fence, -1, batch,
                 {{"INSERT INTO snapshots (doc_id, version, document) VALUES ($1, $2, $3) ON "
                   "CONFLICT (doc_id, version) DO UPDATE SET document = excluded.document",
                   Params().text(id).integer(clamped(snapshot.version)).text(document)}});
  }

  std::optional<Snapshot> latestSnapshot(const std::string& id, std::uint64_t maxVersion) override {
    std::optional<Snapshot> out;
    Expander expander;
    withConnection([&](Connection& c) {
      PgResult r = c.run(
          "SELECT version, document FROM snapshots WHERE doc_id = $1 AND version <= $2 ORDER BY "
          "version DESC LIMIT 1",
          Params().text(id).integer(clamped(maxVersion)));
      if (!r.ok() || r.rows() == 0) return;
      out = Snapshot{static_cast<std::uint64_t>(r.integer(0, 0)), r.text(0, 1)};
      expander.collect(out->document);
      fetchBlobs(c, expander);
    });
    if (!out || expander.empty()) return out;
    expander.unpack();
    out->document = expander.expand(std::move(out->document));
    return out;
  }

  std::vector<LogEntry> log(const std::string& id, std::uint64_t since, std::uint64_t until,
                            std::size_t limit, LogColumns columns) override {
    return readLog(
        columns,
        "WHERE o.doc_id = $1 AND o.version > $2 AND o.version <= $3 ORDER BY o.version "
        "LIMIT $4",
        Params().text(id).integer(clamped(since)).integer(clamped(until)).integer(clamped(limit)));
  }

  std::optional<LogEntry> logEntry(const std::string& id, std::uint64_t version) override {
    std::vector<LogEntry> one = readLog(LogColumns::All, "WHERE o.doc_id = $1 AND o.version = $2",
                                        Params().text(id).integer(clamped(version)));
    if (one.empty()) return std::nullopt;
    return std::move(one.front());
  }

  Result<std::int64_t> addWebhook(const std::string& id, const Webhook& hook) override {
    std::int64_t added = 0;
    Result<bool> done = transaction("register a webhook on " + id, [&](Connection& c) -> bool {
      PgResult r = c.run(
          "INSERT INTO webhooks (doc_id, url, events, secret, created_ms) VALUES ($1, $2, $3, "
          "$4, $5) RETURNING id",
          Params()
              .text(id)
              .text(hook.url)
              .text(joinWebhookEvents(hook.events))
              .text(hook.secret)
              .integer(hook.createdMs ? hook.createdMs : nowMs()));
      if (!r.ok() || r.rows() != 1) return fail(r);
      added = r.integer(0, 0);
      return true;
    });
    if (!done) return done.problems();
    return added;
  }

  Result<bool> deleteWebhook(const std::string& id, std::int64_t hookId) override {
    return changeOneRow("delete a webhook of " + id, id, Fence{},
                        "DELETE FROM webhooks WHERE doc_id = $1 AND id = $2",
                        Params().text(id).integer(hookId));
  }

  std::vector<Webhook> webhooks(const std::string& id) override {
    std::vector<Webhook> out;
    withConnection([&](Connection& c) {
      PgResult r = c.run(
          "SELECT id, url, events, secret, created_ms FROM webhooks WHERE doc_id = $1 ORDER BY "
          "id",
          Params().text(id));
      if (!r.ok()) return;
      for (int i = 0; i < r.rows(); ++i)
        out.push_back({r.integer(i, 0), id, r.text(i, 1), splitWebhookEvents(r.text(i, 2)),
                       r.text(i, 3), r.integer(i, 4)});
    });
    return out;
  }

  Result<bool> addNamedVersion(const std::string& id, const NamedVersion& named,
                               const Fence& fence) override {
    return changeOneRow(
        "name a version of " + id, id, fence,
        "INSERT INTO named_versions (doc_id, name, version, author, author_name, time_ms) "
        "VALUES ($1, $2, $3, $4, $5, $6) ON CONFLICT (doc_id, name) DO NOTHING",
        Params()
            .text(id)
            .text(named.name)
            .integer(clamped(named.version))
            .text(named.author)
            .text(named.authorName)
            .integer(named.timeMs ? named.timeMs : nowMs()));
  }

  Result<bool> deleteNamedVersion(const std::string& id, const std::string& name,
                                  const Fence& fence) override {
    return changeOneRow("unname a version of " + id, id, fence,
                        "DELETE FROM named_versions WHERE doc_id = $1 AND name = $2",
                        Params().text(id).text(name));
  }

  std::vector<NamedVersion> namedVersions(const std::string& id) override {
    // Names in byte order, as SQLite's BINARY collation sorts them, whatever the database's
    // locale.
    return readNamedVersions(
        "SELECT name, version, author, author_name, time_ms FROM named_versions WHERE doc_id = "
        "$1 ORDER BY version, name COLLATE \"C\"",
        Params().text(id));
  }

  std::optional<NamedVersion> namedVersion(const std::string& id,
                                           const std::string& name) override {
    std::vector<NamedVersion> one = readNamedVersions(
        "SELECT name, version, author, author_name, time_ms FROM named_versions WHERE doc_id = "
        "$1 AND name = $2",
        Params().text(id).text(name));
    if (one.empty()) return std::nullopt;
    return std::move(one.front());
  }

  Result<std::int64_t> addComment(const std::string& id, const StoredComment& comment,
                                  const Fence& fence) override {
    std::int64_t added = 0;
    Result<bool> done = transaction("comment on " + id, [&](Connection& c) -> bool {
      if (!fencePasses(c, id, fence)) return false;
      PgResult r = c.run(
          "INSERT INTO comments (doc_id, version, author, author_name, time_ms, text, pin, "
          "resolved, resolved_by, resolved_by_name, resolved_ms) "
          "VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11) RETURNING id",
          Params()
              .text(id)
              .integer(clamped(comment.version))
              .text(comment.author)
              .text(comment.authorName)
              .integer(comment.timeMs ? comment.timeMs : nowMs())
              .text(comment.text)
              .text(comment.pin)
              .integer(comment.resolved ? 1 : 0)
              .text(comment.resolvedBy)
              .text(comment.resolvedByName)
              .integer(comment.resolvedMs));
      if (!r.ok() || r.rows() != 1) return fail(r);
      added = r.integer(0, 0);
      for (const StoredReply& reply : comment.replies) {
        PgResult row = c.run(
            "INSERT INTO comment_replies (comment_id, author, author_name, time_ms, text) "
            "VALUES ($1, $2, $3, $4, $5)",
            Params()
                .integer(added)
                .text(reply.author)
                .text(reply.authorName)
                .integer(reply.timeMs ? reply.timeMs : nowMs())
                .text(reply.text));
        if (!row.ok()) return fail(row);
      }
      return true;
    });
    if (!done) return done.problems();
    return added;
  }

  Result<bool> addCommentReply(const std::string& id, std::int64_t commentId,
                               const StoredReply& reply, const Fence& fence) override {
    bool added = false;
    Result<bool> done = transaction("reply on " + id, [&](Connection& c) -> bool {
      if (!fencePasses(c, id, fence)) return false;
      // Only into a comment of this document: another document's id adds nothing.
      PgResult r = c.run(
          "INSERT INTO comment_replies (comment_id, author, author_name, time_ms, text) "
          "SELECT id, $1, $2, $3, $4 FROM comments WHERE id = $5 AND doc_id = $6",
          Params()
              .text(reply.author)
              .text(reply.authorName)
              .integer(reply.timeMs ? reply.timeMs : nowMs())
              .text(reply.text)
              .integer(commentId)
              .text(id));
      if (!r.ok()) return fail(r);
      added = r.affected() == "1";
      return true;
    });
    if (!done) return done.problems();
    return added;
  }

  Result<bool> setCommentResolved(const std::string& id, std::int64_t commentId, bool resolved,
                                  const std::string& author, const std::string& authorName,
                                  std::int64_t timeMs, const Fence& fence) override {
    return changeOneRow("resolve a comment on " + id, id, fence,
                        "UPDATE comments SET resolved = $1, resolved_by = $2, "
                        "resolved_by_name = $3, resolved_ms = $4 WHERE id = $5 AND doc_id = $6",
                        Params()
                            .integer(resolved ? 1 : 0)
                            .text(author)
                            .text(authorName)
                            .integer(timeMs ? timeMs : nowMs())
                            .integer(commentId)
                            .text(id));
  }

  Result<bool> deleteComment(const std::string& id, std::int64_t commentId,
                             const Fence& fence) override {
    return changeOneRow("delete a comment on " + id, id, fence,
                        "DELETE FROM comments WHERE id = $1 AND doc_id = $2",
                        Params().integer(commentId).text(id));
  }

  std::vector<StoredComment> comments(const std::string& id) override {
    std::vector<StoredComment> out = readComments(
        std::string(kCommentColumns) + "WHERE doc_id = $1 ORDER BY id", Params().text(id));
    withConnection([&](Connection& c) {
      PgResult r = c.run(
          "SELECT r.comment_id, r.author, r.author_name, r.time_ms, r.text FROM comment_replies "
          "r JOIN comments c ON c.id = r.comment_id WHERE c.doc_id = $1 ORDER BY r.comment_id, "
          "r.id",
          Params().text(id));
      if (!r.ok()) return;
      std::size_t at = 0;
      for (int i = 0; i < r.rows(); ++i) {
        const std::int64_t commentId = r.integer(i, 0);
        while (at < out.size() && out[at].id != commentId) ++at;
        if (at == out.size()) break;  // both sorted by comment id
        out[at].replies.push_back({r.text(i, 1), r.text(i, 2), r.integer(i, 3), r.text(i, 4)});
      }
    });
    return out;
  }

  std::optional<StoredComment> comment(const std::string& id, std::int64_t commentId) override {
    std::vector<StoredComment> one =
        readComments(std::string(kCommentColumns) + "WHERE id = $1 AND doc_id = $2",
                     Params().integer(commentId).text(id));
    if (one.empty()) return std::nullopt;
    withConnection([&](Connection& c) {
      PgResult r = c.run(
          "SELECT author, author_name, time_ms, text FROM comment_replies WHERE comment_id = $1 "
          "ORDER BY id",
          Params().integer(commentId));
      if (!r.ok()) return;
      for (int i = 0; i < r.rows(); ++i)
        one.front().replies.push_back({r.text(i, 0), r.text(i, 1), r.integer(i, 2), r.text(i, 3)});
    });
    return std::move(one.front());
  }

  std::size_t commentCount(const std::string& id) override {
    std::size_t count = 0;
    withConnection([&](Connection& c) {
      PgResult r = c.run("SELECT count(*) FROM comments WHERE doc_id = $1", Params().text(id));
      if (r.ok() && r.rows() == 1) count = static_cast<std::size_t>(r.integer(0, 0));
    });
    return count;
  }

  Result<std::int64_t> putImage(const std::string& docId, const std::string& name,
                                const std::string& format, std::span<const std::uint8_t> bytes,
                                const std::function<void()>& betweenParts) override {
    const bool parted = bytes.size() > kImagePartBytes;
    std::int64_t id = 0;
    Result<bool> first = transaction("store image", [&](Connection& c) -> bool {
      PgResult r = c.run(
          "INSERT INTO images (doc_id, name, format, bytes, time_ms, parts) VALUES ($1, $2, $3, "
          "$4, $5, $6) RETURNING id",
          Params()
              .text(docId)
              .text(name)
              .text(format)
              .bytes(parted ? std::span<const std::uint8_t>() : bytes)
              .integer(nowMs())
              .integer(parted ? -1 : 0));
      if (!r.ok()) return fail(r);
      id = r.integer(0, 0);
      return true;
    });
    if (!first) return first.problems();
    if (!parted) return id;
    // A part per transaction, as with SQLite; the row says -1 parts until the last is in.
    const std::size_t count = (bytes.size() + kImagePartBytes - 1) / kImagePartBytes;
    for (std::size_t part = 0; part < count; ++part) {
      if (betweenParts) betweenParts();
      Result<bool> done = transaction("store image " + std::to_string(id), [&](Connection& c) {
        const std::size_t at = part * kImagePartBytes;
        if (!check(
                c.run("INSERT INTO image_parts (image_id, part, bytes) VALUES ($1, $2, $3)",
                      Params()
                          .integer(id)
                          .integer(static_cast<std::int64_t>(part))
                          .bytes(bytes.subspan(at, std::min(kImagePartBytes, bytes.size() - at))))))
          return false;
        if (part + 1 < count) return true;
        PgResult whole = c.run("UPDATE images SET parts = $1 WHERE id = $2 AND parts = -1",
                               Params().integer(static_cast<std::int64_t>(count)).integer(id));
        if (!whole.ok()) return fail(whole);
        return whole.affected() == "1" ||
               refuse(Problem{"", "image " + std::to_string(id) + " went"});
      });
      if (!done) {
        (void)deleteImage(id);
        return done.problems();
      }
    }
    return id;
  }

  Result<bool> deleteImage(std::int64_t id) override {
    return transaction("delete image " + std::to_string(id), [&](Connection& c) {
      return check(c.run("DELETE FROM images WHERE id = $1", Params().integer(id)));
    });
  }

  std::optional<StoredImage> image(std::int64_t id) override {
    std::optional<StoredImage> out;
    withConnection([&](Connection& c) {
      PgResult r = c.run(
          "SELECT id, doc_id, name, format, bytes, parts FROM images WHERE id = $1 AND parts >= 0",
          Params().integer(id), true);
      if (!r.ok() || r.rows() == 0) return;
      StoredImage image{r.integer(0, 0), r.text(0, 1), r.text(0, 2), r.text(0, 3), r.bytes(0, 4)};
      const std::int64_t parts = r.integer(0, 5);
      if (parts > 0) {
        PgResult p = c.run("SELECT part, bytes FROM image_parts WHERE image_id = $1 ORDER BY part",
                           Params().integer(id), true);
        if (!p.ok() || p.rows() != parts) return;
        for (int i = 0; i < p.rows(); ++i) {
          if (p.integer(i, 0) != i) return;  // a part missing: not this file
          const std::vector<std::uint8_t> bytes = p.bytes(i, 1);
          image.bytes.insert(image.bytes.end(), bytes.begin(), bytes.end());
        }
      }
      out = std::move(image);
    });
    return out;
  }

  std::vector<std::int64_t> imageIdsOfFormat(const std::string& format) override {
    std::vector<std::int64_t> out;
    withConnection([&](Connection& c) {
      PgResult r = c.run("SELECT id FROM images WHERE format = $1 AND parts >= 0 ORDER BY id",
                         Params().text(format));
      if (!r.ok()) return;
      for (int i = 0; i < r.rows(); ++i) out.push_back(r.integer(i, 0));
    });
    return out;
  }

  std::vector<StoredImage> imagesOfFormat(const std::string& format) override {
    std::vector<StoredImage> out;
    withConnection([&](Connection& c) {
      PgResult r = c.run(
          "SELECT id, doc_id, name, format FROM images WHERE format = $1 AND parts >= 0 "
          "ORDER BY id",
          Params().text(format));
      if (!r.ok()) return;
      for (int i = 0; i < r.rows(); ++i)
        out.push_back({r.integer(i, 0), r.text(i, 1), r.text(i, 2), r.text(i, 3), {}});
    });
    return out;
  }

  Result<LeaseState> acquireLease(const std::string& id, const std::string& holder,
                                  const std::string& url, std::int64_t ttlMs) override {
    std::optional<LeaseState> state;
    bool missing = false;
    Result<bool> done = transaction("lease " + id, [&](Connection& c) -> bool {
      PgResult exists = c.run("SELECT 1 FROM documents WHERE id = $1", Params().text(id));
      if (!exists.ok()) return fail(exists);
      if (exists.rows() == 0) {
        missing = true;
        return true;
      }
      // As SQLite's kAcquireLeaseSql, on the database's clock.
      const std::string sql =
          std::string(
              "INSERT INTO leases (doc_id, holder, url, epoch, expires_ms) VALUES ($1, $2, "
              "$3, 1, ") +
          kDbNowMs +
          " + $4) ON CONFLICT (doc_id) DO UPDATE SET "
          "epoch = CASE WHEN leases.holder = excluded.holder THEN leases.epoch ELSE leases.epoch "
          "+ 1 END, holder = excluded.holder, url = excluded.url, expires_ms = excluded.expires_ms "
          "WHERE leases.holder = excluded.holder OR leases.expires_ms <= " +
          kDbNowMs + " RETURNING epoch";
      PgResult r = c.run(sql.c_str(), Params().text(id).text(holder).text(url).integer(ttlMs));
      if (!r.ok()) return fail(r);
      if (r.rows() == 1) {
        state = LeaseState{true, static_cast<std::uint64_t>(r.integer(0, 0)), holder, url, ttlMs};
        return true;
      }
      state = leaseOn(c, id);
      return state.has_value() || refuse(Problem{"", "the lease of " + id + " went"});
    });
    if (missing) return Problem{"", "not-found"};
    if (!done) return done.problems();
    return *state;
  }

  Result<std::vector<std::pair<std::string, std::uint64_t>>> renewLeases(
      const std::string& holder, const std::vector<std::string>& ids, std::int64_t ttlMs) override {
    std::vector<std::pair<std::string, std::uint64_t>> held;
    if (ids.empty()) return held;
    Result<bool> done = transaction("renew leases", [&](Connection& c) -> bool {
      // A renewal lost in a crash of the database only shortens the lease (the next holder is
      // fenced from the old one all the same), so it need not wait for the WAL's flush.
      if (!check(c.run("SET LOCAL synchronous_commit = off"))) return false;
      std::string list = "{";
      for (std::size_t i = 0; i < ids.size(); ++i) {
        list += i ? ",\"" : "\"";
        for (char ch : ids[i]) {
          if (ch == '"' || ch == '\\') list += '\\';
          list += ch;
        }
        list += '"';
      }
      list += "}";
      const std::string sql = std::string("UPDATE leases SET expires_ms = ") + kDbNowMs +
                              " + $1 WHERE holder = $2 AND doc_id = ANY($3::text[]) RETURNING "
                              "doc_id, epoch";
      PgResult r = c.run(sql.c_str(), Params().integer(ttlMs).text(holder).text(list));
      if (!r.ok()) return fail(r);
      for (int i = 0; i < r.rows(); ++i)
        held.emplace_back(r.text(i, 0), static_cast<std::uint64_t>(r.integer(i, 1)));
      return true;
    });
    if (!done) return done.problems();
    return held;
  }

  Result<bool> releaseLease(const std::string& id, const Fence& fence) override {
    return transaction("release the lease of " + id, [&](Connection& c) {
      return check(
          c.run("UPDATE leases SET expires_ms = 0 WHERE doc_id = $1 AND holder = $2 AND epoch = $3",
                Params().text(id).text(fence.holder).integer(clamped(fence.epoch))));
    });
  }

  std::optional<LeaseState> lease(const std::string& id) override {
    std::optional<LeaseState> out;
    withConnection([&](Connection& c) { out = leaseOn(c, id); });
    return out;
  }

  Result<std::string> setting(const std::string& key, const std::string& initial) override {
    std::string value;
    Result<bool> done = transaction("setting " + key, [&](Connection& c) -> bool {
      if (!check(c.run("INSERT INTO settings (key, value) VALUES ($1, $2) ON CONFLICT DO NOTHING",
                       Params().text(key).text(initial))))
        return false;
      PgResult r = c.run("SELECT value FROM settings WHERE key = $1", Params().text(key));
      if (!r.ok()) return fail(r);
      if (r.rows() != 1) return refuse(Problem{"", "no setting " + key});
      value = r.text(0, 0);
      return true;
    });
    if (!done) return done.problems();
    return value;
  }

  Result<bool> checkpointNow() override { return true; }

  std::string integrityCheck() override {
    std::string out = "cannot read the database";
    withConnection([&](Connection& c) {
      PgResult r = c.run(
          "SELECT (SELECT count(*) FROM ops o WHERE NOT EXISTS (SELECT 1 FROM op_payloads p WHERE "
          "p.op_id = o.id)), (SELECT count(*) FROM doc_blobs d WHERE NOT EXISTS (SELECT 1 FROM "
          "blobs b WHERE b.id = d.blob_id))");
      if (!r.ok()) return;
      const std::int64_t orphanOps = r.integer(0, 0), danglingLinks = r.integer(0, 1);
      out = orphanOps == 0 && danglingLinks == 0
                ? "ok"
                : std::to_string(orphanOps) + " log rows without payload, " +
                      std::to_string(danglingLinks) + " links to missing blobs";
    });
    return out;
  }

  BlobStats blobStats() override {
    BlobStats out;
    withConnection([&](Connection& c) {
      PgResult r = c.run(
          "SELECT count(*), COALESCE(sum(raw_bytes), 0), COALESCE(sum(octet_length(data)), 0) "
          "FROM blobs");
      if (!r.ok()) return;
      out = {static_cast<std::uint64_t>(r.integer(0, 0)),
             static_cast<std::uint64_t>(r.integer(0, 1)),
             static_cast<std::uint64_t>(r.integer(0, 2))};
    });
    return out;
  }

  std::uint64_t usedBytes() override {
    std::uint64_t out = 0;
    withConnection([&](Connection& c) {
      PgResult r = c.run(
          "SELECT COALESCE(sum(pg_total_relation_size(c.oid)), 0)::bigint FROM pg_class c JOIN "
          "pg_namespace n ON n.oid = c.relnamespace WHERE c.relkind = 'r' AND n.nspname = "
          "current_schema()");
      if (r.ok()) out = static_cast<std::uint64_t>(r.integer(0, 0));
    });
    return out;
  }

  const std::string& location() const override { return location_; }

 private:
  /// Lends a connection for `body` (waits for one to be free).
  template <typename F>
  void withConnection(F body) {
    std::unique_ptr<Connection> c;
    {
      std::unique_lock lock(poolMutex_);
      poolFree_.wait(lock, [&] { return !free_.empty(); });
      c = std::move(free_.back());
      free_.pop_back();
    }
    struct GiveBack {
      PostgresStore* store;
      std::unique_ptr<Connection>& c;
      ~GiveBack() {
        {
          std::lock_guard lock(store->poolMutex_);
          store->free_.push_back(std::move(c));
        }
        store->poolFree_.notify_one();
      }
    } giveBack{this, c};
    if (!c->healthy()) {
      lastProblem() = Problem{"", location_ + ": " + c->error()};
      return;
    }
    body(*c);
  }

  /// The problem a failed statement left for its transaction (per thread: a transaction runs on
  /// its caller's thread, on the connection lent to it).
  static std::optional<Problem>& lastProblem() {
    thread_local std::optional<Problem> problem;
    return problem;
  }
  static bool fail(const PgResult& r) {
    lastProblem() = Problem{"", r.error()};
    return false;
  }
  static bool check(const PgResult& r) { return r.ok() || fail(r); }
  static bool refuse(Problem p) {
    lastProblem() = std::move(p);
    return false;
  }

  /// Runs `body` in a transaction on a lent connection; rolls back when it returns false.
  template <typename F>
  Result<bool> transaction(const std::string& what, F body) {
    lastProblem().reset();
    bool committed = false;
    withConnection([&](Connection& c) {
      if (!check(c.run("BEGIN"))) return;
      if (!body(c)) {
        c.exec("ROLLBACK");
        return;
      }
      committed = check(c.run("COMMIT"));
    });
    if (committed) return true;
    Problem p = lastProblem().value_or(Problem{"", "failed"});
    if (p.pointer != kFencedPointer) p.message = "storage: " + what + ": " + p.message;
    return p;
  }
  void packMissing(BlobBatch& batch) {
    batch.packed.resize(batch.blobs.size());
    if (batch.blobs.empty()) return;
    std::vector<bool> missing(batch.blobs.size(), true);
    withConnection([&](Connection& c) {
      std::vector<std::optional<std::span<const std::uint8_t>>> hashes;
      for (const blob::CutBlob& b : batch.blobs) hashes.emplace_back(hashBytes(b.hash));
      PgResult r = c.run("SELECT hash FROM blobs WHERE hash = ANY($1::bytea[])",
                         Params().byteaArray(hashes), true);
      if (!r.ok()) return;
      std::set<blob::Sha256> present;
      for (int i = 0; i < r.rows(); ++i)
        if (std::optional<blob::Sha256> h = sha256From(r.bytes(i, 0))) present.insert(*h);
      for (std::size_t i = 0; i < batch.blobs.size(); ++i)
        missing[i] = !present.contains(batch.blobs[i].hash);
    });
    batch.packWhere(missing);
  }

  /// A write of document `id` in one round trip (Connection::pipeline) and its commit: BEGIN;
  /// glint_begin_write (the fence, then the version unless `version` < 0); the blobs the
  /// database lacked when asked, inserted; every blob of the batch locked (glint_lock_blobs) and
  /// linked to the document; `rows`; COMMIT. Any failure rolls it all back. A blob that a
  /// deletion freed between the asking and the write (GL002) makes it go again with every blob
  /// packed.
  Result<bool> write(const std::string& what, const std::string& id, const Fence& fence,
                     std::int64_t version, BlobBatch& batch,
                     const std::vector<Connection::Statement>& rows,
                     const std::vector<Connection::Statement>& first = {}) {
    lastProblem().reset();
    // A few blobs are packed whatever the database holds: asking would cost a round trip.
    if (batch.blobs.size() <= kAskAboveBlobs)
      batch.packWhere(std::vector<bool>(batch.blobs.size(), true));
    else
      packMissing(batch);
    for (int attempt = 0;; ++attempt) {
      std::vector<Connection::Statement> statements;
      statements.push_back({"BEGIN", {}});
      statements.insert(statements.end(), first.begin(), first.end());
      statements.push_back(
          {"SELECT glint_begin_write($1, $2, $3, $4, $5)", Params()
                                                               .text(id)
                                                               .integer(version)
                                                               .integer(nowMs())
                                                               .text(fence.holder)
                                                               .integer(clamped(fence.epoch))});
      std::vector<std::optional<std::span<const std::uint8_t>>> hashes, newHashes, newData;
      std::vector<std::int64_t> codecs, rawBytes;
      for (std::size_t i = 0; i < batch.blobs.size(); ++i) {
        hashes.emplace_back(hashBytes(batch.blobs[i].hash));
        if (!batch.packed[i]) continue;
        newHashes.emplace_back(hashBytes(batch.blobs[i].hash));
        newData.emplace_back(std::span<const std::uint8_t>(batch.packed[i]->data));
        codecs.push_back(static_cast<std::int64_t>(batch.packed[i]->codec));
        rawBytes.push_back(static_cast<std::int64_t>(batch.packed[i]->rawBytes));
      }
      if (!newHashes.empty())
        statements.push_back(
            {"INSERT INTO blobs (hash, codec, raw_bytes, data) SELECT * FROM unnest($1::bytea[], "
             "$2::int[], $3::bigint[], $4::bytea[]) ON CONFLICT (hash) DO NOTHING",
             Params().byteaArray(newHashes).integerArray(codecs).integerArray(rawBytes).byteaArray(
                 newData)});
      if (!hashes.empty()) {
        statements.push_back({"SELECT glint_lock_blobs($1::bytea[])", Params().byteaArray(hashes)});
        statements.push_back(
            {"INSERT INTO doc_blobs (doc_id, blob_id) SELECT $1, id FROM blobs "
             "WHERE hash = ANY($2::bytea[]) ON CONFLICT DO NOTHING",
             Params().text(id).byteaArray(hashes)});
      }
      statements.insert(statements.end(), rows.begin(), rows.end());
      statements.push_back({"COMMIT", {}});

      std::optional<Problem> problem;
      std::string state;
      withConnection([&](Connection& c) {
        std::vector<PgResult> results = c.pipeline(statements);
        if (results.size() != statements.size()) {
          problem = Problem{"", "storage: " + what + ": " + c.error()};
          return;
        }
        for (const PgResult& r : results)
          if (!r.ok() && PQresultStatus(r.get()) != PGRES_PIPELINE_ABORTED) {
            state = r.state();
            problem = Problem{"", "storage: " + what + ": " + r.error()};
            break;
          }
        if (problem) c.exec("ROLLBACK");  // the transaction block failed: end it
      });
      if (!problem) {
        if (lastProblem())  // the connection was broken: nothing was sent
          return Problem{"", "storage: " + what + ": " + lastProblem()->message};
        return true;
      }
      if (state == "GL001") return fencedProblem(id, fence);
      if (state == "GL002" && attempt == 0) {
        batch.packWhere(std::vector<bool>(batch.blobs.size(), true));
        continue;
      }
      return *problem;
    }
  }

  std::optional<LeaseState> leaseOn(Connection& c, const std::string& id) {
    const std::string sql = std::string("SELECT holder, url, epoch, expires_ms - ") + kDbNowMs +
                            " FROM leases WHERE doc_id = $1";
    PgResult r = c.run(sql.c_str(), Params().text(id));
    if (!r.ok() || r.rows() == 0) return std::nullopt;
    return LeaseState{false, static_cast<std::uint64_t>(r.integer(0, 2)), r.text(0, 0),
                      r.text(0, 1), r.integer(0, 3)};
  }

  void fetchBlobs(Connection& c, Expander& expander) {
    if (expander.empty()) return;
    std::vector<blob::Sha256> wanted = expander.wanted();
    std::vector<std::optional<std::span<const std::uint8_t>>> hashes;
    for (const blob::Sha256& h : wanted) hashes.emplace_back(hashBytes(h));
    PgResult r =
        c.run("SELECT hash, codec, raw_bytes, data FROM blobs WHERE hash = ANY($1::bytea[])",
              Params().byteaArray(hashes), true);
    if (!r.ok()) return;
    for (int i = 0; i < r.rows(); ++i) {
      std::optional<blob::Sha256> h = sha256From(r.bytes(i, 0));
      if (!h) continue;
      expander.supply(*h, PackedBlob{static_cast<blob::Codec>(r.integer(i, 1)),
                                     static_cast<std::uint64_t>(r.integer(i, 2)), r.bytes(i, 3)});
    }
  }

  /// One statement that changes at most one row, in a transaction behind `fence`: whether it
  /// changed one (an INSERT ... DO NOTHING that found its key taken, a DELETE or UPDATE that
  /// found no such row: false, and nothing written).
  Result<bool> changeOneRow(const std::string& what, const std::string& id, const Fence& fence,
                            const char* sql, const Params& params) {
    bool changed = false;
    Result<bool> done = transaction(what, [&](Connection& c) -> bool {
      if (!fencePasses(c, id, fence)) return false;
      PgResult r = c.run(sql, params);
      if (!r.ok()) return fail(r);
      changed = r.affected() == "1";
      return true;
    });
    if (!done) return done.problems();
    return changed;
  }

  /// In a transaction: true when `fence` is unchecked or still holds the lease of `id` (the row
  /// locked until the commit, as glint_begin_write does for the log); else refuses with the
  /// fenced problem.
  bool fencePasses(Connection& c, const std::string& id, const Fence& fence) {
    PgResult r =
        c.run("SELECT glint_begin_write($1, -1, $2, $3, $4)",
              Params().text(id).integer(nowMs()).text(fence.holder).integer(clamped(fence.epoch)));
    if (r.ok()) return true;
    if (r.state() == "GL001") return refuse(fencedProblem(id, fence));
    return fail(r);
  }

  std::vector<NamedVersion> readNamedVersions(const char* sql, const Params& params) {
    std::vector<NamedVersion> out;
    withConnection([&](Connection& c) {
      PgResult r = c.run(sql, params);
      if (!r.ok()) return;
      for (int i = 0; i < r.rows(); ++i)
        out.push_back({r.text(i, 0), static_cast<std::uint64_t>(r.integer(i, 1)), r.text(i, 2),
                       r.text(i, 3), r.integer(i, 4)});
    });
    return out;
  }

  static constexpr const char* kCommentColumns =
      "SELECT id, version, author, author_name, time_ms, text, pin, resolved, resolved_by, "
      "resolved_by_name, resolved_ms FROM comments ";

  std::vector<StoredComment> readComments(const std::string& sql, const Params& params) {
    std::vector<StoredComment> out;
    withConnection([&](Connection& c) {
      PgResult r = c.run(sql.c_str(), params);
      if (!r.ok()) return;
      for (int i = 0; i < r.rows(); ++i) {
        StoredComment comment;
        comment.id = r.integer(i, 0);
        comment.version = static_cast<std::uint64_t>(r.integer(i, 1));
        comment.author = r.text(i, 2);
        comment.authorName = r.text(i, 3);
        comment.timeMs = r.integer(i, 4);
        comment.text = r.text(i, 5);
        comment.pin = r.text(i, 6);
        comment.resolved = r.integer(i, 7) != 0;
        comment.resolvedBy = r.text(i, 8);
        comment.resolvedByName = r.text(i, 9);
        comment.resolvedMs = r.integer(i, 10);
        out.push_back(std::move(comment));
      }
    });
    return out;
  }

  std::vector<DocumentRecord> readRecords(const char* sql, const Params& params) {
    std::vector<DocumentRecord> out;
    withConnection([&](Connection& c) {
      PgResult r = c.run(sql, params);
      if (!r.ok()) return;
      for (int i = 0; i < r.rows(); ++i)
        out.push_back({r.text(i, 0), r.text(i, 1), r.text(i, 2), r.text(i, 3),
                       static_cast<std::uint64_t>(r.integer(i, 4)), r.integer(i, 5),
                       r.integer(i, 6)});
    });
    return out;
  }

  /// A log read: the same columns as SQLite's (version, author, author name, client seq, kind,
  /// footprint, time, op, inverse, effect), the payloads not asked for ''.
  std::vector<LogEntry> readLog(LogColumns columns, const char* where, const Params& params) {
    const std::string sql = logSelectSql(columns, where);
    std::vector<LogEntry> out;
    Expander expander;
    withConnection([&](Connection& c) {
      PgResult r = c.run(sql.c_str(), params);
      if (!r.ok()) return;
      for (int i = 0; i < r.rows(); ++i) {
        LogEntry e;
        e.version = static_cast<std::uint64_t>(r.integer(i, 0));
        e.author = r.text(i, 1);
        e.authorName = r.text(i, 2);
        e.clientSeq = r.integer(i, 3);
        e.kind = logKindFromName(r.text(i, 4)).value_or(LogKind::Op);
        e.footprint = r.text(i, 5);
        e.timeMs = r.integer(i, 6);
        e.op = r.text(i, 7);
        e.inverse = r.text(i, 8);
        e.effect = r.text(i, 9);
        expander.collect(e.op);
        expander.collect(e.inverse);
        expander.collect(e.effect);
        out.push_back(std::move(e));
      }
      fetchBlobs(c, expander);
    });
    if (expander.empty()) return out;
    expander.unpack();
    for (LogEntry& e : out) {
      e.op = expander.expand(std::move(e.op));
      e.inverse = expander.expand(std::move(e.inverse));
      e.effect = expander.expand(std::move(e.effect));
    }
    return out;
  }

  const std::string location_;
  std::mutex poolMutex_;
  std::condition_variable poolFree_;
  std::vector<std::unique_ptr<Connection>> free_;
};

/// Applies the migrations not applied yet, each in a transaction of its own, under an advisory
/// lock held by this connection's session (another node starting at once waits, then finds them
/// applied).
Result<bool> migrate(Connection& c, const std::string& location) {
  auto problem = [&](const PgResult& r) {
    return Problem{"", "storage: cannot migrate " + location + ": " + r.error()};
  };
  if (PgResult r = c.run("SELECT pg_advisory_lock($1)", Params().integer(kMigrationLock)); !r.ok())
    return problem(r);
  struct Unlock {
    Connection& c;
    ~Unlock() { c.run("SELECT pg_advisory_unlock($1)", Params().integer(kMigrationLock)); }
  } unlock{c};
  if (PgResult r = c.run(
          "CREATE TABLE IF NOT EXISTS schema_migrations (version INTEGER PRIMARY KEY, applied_ms "
          "BIGINT NOT NULL)");
      !r.ok())
    return problem(r);
  PgResult applied = c.run("SELECT COALESCE(max(version), 0) FROM schema_migrations");
  if (!applied.ok()) return problem(applied);
  const std::int64_t have = applied.integer(0, 0);
  const std::int64_t known = static_cast<std::int64_t>(std::size(kMigrations));
  if (have > known)
    return Problem{"", "storage: " + location + " was written by a newer Glint (schema " +
                           std::to_string(have) + ", this one reads " + std::to_string(known) +
                           ")"};
  for (std::int64_t v = have + 1; v <= known; ++v) {
    if (PgResult r = c.run("BEGIN"); !r.ok()) return problem(r);
    PgResult step = c.script(kMigrations[v - 1]);
    if (step.ok())
      step = c.run("INSERT INTO schema_migrations (version, applied_ms) VALUES ($1, $2)",
                   Params().integer(v).integer(nowMs()));
    if (step.ok()) step = c.run("COMMIT");
    if (!step.ok()) {
      c.exec("ROLLBACK");
      return problem(step);
    }
  }
  // A file whose parts were still being written when a server stopped.
  if (PgResult r = c.run("DELETE FROM images WHERE parts < 0 AND time_ms < $1",
                         Params().integer(nowMs() - 60'000));
      !r.ok())
    return problem(r);
  return true;
}

}  // namespace

namespace store_detail {

Result<std::unique_ptr<Store>> openPostgresStore(const std::string& url, StoreOptions) {
  const std::string location = withoutPassword(url);
  std::vector<std::unique_ptr<Connection>> connections;
  for (int i = 0; i < kConnections; ++i) {
    PGconn* conn = PQconnectdb(url.c_str());
    auto c = std::make_unique<Connection>(conn);
    if (PQstatus(conn) != CONNECTION_OK)
      return Problem{"/store", "cannot connect to " + location + ": " + c->error()};
    // Notices ("relation already exists, skipping") are not errors; they stay out of the log.
    PQsetNoticeProcessor(
        conn, [](void*, const char*) {}, nullptr);
    if (PQclientEncoding(conn) != pg_char_to_encoding("UTF8") &&
        PQsetClientEncoding(conn, "UTF8") != 0)
      return Problem{"/store", "cannot speak UTF-8 with " + location + ": " + c->error()};
    connections.push_back(std::move(c));
  }
  if (Result<bool> migrated = migrate(*connections.front(), location); !migrated)
    return migrated.problems();
  return std::unique_ptr<Store>(new PostgresStore(std::move(connections), location));
}

}  // namespace store_detail
}  // namespace glint::server
