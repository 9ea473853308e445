#include "glint/server/blob_text.h"

#include <array>
#include <charconv>
#include <cstring>
#include <unordered_set>

namespace glint::server::blob {

namespace {

constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
constexpr std::uint8_t kInvalid = 0xff;
constexpr std::uint8_t kPad = 0xfe;

constexpr std::array<std::uint8_t, 256> makeDecodeTable() {
  std::array<std::uint8_t, 256> table{};
  table.fill(kInvalid);
  for (std::uint8_t i = 0; i < 64; ++i) table[static_cast<unsigned char>(kAlphabet[i])] = i;
  table['='] = kPad;
  return table;
}
constexpr std::array<std::uint8_t, 256> kDecode = makeDecodeTable();

struct HashOfSha256 {
  std::size_t operator()(const Sha256& h) const {
    std::size_t v = 0;
    std::memcpy(&v, h.data(), sizeof v);
    return v;
  }
};

constexpr std::string_view kRefOpen = R"({"$blob":")";
constexpr std::string_view kRefMiddle = R"(","bytes":)";

bool isSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r';
}

/// The index of the quote that closes the string opened at `open`, or npos. `plain` says
/// whether the string holds only base64 characters (so no escapes).
std::size_t stringEnd(std::string_view text, std::size_t open, bool& plain) {
  plain = true;
  std::size_t j = open + 1;
  const std::size_t n = text.size();
  while (j < n) {
    const char c = text[j];
    if (c == '"') return j;
    if (c == '\\') {
      plain = false;
      j += 2;
      continue;
    }
    if (kDecode[static_cast<unsigned char>(c)] == kInvalid) plain = false;
    ++j;
  }
  return std::string_view::npos;
}

/// Reads a reference object starting at text[at] (which is '{'); its end, or 0.
std::size_t readRef(std::string_view text, std::size_t at, BlobRef& ref) {
  if (text.compare(at, kRefOpen.size(), kRefOpen) != 0) return 0;
  std::size_t i = at + kRefOpen.size();
  if (i + 64 > text.size()) return 0;
  const std::optional<Sha256> hash = fromHex(text.substr(i, 64));
  if (!hash) return 0;
  i += 64;
  if (text.compare(i, kRefMiddle.size(), kRefMiddle) != 0) return 0;
  i += kRefMiddle.size();
  std::uint64_t bytes = 0;
  const auto [end, ec] = std::from_chars(text.data() + i, text.data() + text.size(), bytes);
  if (ec != std::errc() || end == text.data() + i) return 0;
  i = static_cast<std::size_t>(end - text.data());
  if (i >= text.size() || text[i] != '}') return 0;
  ref.begin = at;
  ref.end = i + 1;
  ref.hash = *hash;
  ref.bytes = bytes;
  return ref.end;
}

}  // namespace

void appendBase64(std::string& out, std::span<const std::uint8_t> bytes) {
  const std::size_t start = out.size();
  out.resize(start + (bytes.size() + 2) / 3 * 4);
  char* o = out.data() + start;
  std::size_t i = 0;
  for (; i + 3 <= bytes.size(); i += 3, o += 4) {
    const std::uint32_t n = std::uint32_t{bytes[i]} << 16 | std::uint32_t{bytes[i + 1]} << 8 |
                            std::uint32_t{bytes[i + 2]};
    o[0] = kAlphabet[n >> 18];
    o[1] = kAlphabet[(n >> 12) & 63];
    o[2] = kAlphabet[(n >> 6) & 63];
    o[3] = kAlphabet[n & 63];
  }
  const std::size_t rest = bytes.size() - i;
  if (rest == 1) {
    const std::uint32_t n = std::uint32_t{bytes[i]} << 16;
    o[0] = kAlphabet[n >> 18];
    o[1] = kAlphabet[(n >> 12) & 63];
    o[2] = o[3] = '=';
  } else if (rest == 2) {
    const std::uint32_t n = std::uint32_t{bytes[i]} << 16 | std::uint32_t{bytes[i + 1]} << 8;
    o[0] = kAlphabet[n >> 18];
    o[1] = kAlphabet[(n >> 12) & 63];
    o[2] = kAlphabet[(n >> 6) & 63];
    o[3] = '=';
  }
}

std::string encodeBase64(std::span<const std::uint8_t> bytes) {
  std::string out;
  appendBase64(out, bytes);
  return out;
}

bool decodeBase64(std::string_view text, std::vector<std::uint8_t>& out) {
  const std::size_t n = text.size();
  if (n % 4 != 0) return false;
  if (n == 0) {
    out.clear();
    return true;
  }
  const std::size_t padding = text[n - 1] != '=' ? 0 : text[n - 2] != '=' ? 1 : 2;
  out.resize(n / 4 * 3);
  std::uint8_t* o = out.data();
  const auto* t = reinterpret_cast<const unsigned char*>(text.data());
  // Every quad but the last holds four alphabet characters; '=' (kPad) fails the test too.
  for (std::size_t i = 0; i + 4 < n; i += 4, o += 3) {
    const std::uint8_t a = kDecode[t[i]], b = kDecode[t[i + 1]], c = kDecode[t[i + 2]],
                       d = kDecode[t[i + 3]];
    if ((a | b | c | d) & 0xc0) return false;
    const std::uint32_t v =
        std::uint32_t{a} << 18 | std::uint32_t{b} << 12 | std::uint32_t{c} << 6 | std::uint32_t{d};
    o[0] = static_cast<std::uint8_t>(v >> 16);
    o[1] = static_cast<std::uint8_t>(v >> 8);
    o[2] = static_cast<std::uint8_t>(v);
  }
  const std::size_t i = n - 4;
  const std::uint8_t a = kDecode[t[i]], b = kDecode[t[i + 1]];
  const std::uint8_t c = padding >= 2 ? 0 : kDecode[t[i + 2]];
  const std::uint8_t d = padding >= 1 ? 0 : kDecode[t[i + 3]];
  if ((a | b | c | d) & 0xc0) return false;
  // Canonical: the bits that the padding leaves unused are zero.
  if (padding == 2 && (b & 0x0f) != 0) return false;
  if (padding == 1 && (c & 0x03) != 0) return false;
  const std::uint32_t v =
      std::uint32_t{a} << 18 | std::uint32_t{b} << 12 | std::uint32_t{c} << 6 | std::uint32_t{d};
  o[0] = static_cast<std::uint8_t>(v >> 16);
  if (padding < 2) o[1] = static_cast<std::uint8_t>(v >> 8);
  if (padding < 1) o[2] = static_cast<std::uint8_t>(v);
  out.resize(n / 4 * 3 - padding);
  return true;
}

std::string blobRefText(const Sha256& hash, std::uint64_t bytes) {
  std::string out;
  out.reserve(kRefOpen.size() + 64 + kRefMiddle.size() + 21);
  out += kRefOpen;
  out += toHex(hash);
  out += kRefMiddle;
  out += std::to_string(bytes);
  out += '}';
  return out;
}

std::string cutBlobs(std::string_view json, std::vector<CutBlob>& blobs, std::size_t minChars) {
  std::string out;
  std::size_t copied = 0;  // json[copied, i) is still to be copied to out
  std::size_t i = 0;
  const std::size_t n = json.size();
  std::vector<std::uint8_t> bytes;
  std::unordered_set<Sha256, HashOfSha256> known;
  for (const CutBlob& b : blobs) known.insert(b.hash);
  while (i < n) {
    const void* quote = std::memchr(json.data() + i, '"', n - i);
    if (!quote) break;
    const std::size_t open =
        static_cast<std::size_t>(static_cast<const char*>(quote) - json.data());
    bool plain = false;
    const std::size_t close = stringEnd(json, open, plain);
    if (close == std::string_view::npos) break;  // not JSON: leave the rest alone
    i = close + 1;
    const std::size_t length = close - open - 1;
    if (!plain || length < minChars) continue;
    std::size_t next = i;
    while (next < n && isSpace(json[next])) ++next;
    if (next < n && json[next] == ':') continue;  // an object key
    if (!decodeBase64(json.substr(open + 1, length), bytes)) continue;
    CutBlob blob{sha256(bytes), {}};
    if (out.empty()) out.reserve(n / 8 + 256);
    out.append(json.substr(copied, open - copied));
    out += blobRefText(blob.hash, bytes.size());
    copied = i;
    if (known.insert(blob.hash).second) {
      blob.bytes = std::move(bytes);
      bytes = {};
      blobs.push_back(std::move(blob));
    }
  }
  if (copied == 0) return std::string(json);
  out.append(json.substr(copied));
  return out;
}

std::vector<BlobRef> findBlobRefs(std::string_view text) {
  std::vector<BlobRef> refs;
  const std::size_t n = text.size();
  std::size_t i = 0;
  while (i < n) {
    const char c = text[i];
    if (c == '"') {
      bool plain = false;
      const std::size_t close = stringEnd(text, i, plain);
      if (close == std::string_view::npos) break;
      i = close + 1;
    } else if (c == '{') {
      BlobRef ref;
      if (const std::size_t end = readRef(text, i, ref)) {
        refs.push_back(ref);
        i = end;
      } else {
        ++i;
      }
    } else {
      ++i;
    }
  }
  return refs;
}

}  // namespace glint::server::blob
