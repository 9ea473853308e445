#include "glint/server/document_load.h"

#include <optional>
#include <variant>

#include <nlohmann/json.hpp>

#include "glint/core/ops.h"
#include "glint/protocol/codec.h"

namespace glint::server {

namespace {

/// Log rows read at a time: at most this many whole-layer effects (a 1024^2 colour layer is 16 MiB
/// of base64) are in memory at once.
constexpr std::size_t kPageRows = 8;

std::optional<Op> decodeStoredOp(const std::string& text) {
  Result<nlohmann::json> parsed = protocol::parseJson(text);
  if (!parsed) return std::nullopt;
  Result<Op> op = protocol::decodeOp(parsed.value());
  if (!op) return std::nullopt;
  return std::move(op.value());
}

std::string entryName(const LogEntry& e) {
  return "log entry " + std::to_string(e.version);
}

}  // namespace

Result<Document> loadDocument(Store& store, const std::string& id, std::uint64_t untilVersion,
                              std::uint64_t* snapshotVersion) {
  std::optional<Snapshot> snap = store.latestSnapshot(id, untilVersion);
  if (!snap) return Problem{"", "document " + id + " has no snapshot"};
  const std::uint64_t from = snap->version;
  if (snapshotVersion) *snapshotVersion = from;
  Result<nlohmann::json> parsed = protocol::parseJson(snap->document);
  snap.reset();  // its text is as large as its layers
  if (!parsed) return parsed.problems();
  Result<Document> doc = protocol::decodeDocument(parsed.value());
  parsed = nlohmann::json();
  if (!doc) return prefixed(doc.problems(), "(snapshot " + std::to_string(from) + ")");
  doc->version = from;
  std::uint64_t since = from;
  while (since < untilVersion) {
    const std::vector<LogEntry> page =
        store.log(id, since, untilVersion, kPageRows, LogColumns::Replay);
    for (const LogEntry& e : page) {
      if (e.kind == LogKind::Replace) {
        Result<nlohmann::json> j = protocol::parseJson(e.op);
        Result<Document> replaced = j ? protocol::decodeDocument(j.value()) : j.problems();
        if (!replaced) return Problem{"", entryName(e) + " unreadable"};
        doc.value() = std::move(replaced.value());
        doc->version = e.version;
        continue;
      }
      // The effect; the op only for rows from before effects were stored.
      const bool hasEffect = !e.effect.empty();
      std::optional<Op> op = decodeStoredOp(hasEffect ? e.effect : e.op);
      if (!op) return Problem{"", entryName(e) + " unreadable"};
      // An effect is data; a sketch-fit there would mean fitting on load, which never happens.
      if (hasEffect && std::holds_alternative<SketchFitOp>(*op))
        return Problem{"", entryName(e) + " unreadable: its effect is a sketch-fit"};
      if (Result<AppliedOp> a = applyOp(doc.value(), *op); !a)
        return Problem{"", entryName(e) + " no longer applies: " + a.error()};
      if (doc->version != e.version) return Problem{"", entryName(e) + " out of sequence"};
    }
    if (page.size() < kPageRows) break;
    since = page.back().version;
  }
  return doc;
}

}  // namespace glint::server
