#include "glint/protocol/base64.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include <gtest/gtest.h>

namespace glint::protocol {
namespace {

std::vector<std::uint8_t> bytesOf(std::string_view s) {
  return {s.begin(), s.end()};
}

std::string decodedText(std::string_view base64) {
  Result<std::vector<std::uint8_t>> bytes = decodeBase64(base64);
  EXPECT_TRUE(bytes.ok()) << base64 << ": " << bytes.error();
  return bytes ? std::string(bytes->begin(), bytes->end()) : std::string();
}

std::string errorOf(std::string_view base64) {
  Result<std::vector<std::uint8_t>> bytes = decodeBase64(base64);
  EXPECT_FALSE(bytes.ok()) << base64 << " decoded";
  return bytes ? std::string() : bytes.error();
}

TEST(Base64, Rfc4648TestVectors) {
  const std::pair<std::string_view, std::string_view> vectors[] = {{"", ""},
                                                                   {"f", "Zg=="},
                                                                   {"fo", "Zm8="},
                                                                   {"foo", "Zm9v"},
                                                                   {"foob", "Zm9vYg=="},
                                                                   {"fooba", "Zm9vYmE="},
                                                                   {"foobar", "Zm9vYmFy"}};
  for (const auto& [plain, encoded] : vectors) {
    EXPECT_EQ(encodeBase64(bytesOf(plain)), encoded);
    EXPECT_EQ(decodedText(encoded), plain);
  }
}

TEST(Base64, EveryByteValueAndLengthRoundTrips) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> byte(0, 255);
  for (std::size_t length = 0; length < 70; ++length) {
    std::vector<std::uint8_t> bytes(length);
    for (auto& b : bytes) b = static_cast<std::uint8_t>(byte(rng));
    const std::string text = encodeBase64(bytes);
    EXPECT_EQ(text.size(), (length + 2) / 3 * 4);
    Result<std::vector<std::uint8_t>> back = decodeBase64(text);
    ASSERT_TRUE(back.ok()) << back.error();
    EXPECT_EQ(back.value(), bytes);
  }
  std::vector<std::uint8_t> all(256);
  for (int i = 0; i < 256; ++i) all[i] = static_cast<std::uint8_t>(i);
  EXPECT_EQ(decodeBase64(encodeBase64(all)).value(), all);
}

TEST(Base64, RejectsMalformedText) {
  EXPECT_EQ(errorOf("Zm9"), "invalid base64: length 3 is not a multiple of 4");
  EXPECT_EQ(errorOf("Zm9v!A=="), "invalid base64: unexpected '!' at offset 4");
  EXPECT_EQ(errorOf("Zm 9"), "invalid base64: unexpected ' ' at offset 2");
  EXPECT_EQ(errorOf("Zm9\n"), "invalid base64: unexpected byte 10 at offset 3");
  EXPECT_EQ(errorOf("Zg==Zm9v"), "invalid base64: unexpected '=' at offset 2");  // mid padding
  EXPECT_EQ(errorOf("Z==="), "invalid base64: unexpected '=' at offset 1");
  EXPECT_EQ(errorOf("===="), "invalid base64: unexpected '=' at offset 0");
  EXPECT_EQ(errorOf("Zm=v"), "invalid base64: unexpected 'v' at offset 3");
  EXPECT_EQ(errorOf("Zm-_"), "invalid base64: unexpected '-' at offset 2");  // URL-safe alphabet
  // "Zh==" would decode to "f" too, but its unused low bits are not zero.
  EXPECT_EQ(errorOf("Zh=="), "invalid base64: non-zero unused bits before the padding at offset 0");
  EXPECT_EQ(errorOf("Zm9="), "invalid base64: non-zero unused bits before the padding at offset 0");
}

TEST(Base64, FloatsAreLittleEndianFloat32) {
  // 1.0f is 0x3f800000: bytes 00 00 80 3f.
  const float one[] = {1.0f};
  EXPECT_EQ(encodeFloats(one), "AACAPw==");
  EXPECT_EQ(decodeFloats("AACAPw==").value(), std::vector<float>{1.0f});
  // -2.5f is 0xc0200000.
  const float values[] = {1.0f, -2.5f};
  EXPECT_EQ(encodeFloats(values), "AACAPwAAIMA=");
}

TEST(Base64, FloatsRoundTripBitForBit) {
  std::mt19937 rng(11);
  std::vector<float> values;
  for (int i = 0; i < 1000; ++i) {
    const auto bits = static_cast<std::uint32_t>(rng());
    values.push_back(std::bit_cast<float>(bits));  // NaN payloads and infinities included
  }
  values.push_back(-0.0f);
  values.push_back(std::numeric_limits<float>::denorm_min());
  Result<std::vector<float>> back = decodeFloats(encodeFloats(values));
  ASSERT_TRUE(back.ok());
  ASSERT_EQ(back->size(), values.size());
  EXPECT_EQ(std::memcmp(back->data(), values.data(), values.size() * sizeof(float)), 0);
}

TEST(Base64, FloatsNeedWholeValues) {
  Result<std::vector<float>> r = decodeFloats("AAAA");  // 3 bytes
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error(), "holds 3 bytes, which is not a whole number of float32 values");
  EXPECT_EQ(decodeFloats("").value(), std::vector<float>{});
}

}  // namespace
}  // namespace glint::protocol
