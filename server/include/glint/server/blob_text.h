// Large base64 strings cut out of protocol JSON text and put back, without parsing the JSON.
//
// The store keeps each row's JSON as text, but the texels inside it ("data" of a layer, "pixels"
// of a set-layer op, "texels" of a restore-tiles tile, the layers of an add-configuration's
// source) are stored once, as blobs (blob_codec.h). On the way in, cutBlobs replaces every long
// base64 string value by a reference object
//
//   "<base64 of N bytes>"   ->   {"$blob":"<64 hex digits of SHA-256 of the bytes>","bytes":N}
//
// and on the way out the reference is replaced by the canonical base64 (RFC 4648 section 4) of
// the blob's bytes, which gives back the original text byte for byte.
//
// The scan is one pass over the text that tracks only string boundaries. It relies on what
// protocol::dumpJson writes: compact JSON whose base64 strings hold no escapes (the alphabet
// A-Z a-z 0-9 + / = needs none). A string is cut when it is a value (not an object key), holds
// at least `minChars` characters, all of them base64, and is canonical base64 (it decodes, and
// encoding the bytes gives the same text); anything else stays as it is, so cutting never
// changes what the text says. A reference can only appear where the text has an object whose
// first key is "$blob": protocol JSON has none (its decoders refuse unknown keys), and a string
// that merely contains those characters has its quotes escaped, which the scan sees.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "glint/server/blob_codec.h"

namespace glint::server::blob {

/// Strings shorter than this stay in the row. 1024 base64 characters are 768 bytes: an
/// intensity tile (16 x 16 x 1 float32, 1,368 characters) is cut, a control point list is not.
inline constexpr std::size_t kMinBlobChars = 1024;

/// Canonical base64 of `bytes`.
std::string encodeBase64(std::span<const std::uint8_t> bytes);
/// Appends the canonical base64 of `bytes` to `out`.
void appendBase64(std::string& out, std::span<const std::uint8_t> bytes);
/// Decodes canonical base64 only (length a multiple of 4, padding at the end only, unused bits
/// zero); false otherwise, with `out` unspecified.
bool decodeBase64(std::string_view text, std::vector<std::uint8_t>& out);

struct CutBlob {
  Sha256 hash;
  std::vector<std::uint8_t> bytes;
};

/// `json` with each long base64 string value replaced by a reference. Each distinct blob is
/// appended to `blobs` once (one whose hash is already there is not added again).
std::string cutBlobs(std::string_view json, std::vector<CutBlob>& blobs,
                     std::size_t minChars = kMinBlobChars);

/// A reference found in text: text[begin, end) is the whole {"$blob":...} object.
struct BlobRef {
  std::size_t begin = 0;
  std::size_t end = 0;
  Sha256 hash{};
  std::uint64_t bytes = 0;
};

/// Every reference in `text`, in order (none in text that cutBlobs left alone).
std::vector<BlobRef> findBlobRefs(std::string_view text);

/// The reference object for a blob, as cutBlobs writes it.
std::string blobRefText(const Sha256& hash, std::uint64_t bytes);

}  // namespace glint::server::blob
