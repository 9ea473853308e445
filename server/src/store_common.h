// What both store engines share (store.h): the blobs' way in and out of the protocol JSON
// texts, which is the same whatever holds the rows. A write cuts the blobs out of its texts
// (BlobBatch), asks the engine which of them it lacks and packs only those; a read collects the
// references of the texts it read (Expander), has the engine supply the packed blobs they name,
// unpacks and checks each against its hash, and splices the base64 back.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "glint/server/blob_codec.h"
#include "glint/server/blob_text.h"
#include "glint/server/store.h"

namespace glint::server::store_detail {

std::int64_t nowMs();
/// A version or count as SQL's signed 64-bit integer.
std::int64_t clamped(std::uint64_t v);
std::optional<LogKind> logKindFromName(const std::string& name);
/// A webhook's events as one column: "version-named,comment-resolved" (event names hold no
/// comma), and back.
std::string joinWebhookEvents(const std::vector<std::string>& events);
std::vector<std::string> splitWebhookEvents(const std::string& column);
/// What a write whose fence no longer holds the lease answers (pointer kFencedPointer).
Problem fencedProblem(const std::string& id, const Fence& fence);

inline std::span<const std::uint8_t> hashBytes(const blob::Sha256& hash) {
  return {hash.data(), hash.size()};
}

/// A hash read back from a row; nullopt when it is not 32 bytes.
std::optional<blob::Sha256> sha256From(std::span<const std::uint8_t> bytes);

/// The SELECT of a log read, the same in both engines' SQL: version, author, author name, client
/// seq, kind, footprint, time, op, inverse, effect, the payloads not asked for ''; `where` (with
/// the engine's placeholders) follows the FROM.
std::string logSelectSql(LogColumns columns, const char* where);

/// A blob as the blobs table holds it.
struct PackedBlob {
  blob::Codec codec = blob::Codec::Raw;
  std::uint64_t rawBytes = 0;
  std::vector<std::uint8_t> data;
};

/// Compressed with the store's codec, or kept raw when compression does not pay.
PackedBlob pack(std::span<const std::uint8_t> raw);

/// The blobs of the texts of one write, each with its packed form once computed.
struct BlobBatch {
  std::vector<blob::CutBlob> blobs;
  std::vector<std::optional<PackedBlob>> packed;  ///< parallel to blobs

  /// `text` with its blobs cut out into this batch.
  std::string cut(const std::string& text) { return blob::cutBlobs(text, blobs); }
  /// Packs the blobs for which `missing` is true (no lock needed); the others stay unpacked.
  void packWhere(const std::vector<bool>& missing);
};

/// Collects the references of the texts of one read, takes the packed blobs they name and puts
/// the base64 back.
class Expander {
 public:
  /// Notes the blobs `text` refers to.
  void collect(const std::string& text);
  bool empty() const { return wanted_.empty(); }
  /// The hashes noted, each once.
  std::vector<blob::Sha256> wanted() const;
  /// The packed blob of `hash`, as the engine read it.
  void supply(const blob::Sha256& hash, PackedBlob packed);
  /// Unpacks and checks every supplied blob (no lock needed).
  void unpack();
  /// `text` with each reference replaced by its base64 string. A reference whose blob is
  /// missing or corrupt stays, so that decoding the text fails and names the row.
  std::string expand(std::string text) const;

 private:
  struct Entry {
    std::optional<PackedBlob> packed;
    std::string base64;
    bool ok = false;
  };
  const Entry* find(const blob::BlobRef& ref) const;
  std::map<blob::Sha256, Entry> wanted_;
};

/// The store's half of opening: one engine each.
Result<std::unique_ptr<Store>> openSqliteStore(const std::string& dataDir, StoreOptions options);
Result<std::unique_ptr<Store>> openPostgresStore(const std::string& url, StoreOptions options);

}  // namespace glint::server::store_detail
