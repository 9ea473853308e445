#include "glint/protocol/base64.h"

#include <array>
#include <bit>

namespace glint::protocol {

namespace {

constexpr std::string_view kAlphabet =
    "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

constexpr int kInvalid = -1;
constexpr int kPad = -2;

constexpr std::array<int, 256> makeDecodeTable() {
  std::array<int, 256> table{};
  table.fill(kInvalid);
  for (std::size_t i = 0; i < kAlphabet.size(); ++i)
    table[static_cast<unsigned char>(kAlphabet[i])] = static_cast<int>(i);
  table[static_cast<unsigned char>('=')] = kPad;
  return table;
}

constexpr std::array<int, 256> kDecode = makeDecodeTable();

Problem invalid(std::string what) {
  return Problem{"", "invalid base64: " + std::move(what)};
}

std::string describeCharacter(char c, std::size_t offset) {
  const auto byte = static_cast<unsigned char>(c);
  std::string shown =
      (byte >= 0x20 && byte < 0x7f) ? std::string("'") + c + "'" : "byte " + std::to_string(byte);
  return "unexpected " + shown + " at offset " + std::to_string(offset);
}

}  // namespace

std::string encodeBase64(std::span<const std::uint8_t> bytes) {
  const std::size_t whole = bytes.size() / 3;
  std::string out(whole * 4, '\0');
  out.reserve((bytes.size() + 2) / 3 * 4);
  char* q = out.data();
  std::size_t i = 0;
  for (; i + 3 <= bytes.size(); i += 3, q += 4) {
    const std::uint32_t n = (std::uint32_t{bytes[i]} << 16) | (std::uint32_t{bytes[i + 1]} << 8) |
                            std::uint32_t{bytes[i + 2]};
    q[0] = kAlphabet[(n >> 18) & 63];
    q[1] = kAlphabet[(n >> 12) & 63];
    q[2] = kAlphabet[(n >> 6) & 63];
    q[3] = kAlphabet[n & 63];
  }
  const std::size_t rest = bytes.size() - i;
  if (rest == 1) {
    const std::uint32_t n = std::uint32_t{bytes[i]} << 16;
    out += kAlphabet[(n >> 18) & 63];
    out += kAlphabet[(n >> 12) & 63];
    out += "==";
  } else if (rest == 2) {
    const std::uint32_t n = (std::uint32_t{bytes[i]} << 16) | (std::uint32_t{bytes[i + 1]} << 8);
    out += kAlphabet[(n >> 18) & 63];
    out += kAlphabet[(n >> 12) & 63];
    out += kAlphabet[(n >> 6) & 63];
    out += '=';
  }
  return out;
}

Result<std::vector<std::uint8_t>> decodeBase64(std::string_view text) {
  if (text.size() % 4 != 0)
    return invalid("length " + std::to_string(text.size()) + " is not a multiple of 4");
  std::vector<std::uint8_t> out;
  out.reserve(text.size() / 4 * 3);
  for (std::size_t i = 0; i < text.size(); i += 4) {
    const bool last = i + 4 == text.size();
    std::array<int, 4> sextets{};
    int padding = 0;
    for (std::size_t k = 0; k < 4; ++k) {
      const int d = kDecode[static_cast<unsigned char>(text[i + k])];
      if (d == kInvalid) return invalid(describeCharacter(text[i + k], i + k));
      if (d == kPad) {
        // '=' may only fill the last one or two places of the final quad.
        if (!last || k < 2) return invalid(describeCharacter(text[i + k], i + k));
        ++padding;
      } else if (padding > 0) {
        return invalid(describeCharacter(text[i + k], i + k));
      } else {
        sextets[k] = d;
      }
    }
    const std::uint32_t n = (static_cast<std::uint32_t>(sextets[0]) << 18) |
                            (static_cast<std::uint32_t>(sextets[1]) << 12) |
                            (static_cast<std::uint32_t>(sextets[2]) << 6) |
                            static_cast<std::uint32_t>(sextets[3]);
    // Bits that no output byte uses must be zero, or two texts would decode alike.
    if ((padding == 1 && (n & 0xff) != 0) || (padding == 2 && (n & 0xffff) != 0))
      return invalid("non-zero unused bits before the padding at offset " + std::to_string(i));
    out.push_back(static_cast<std::uint8_t>(n >> 16));
    if (padding < 2) out.push_back(static_cast<std::uint8_t>(n >> 8));
    if (padding < 1) out.push_back(static_cast<std::uint8_t>(n));
  }
  return out;
}

std::string encodeFloats(std::span<const float> values) {
  if constexpr (std::endian::native == std::endian::little)
    return encodeBase64(
        {reinterpret_cast<const std::uint8_t*>(values.data()), values.size_bytes()});
  std::vector<std::uint8_t> bytes;
  bytes.reserve(values.size() * 4);
  for (const float v : values) {
    const auto bits = std::bit_cast<std::uint32_t>(v);
    // Shifts, not memcpy: the wire order is little-endian whatever the host's order is.
    for (int b = 0; b < 4; ++b) bytes.push_back(static_cast<std::uint8_t>(bits >> (8 * b)));
  }
  return encodeBase64(bytes);
}

Result<std::vector<float>> decodeFloats(std::string_view text) {
  Result<std::vector<std::uint8_t>> bytes = decodeBase64(text);
  if (!bytes) return bytes.problems();
  const std::vector<std::uint8_t>& b = bytes.value();
  if (b.size() % 4 != 0)
    return Problem{"", "holds " + std::to_string(b.size()) +
                           " bytes, which is not a whole number of float32 values"};
  std::vector<float> values(b.size() / 4);
  for (std::size_t i = 0; i < values.size(); ++i) {
    const std::uint32_t bits = std::uint32_t{b[4 * i]} | (std::uint32_t{b[4 * i + 1]} << 8) |
                               (std::uint32_t{b[4 * i + 2]} << 16) |
                               (std::uint32_t{b[4 * i + 3]} << 24);
    values[i] = std::bit_cast<float>(bits);
  }
  return values;
}

}  // namespace glint::protocol
