#include "unexpected.h"

#include <cstdio>
#include <exception>

namespace glint::server {

std::string logUnexpected(const char* where) noexcept {
  std::string what = "unknown exception";
  try {
    throw;
  } catch (const std::exception& e) {
    try {
      what = e.what();
    } catch (...) {
    }
  } catch (...) {
  }
  // stdio, not iostreams: no allocation can throw past this point, and lines stay whole.
  std::fprintf(stderr, "glint serve: unexpected error in %s: %s\n", where, what.c_str());
  std::fflush(stderr);
  return what;
}

}  // namespace glint::server
