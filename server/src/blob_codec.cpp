// SHA-256 (OpenSSL libcrypto), Zstandard and zlib behind blob_codec.h.
#include "glint/server/blob_codec.h"

#include <openssl/evp.h>
#include <zlib.h>
#include <zstd.h>

#include <cstring>
#include <memory>

namespace glint::server::blob {

namespace {

struct CCtxDeleter {
  void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
};
struct DCtxDeleter {
  void operator()(ZSTD_DCtx* c) const { ZSTD_freeDCtx(c); }
};

/// One compression and one decompression context per thread: a context costs a few hundred
/// KiB to set up, and a paint op's tiles are thousands of small blobs.
ZSTD_CCtx* compressContext() {
  thread_local std::unique_ptr<ZSTD_CCtx, CCtxDeleter> context(ZSTD_createCCtx());
  return context.get();
}
ZSTD_DCtx* decompressContext() {
  thread_local std::unique_ptr<ZSTD_DCtx, DCtxDeleter> context(ZSTD_createDCtx());
  return context.get();
}

std::vector<std::uint8_t> zstdCompress(std::span<const std::uint8_t> raw, int level) {
  std::vector<std::uint8_t> out(ZSTD_compressBound(raw.size()));
  const std::size_t n =
      ZSTD_compressCCtx(compressContext(), out.data(), out.size(), raw.data(), raw.size(), level);
  if (ZSTD_isError(n)) return {};
  out.resize(n);
  return out;
}

std::optional<std::vector<std::uint8_t>> zstdDecompress(std::span<const std::uint8_t> packed,
                                                        std::size_t rawBytes) {
  // The frame states its content size; it must be the one the store recorded.
  const unsigned long long stated = ZSTD_getFrameContentSize(packed.data(), packed.size());
  if (stated != rawBytes) return std::nullopt;
  std::vector<std::uint8_t> out(rawBytes);
  const std::size_t n = ZSTD_decompressDCtx(decompressContext(), out.data(), out.size(),
                                            packed.data(), packed.size());
  if (ZSTD_isError(n) || n != rawBytes) return std::nullopt;
  return out;
}

std::vector<std::uint8_t> zlibCompress(std::span<const std::uint8_t> raw, int level) {
  uLongf size = compressBound(static_cast<uLong>(raw.size()));
  std::vector<std::uint8_t> out(size);
  if (compress2(out.data(), &size, raw.data(), static_cast<uLong>(raw.size()), level) != Z_OK)
    return {};
  out.resize(size);
  return out;
}

std::optional<std::vector<std::uint8_t>> zlibDecompress(std::span<const std::uint8_t> packed,
                                                        std::size_t rawBytes) {
  std::vector<std::uint8_t> out(rawBytes);
  uLongf size = static_cast<uLongf>(rawBytes);
  uLong used = static_cast<uLong>(packed.size());
  // uncompress2 reports how much input it consumed: trailing garbage is corruption too.
  if (uncompress2(out.data(), &size, packed.data(), &used) != Z_OK || size != rawBytes ||
      used != packed.size())
    return std::nullopt;
  return out;
}

}  // namespace

Sha256 sha256(std::span<const std::uint8_t> bytes) {
  Sha256 out{};
  unsigned int size = 0;
  EVP_Digest(bytes.data(), bytes.size(), out.data(), &size, EVP_sha256(), nullptr);
  return out;
}

std::string toHex(const Sha256& hash) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out(64, '0');
  for (std::size_t i = 0; i < hash.size(); ++i) {
    out[2 * i] = kDigits[hash[i] >> 4];
    out[2 * i + 1] = kDigits[hash[i] & 15];
  }
  return out;
}

std::optional<Sha256> fromHex(std::string_view hex) {
  if (hex.size() != 64) return std::nullopt;
  auto digit = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return -1;
  };
  Sha256 out{};
  for (std::size_t i = 0; i < out.size(); ++i) {
    const int hi = digit(hex[2 * i]);
    const int lo = digit(hex[2 * i + 1]);
    if (hi < 0 || lo < 0) return std::nullopt;
    out[i] = static_cast<std::uint8_t>(hi << 4 | lo);
  }
  return out;
}

const char* codecName(Codec codec) {
  switch (codec) {
    case Codec::Raw:
      return "raw";
    case Codec::Zstd:
      return "zstd";
    case Codec::ZstdShuffle:
      return "shuffle+zstd";
    case Codec::Zlib:
      return "zlib";
    case Codec::ZlibShuffle:
      return "shuffle+zlib";
  }
  return "unknown";
}

// One pass over the values, reading or writing the four planes as four sequential streams (a
// pass per plane with a stride of 4 was several times slower on 12 MB layers).
std::vector<std::uint8_t> shuffle4(std::span<const std::uint8_t> bytes) {
  const std::size_t n = bytes.size() / 4;
  std::vector<std::uint8_t> out(bytes.size());
  std::uint8_t* p0 = out.data();
  std::uint8_t* p1 = p0 + n;
  std::uint8_t* p2 = p1 + n;
  std::uint8_t* p3 = p2 + n;
  const std::uint8_t* in = bytes.data();
  for (std::size_t i = 0; i < n; ++i, in += 4) {
    p0[i] = in[0];
    p1[i] = in[1];
    p2[i] = in[2];
    p3[i] = in[3];
  }
  std::memcpy(out.data() + 4 * n, bytes.data() + 4 * n, bytes.size() - 4 * n);
  return out;
}

std::vector<std::uint8_t> unshuffle4(std::span<const std::uint8_t> planes) {
  const std::size_t n = planes.size() / 4;
  std::vector<std::uint8_t> out(planes.size());
  const std::uint8_t* p0 = planes.data();
  const std::uint8_t* p1 = p0 + n;
  const std::uint8_t* p2 = p1 + n;
  const std::uint8_t* p3 = p2 + n;
  std::uint8_t* o = out.data();
  for (std::size_t i = 0; i < n; ++i, o += 4) {
    o[0] = p0[i];
    o[1] = p1[i];
    o[2] = p2[i];
    o[3] = p3[i];
  }
  std::memcpy(out.data() + 4 * n, planes.data() + 4 * n, planes.size() - 4 * n);
  return out;
}

std::vector<std::uint8_t> compress(std::span<const std::uint8_t> raw, Codec codec, int level) {
  switch (codec) {
    case Codec::Raw:
      return {raw.begin(), raw.end()};
    case Codec::Zstd:
      return zstdCompress(raw, level);
    case Codec::ZstdShuffle:
      return zstdCompress(shuffle4(raw), level);
    case Codec::Zlib:
      return zlibCompress(raw, level);
    case Codec::ZlibShuffle:
      return zlibCompress(shuffle4(raw), level);
  }
  return {};
}

std::optional<std::vector<std::uint8_t>> decompress(std::span<const std::uint8_t> packed,
                                                    Codec codec, std::size_t rawBytes) {
  std::optional<std::vector<std::uint8_t>> out;
  switch (codec) {
    case Codec::Raw:
      if (packed.size() != rawBytes) return std::nullopt;
      return std::vector<std::uint8_t>(packed.begin(), packed.end());
    case Codec::Zstd:
      return zstdDecompress(packed, rawBytes);
    case Codec::ZstdShuffle:
      out = zstdDecompress(packed, rawBytes);
      break;
    case Codec::Zlib:
      return zlibDecompress(packed, rawBytes);
    case Codec::ZlibShuffle:
      out = zlibDecompress(packed, rawBytes);
      break;
  }
  if (!out) return std::nullopt;
  return unshuffle4(*out);
}

}  // namespace glint::server::blob
