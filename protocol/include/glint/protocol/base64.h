// Base64 (RFC 4648 section 4: standard alphabet, '=' padding, no line breaks) and the
// "f32le-base64" encoding that carries layer texels and pixels in JSON: little-endian IEEE-754
// float32 values, concatenated, then base64. Texels travel as float because that is what the
// model stores (layer.h); a decimal array would be three times larger and slower to parse.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "glint/core/result.h"

namespace glint::protocol {

/// Base64 of `bytes`, padded with '='.
std::string encodeBase64(std::span<const std::uint8_t> bytes);

/// Decodes canonical base64: length a multiple of 4, padding only at the end, unused bits of the
/// last character zero. Anything else (whitespace, the URL-safe alphabet) is an error, so that
/// every byte string has exactly one encoding. Problems have pointer "".
Result<std::vector<std::uint8_t>> decodeBase64(std::string_view text);

/// Base64 of the values as little-endian float32.
std::string encodeFloats(std::span<const float> values);

/// Inverse of encodeFloats. Fails on bad base64 or a byte count that is not a multiple of 4;
/// does not judge the values (NaN and infinities come back as they are).
Result<std::vector<float>> decodeFloats(std::string_view text);

}  // namespace glint::protocol
