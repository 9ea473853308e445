#include "store_common.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

namespace glint::server {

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

bool wasFenced(const std::vector<Problem>& problems) {
  for (const Problem& p : problems)
    if (p.pointer == kFencedPointer) return true;
  return false;
}

Result<bool> Store::renewLease(const std::string& id, const Fence& fence, std::int64_t ttlMs) {
  Result<std::vector<std::pair<std::string, std::uint64_t>>> held =
      renewLeases(fence.holder, {id}, ttlMs);
  if (!held) return held.problems();
  for (const auto& [doc, epoch] : held.value())
    if (doc == id && epoch == fence.epoch) return true;
  return false;
}

bool Store::isDatabaseUrl(const std::string& location) {
  return location.starts_with("postgresql://") || location.starts_with("postgres://");
}

Result<std::unique_ptr<Store>> Store::open(const std::string& location, StoreOptions options) {
  if (isDatabaseUrl(location)) return store_detail::openPostgresStore(location, std::move(options));
  return store_detail::openSqliteStore(location, std::move(options));
}

namespace store_detail {

std::int64_t nowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::int64_t clamped(std::uint64_t v) {
  return static_cast<std::int64_t>(std::min<std::uint64_t>(v, INT64_MAX));
}

std::optional<LogKind> logKindFromName(const std::string& name) {
  for (LogKind k : {LogKind::Op, LogKind::Undo, LogKind::Redo, LogKind::Replace})
    if (name == logKindName(k)) return k;
  return std::nullopt;
}

std::string joinWebhookEvents(const std::vector<std::string>& events) {
  std::string out;
  for (const std::string& e : events) out += (out.empty() ? "" : ",") + e;
  return out;
}

std::vector<std::string> splitWebhookEvents(const std::string& column) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= column.size() && !column.empty()) {
    const std::size_t comma = column.find(',', start);
    out.push_back(
        column.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

Problem fencedProblem(const std::string& id, const Fence& fence) {
  return Problem{kFencedPointer, "document " + id + " is no longer held by " + fence.holder +
                                     " at epoch " + std::to_string(fence.epoch) +
                                     ": another server took it over"};
}

std::optional<blob::Sha256> sha256From(std::span<const std::uint8_t> bytes) {
  blob::Sha256 h{};
  if (bytes.size() != h.size()) return std::nullopt;
  std::copy(bytes.begin(), bytes.end(), h.begin());
  return h;
}

std::string logSelectSql(LogColumns columns, const char* where) {
  std::string sql =
      "SELECT o.version, o.author, o.author_name, o.client_seq, o.kind, o.footprint, o.time_ms, ";
  if (has(columns, LogColumns::Op))
    sql += "COALESCE(p.op, ''), ";
  else if (has(columns, LogColumns::Replay))
    sql += "CASE WHEN COALESCE(p.effect, '') = '' THEN COALESCE(p.op, '') ELSE '' END, ";
  else
    sql += "'', ";
  sql += has(columns, LogColumns::Inverse) ? "COALESCE(p.inverse, ''), " : "'', ";
  sql += has(columns, LogColumns::Effect) || has(columns, LogColumns::Replay)
             ? "COALESCE(p.effect, '')"
             : "''";
  sql += " FROM ops o ";
  if (columns != LogColumns::Metadata) sql += "LEFT JOIN op_payloads p ON p.op_id = o.id ";
  sql += where;
  return sql;
}

PackedBlob pack(std::span<const std::uint8_t> raw) {
  PackedBlob p{blob::kStoreCodec, raw.size(),
               blob::compress(raw, blob::kStoreCodec, blob::kStoreLevel)};
  // Stored as they are when compression does not pay (or failed).
  if (p.data.empty() || p.data.size() >= raw.size())
    p = {blob::Codec::Raw, raw.size(), {raw.begin(), raw.end()}};
  return p;
}

void BlobBatch::packWhere(const std::vector<bool>& missing) {
  packed.resize(blobs.size());
  for (std::size_t i = 0; i < blobs.size(); ++i)
    if (i < missing.size() && missing[i]) packed[i] = pack(blobs[i].bytes);
}

void Expander::collect(const std::string& text) {
  if (text.find(R"({"$blob":")") == std::string::npos) return;
  for (const blob::BlobRef& ref : blob::findBlobRefs(text)) wanted_.emplace(ref.hash, Entry{});
}

std::vector<blob::Sha256> Expander::wanted() const {
  std::vector<blob::Sha256> out;
  out.reserve(wanted_.size());
  for (const auto& [hash, entry] : wanted_) out.push_back(hash);
  return out;
}

void Expander::supply(const blob::Sha256& hash, PackedBlob packed) {
  if (auto it = wanted_.find(hash); it != wanted_.end()) it->second.packed = std::move(packed);
}

void Expander::unpack() {
  for (auto& [hash, entry] : wanted_) {
    if (!entry.packed) {
      std::fprintf(stderr, "glint: storage: blob %s is missing\n", blob::toHex(hash).c_str());
      continue;
    }
    std::optional<std::vector<std::uint8_t>> raw =
        blob::decompress(entry.packed->data, entry.packed->codec, entry.packed->rawBytes);
    if (!raw || blob::sha256(*raw) != hash) {
      std::fprintf(stderr, "glint: storage: blob %s is corrupt\n", blob::toHex(hash).c_str());
      continue;
    }
    entry.packed.reset();
    entry.base64 = blob::encodeBase64(*raw);
    entry.ok = true;
  }
}

std::string Expander::expand(std::string text) const {
  if (wanted_.empty() || text.find(R"({"$blob":")") == std::string::npos) return text;
  const std::vector<blob::BlobRef> refs = blob::findBlobRefs(text);
  std::string out;
  std::size_t size = text.size();
  for (const blob::BlobRef& ref : refs)
    if (const Entry* e = find(ref)) size += e->base64.size() + 2 - (ref.end - ref.begin);
  out.reserve(size);
  std::size_t copied = 0;
  for (const blob::BlobRef& ref : refs) {
    const Entry* e = find(ref);
    if (!e) continue;
    out.append(text, copied, ref.begin - copied);
    out += '"';
    out += e->base64;
    out += '"';
    copied = ref.end;
  }
  out.append(text, copied, std::string::npos);
  return out;
}

const Expander::Entry* Expander::find(const blob::BlobRef& ref) const {
  auto it = wanted_.find(ref.hash);
  if (it == wanted_.end() || !it->second.ok) return nullptr;
  // The reference's byte count must be the blob's (base64 of n bytes is 4 ceil(n / 3) long).
  if (it->second.base64.size() != (ref.bytes + 2) / 3 * 4) return nullptr;
  return &it->second;
}

}  // namespace store_detail
}  // namespace glint::server
