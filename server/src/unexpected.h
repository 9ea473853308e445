// The last line of defence on every server thread: an exception that escaped a handler is
// logged (one line on stderr, with where it happened) and the thread goes on serving. Handlers
// answer bad input with errors and never throw for it; what lands here is a bug or an
// exhausted resource (std::bad_alloc), and the client is answered `internal`.
#pragma once

#include <string>

namespace glint::server {

/// Logs the exception being handled (call it inside a catch block). Never throws. Returns its
/// message, for the log only: clients get a fixed text, never a library's words.
std::string logUnexpected(const char* where) noexcept;

/// What a client is told when its request hit such an exception.
inline constexpr const char* kInternalErrorMessage =
    "an internal error stopped this request (it is logged on the server)";

}  // namespace glint::server
