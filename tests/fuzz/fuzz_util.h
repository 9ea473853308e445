// Helpers shared by the libFuzzer targets of tests/fuzz: a check that aborts with a message (so
// libFuzzer saves the input as a crash), and the error replies the server builds from problems,
// serialised the way the server serialises them.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "glint/core/result.h"
#include "glint/protocol/codec.h"

namespace glint::fuzz {

[[noreturn]] inline void fail(const char* check, const std::string& detail) {
  std::fprintf(stderr, "\n==== fuzz check failed: %s\n%s\n", check, detail.c_str());
  std::fflush(stderr);
  std::abort();
}

/// Aborts (a libFuzzer crash) when `condition` is false; `detail` is evaluated only then.
#define GLINT_FUZZ_CHECK(condition, detail)                    \
  do {                                                         \
    if (!(condition)) ::glint::fuzz::fail(#condition, detail); \
  } while (0)

inline std::string show(const std::vector<Problem>& problems) {
  std::string out;
  for (const Problem& p : problems) out += "  " + p.toString() + "\n";
  return out.empty() ? "  (no problems)\n" : out;
}

/// The text the server sends for a JSON value, written as the server writes every reply
/// (ws_server.cpp, rest_server.cpp): protocol::dumpJson. (Until 5212bc9 the server called
/// nlohmann's dump(), which throws on invalid UTF-8; this target, written with dump(), found the
/// parse errors that quoted half a UTF-8 character: regressions/*/utf8-*.)
inline std::string serverDump(const nlohmann::json& value) {
  return protocol::dumpJson(value);
}

/// The error reply of the WebSocket server ({"type": "error" or "reject", "code", "message",
/// "pointer", "seq"?}), with every problem listed as REST's error body lists them, serialised as
/// the server serialises it. It must read back as a JSON object.
inline std::string errorReply(const std::string& type, const std::string& code,
                              const std::vector<Problem>& problems,
                              std::optional<std::int64_t> seq = std::nullopt) {
  const Problem first = problems.empty() ? Problem{"", code} : problems.front();
  nlohmann::json reply = {
      {"type", type}, {"code", code}, {"message", first.message}, {"pointer", first.pointer}};
  if (seq) reply["seq"] = *seq;
  nlohmann::json all = nlohmann::json::array();
  for (const Problem& p : problems) all.push_back({{"pointer", p.pointer}, {"message", p.message}});
  reply["problems"] = std::move(all);
  std::string text = serverDump(reply);
  Result<nlohmann::json> back = protocol::parseJson(text);
  GLINT_FUZZ_CHECK(back.ok() && back->is_object(),
                   "the error reply does not parse back:\n" + text + "\n" +
                       (back.ok() ? std::string("not an object") : back.error()));
  return text;
}

inline std::string_view asText(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

}  // namespace glint::fuzz
