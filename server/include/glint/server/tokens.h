// Capability tokens: random, compared in constant time, never logged.
#pragma once

#include <string>
#include <string_view>

namespace glint::server {

/// 24 bytes from the kernel's CSPRNG (getrandom), base64url without padding: 32 characters.
std::string randomToken();
/// A short random id for documents and the like: 12 base32 characters (60 bits).
std::string randomId();
/// Equal contents, in time that depends only on the lengths (not on where they differ).
bool constantTimeEqual(std::string_view a, std::string_view b);

}  // namespace glint::server
