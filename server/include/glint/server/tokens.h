// Capability tokens and author keys: random, compared in constant time, never logged.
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

/// The public id of a secret (an author key, a capability token): "a-" and the first 16 hex
/// digits (64 bits) of its SHA-256. Anyone who holds the secret can show the id; nobody can go
/// from the id back to the secret, so ids are safe to broadcast and to store in the log.
/// `prefix` names the kind: "a-" for author keys, "t-" for REST writes under a token.
std::string publicIdOf(std::string_view secret, std::string_view prefix = "a-");

}  // namespace glint::server
