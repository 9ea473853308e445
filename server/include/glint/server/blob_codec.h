// How the store keeps large byte strings (layer texels, paint tiles, imported pixels): named by
// their SHA-256 and compressed. Declarations only; OpenSSL, zstd and zlib stay in
// blob_codec.cpp.
//
// Naming: SHA-256 (FIPS 180-4) of the raw bytes, so that the same texels written by an op, its
// inverse, its effect and a snapshot are one stored blob (content addressing), and a blob's name
// proves its content when it is read back.
//
// Compression: the payloads are little-endian IEEE-754 float32 values. Neighbouring floats
// share their sign, exponent and high mantissa bits, but the low mantissa byte of an averaged or
// painted value is close to random, so a general-purpose compressor sees little repetition in
// the interleaved bytes. The byte shuffle (as in Blosc and HDF5's shuffle filter) rewrites n
// values b[0..4n) as four planes,
//   plane k = b[k], b[4 + k], b[8 + k], ..., b[4(n - 1) + k]     (k = 0..3, byte 3 = sign and
//                                                                  the exponent's high bits),
// so the exponent planes become long runs and only the low planes stay noisy. Bytes past the
// last whole float are copied after the planes. docs/storage.md has the measurements that chose
// the codec the store writes (kStoreCodec).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace glint::server::blob {

using Sha256 = std::array<std::uint8_t, 32>;

/// SHA-256 of `bytes` (OpenSSL's EVP interface).
Sha256 sha256(std::span<const std::uint8_t> bytes);
/// 64 lower-case hexadecimal digits.
std::string toHex(const Sha256& hash);
/// Inverse of toHex (lower-case only, so that each hash has one spelling); nullopt otherwise.
std::optional<Sha256> fromHex(std::string_view hex);

/// How a stored blob's bytes are packed. The numbers are stored in the database: never reuse
/// one for another meaning.
enum class Codec : int {
  Raw = 0,          ///< as they are
  Zstd = 1,         ///< Zstandard frame (RFC 8878)
  ZstdShuffle = 2,  ///< shuffle into four byte planes, then Zstandard
  Zlib = 3,         ///< zlib stream (RFC 1950)
  ZlibShuffle = 4,  ///< shuffle, then zlib
};
const char* codecName(Codec codec);

/// The codec and level the store writes new blobs with (chosen in docs/storage.md).
inline constexpr Codec kStoreCodec = Codec::ZstdShuffle;
inline constexpr int kStoreLevel = 1;

/// The byte planes of `bytes` read as float32 values (see above); same size.
std::vector<std::uint8_t> shuffle4(std::span<const std::uint8_t> bytes);
/// Inverse of shuffle4.
std::vector<std::uint8_t> unshuffle4(std::span<const std::uint8_t> planes);

/// `raw` packed with `codec` at `level` (zstd 1..19, zlib 1..9; ignored for Raw).
std::vector<std::uint8_t> compress(std::span<const std::uint8_t> raw, Codec codec, int level);
/// Inverse of compress; nullopt when the data is corrupt or does not unpack to exactly
/// `rawBytes` bytes.
std::optional<std::vector<std::uint8_t>> decompress(std::span<const std::uint8_t> packed,
                                                    Codec codec, std::size_t rawBytes);

}  // namespace glint::server::blob
