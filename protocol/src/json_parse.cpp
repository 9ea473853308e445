// JSON text in and out. parseJson: nlohmann's strict parser, driven through SAX so that the tree it
// builds can refuse what nlohmann accepts silently. A duplicate key would otherwise keep only its
// last value (a second "radius" quietly winning), and unbounded nesting would reach code that
// recurses.
#include <algorithm>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "glint/protocol/codec.h"
#include "json_reader.h"

namespace glint::protocol {

namespace {

using nlohmann::json;

/// Builds a json tree from SAX events, tracking the JSON pointer of the container being filled.
class TreeBuilder final : public json::json_sax_t {
 public:
  explicit TreeBuilder(std::size_t maxValues) : maxValues_(maxValues) {}

  bool null() override { return put(nullptr); }
  bool boolean(bool value) override { return put(value); }
  bool number_integer(number_integer_t value) override { return put(value); }
  bool number_unsigned(number_unsigned_t value) override { return put(value); }
  bool number_float(number_float_t value, const string_t&) override { return put(value); }
  bool string(string_t& value) override { return put(std::move(value)); }
  bool binary(binary_t& value) override { return put(json::binary(std::move(value))); }

  bool start_object(std::size_t) override { return open(json::object()); }
  bool start_array(std::size_t) override { return open(json::array()); }
  bool end_object() override { return close(); }
  bool end_array() override { return close(); }

  bool key(string_t& key) override {
    Frame& frame = stack_.back();
    if (frame.container->contains(key)) {
      problem_ = Problem{pointer() + "/" + detail::escapePointerToken(key),
                         "duplicate key \"" + key + "\" (each key may appear once)"};
      return false;
    }
    frame.key = std::move(key);
    return true;
  }

  bool parse_error(std::size_t position, const std::string&,
                   const json::exception& error) override {
    position_ = position;
    message_ = error.what();
    return false;
  }

  json& root() { return root_; }
  bool overBudget() const { return overBudget_; }
  const std::optional<Problem>& problem() const { return problem_; }
  std::size_t errorPosition() const { return position_; }
  const std::string& errorMessage() const { return message_; }

 private:
  struct Frame {
    json* container;
    std::string key;      // object: the key of the member about to be put
    std::string segment;  // how the parent reaches this container, escaped
  };

  /// Adds a value where the parser is: the root, the next array element or the pending member.
  json* insert(json&& value) {
    if (stack_.empty()) {
      root_ = std::move(value);
      return &root_;
    }
    json& container = *stack_.back().container;
    if (container.is_array()) {
      container.push_back(std::move(value));
      return &container.back();
    }
    json& slot = container[stack_.back().key];
    slot = std::move(value);
    return &slot;
  }

  bool put(json&& value) {
    if (!count()) return false;
    insert(std::move(value));
    return true;
  }

  /// Counts one more value; false (with the problem) past the budget. The problem names the
  /// open array or object with the most members (the stroke, not its last point).
  bool count() {
    if (++values_ <= maxValues_) return true;
    overBudget_ = true;
    std::size_t largest = 0, depth = 0;
    for (std::size_t i = 0; i < stack_.size(); ++i)
      if (stack_[i].container->size() >= largest) {
        largest = stack_[i].container->size();
        depth = i + 1;
      }
    problem_ = Problem{pointer(depth), "more than " + std::to_string(maxValues_) +
                                           " JSON values (numbers, strings, arrays and objects); "
                                           "this is as many as one message may hold"};
    return false;
  }

  bool open(json&& container) {
    if (!count()) return false;
    std::string segment;
    if (!stack_.empty()) {
      const json& parent = *stack_.back().container;
      segment = parent.is_array() ? std::to_string(parent.size())
                                  : detail::escapePointerToken(stack_.back().key);
    }
    // Pointers into the tree stay valid: a container's own parent cannot grow until it closes.
    json* inserted = insert(std::move(container));
    stack_.push_back({inserted, {}, std::move(segment)});
    if (stack_.size() > static_cast<std::size_t>(kMaxJsonDepth)) {
      problem_ = Problem{pointer(), "nesting deeper than " + std::to_string(kMaxJsonDepth) +
                                        " arrays and objects"};
      return false;
    }
    return true;
  }

  bool close() {
    stack_.pop_back();
    return true;
  }

  /// The pointer of the container `depth` levels down (all of the open ones by default).
  std::string pointer(std::size_t depth = SIZE_MAX) const {
    std::string out;
    for (std::size_t i = 1; i < std::min(depth, stack_.size()); ++i) out += "/" + stack_[i].segment;
    return out;
  }

  std::size_t maxValues_;
  std::size_t values_ = 0;
  bool overBudget_ = false;
  json root_;
  std::vector<Frame> stack_;
  std::optional<Problem> problem_;
  std::size_t position_ = 0;
  std::string message_;
};

/// Length of the well-formed UTF-8 character at the start of `s` (RFC 3629, Table 3-7 of the
/// Unicode standard), or 0 when its first byte does not start one.
std::size_t utf8CharLength(std::string_view s) {
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(s[i]); };
  const unsigned char b0 = byte(0);
  if (b0 < 0x80) return 1;
  std::size_t length = 0;
  unsigned char low = 0x80, high = 0xBF;  // the range of the second byte
  if (b0 >= 0xC2 && b0 <= 0xDF) {
    length = 2;
  } else if (b0 >= 0xE0 && b0 <= 0xEF) {
    length = 3;
    if (b0 == 0xE0) low = 0xA0;   // no overlong forms
    if (b0 == 0xED) high = 0x9F;  // no UTF-16 surrogates
  } else if (b0 >= 0xF0 && b0 <= 0xF4) {
    length = 4;
    if (b0 == 0xF0) low = 0x90;   // no overlong forms
    if (b0 == 0xF4) high = 0x8F;  // nothing above U+10FFFF
  } else {
    return 0;
  }
  if (s.size() < length) return 0;
  if (byte(1) < low || byte(1) > high) return 0;
  for (std::size_t i = 2; i < length; ++i)
    if (byte(i) < 0x80 || byte(i) > 0xBF) return 0;
  return length;
}

/// Where the first byte that is not part of a well-formed UTF-8 character is, if any.
std::optional<std::size_t> firstInvalidUtf8(std::string_view text) {
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t n = utf8CharLength(text.substr(i));
    if (n == 0) return i;
    i += n;
  }
  return std::nullopt;
}

/// "line L, column C" of the character before `position` (nlohmann reports the position just
/// past the character that failed), both counted from 1, columns in bytes.
std::string lineAndColumn(std::string_view text, std::size_t position) {
  const std::size_t last = text.empty() ? 0 : text.size() - 1;
  const std::size_t at = std::min(position == 0 ? 0 : position - 1, last);
  const std::string_view before = text.substr(0, at);
  const auto line = 1 + std::count(before.begin(), before.end(), '\n');
  const std::size_t newline = before.rfind('\n');
  const std::size_t lineStart = newline == std::string_view::npos ? 0 : newline + 1;
  return "line " + std::to_string(line) + ", column " + std::to_string(at - lineStart + 1);
}

/// "line 1, column 4: syntax error ...": nlohmann's explanation without its exception id. Syntax
/// errors name their position themselves ("parse error at line 1, column 4: ..."); the others
/// (number overflow) do not, and get it from the byte position.
std::string describeError(std::string_view text, std::size_t position, const std::string& what) {
  std::string_view rest = what;
  if (rest.starts_with("[json.exception.")) {
    const std::size_t close = rest.find("] ");
    if (close != std::string_view::npos) rest.remove_prefix(close + 2);
  }
  constexpr std::string_view kPositioned = "parse error at ";
  if (rest.starts_with(kPositioned)) return std::string(rest.substr(kPositioned.size()));
  constexpr std::string_view kUnpositioned = "parse error: ";
  if (rest.starts_with(kUnpositioned)) rest.remove_prefix(kUnpositioned.size());
  return lineAndColumn(text, position) + ": " + std::string(rest);
}

}  // namespace

std::string toValidUtf8(std::string_view text) {
  if (!firstInvalidUtf8(text)) return std::string(text);
  std::string out;
  out.reserve(text.size() + 8);
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t n = utf8CharLength(text.substr(i));
    if (n == 0) {
      out += "\xEF\xBF\xBD";  // U+FFFD REPLACEMENT CHARACTER
      ++i;
    } else {
      out.append(text.substr(i, n));
      i += n;
    }
  }
  return out;
}

namespace {

// nlohmann's serializer looks at every byte of every string for escapes and UTF-8, about 10 ns a
// byte: the 16.8 MB of base64 of a 1024 x 1024 colour layer took some 200 ms, twice per op
// message (op and effect). A string this long made only of printable ASCII that needs no
// escape (base64 is) is copied as it is; every other value, and the containers around none, go
// through nlohmann, so the text is byte for byte what dump() writes.
constexpr std::size_t kVerbatimChars = 4096;

bool isVerbatim(const std::string& s) {
  if (s.size() < kVerbatimChars) return false;
  unsigned bad = 0;
  for (const char c : s) {
    const auto b = static_cast<unsigned char>(c);
    bad |= static_cast<unsigned>(b < 0x20 || b > 0x7e || b == '"' || b == '\\');
  }
  return bad == 0;
}

bool holdsLongString(const json& v) {
  if (v.is_string()) return v.get_ref<const std::string&>().size() >= kVerbatimChars;
  if (!v.is_structured()) return false;
  for (const json& x : v)
    if (holdsLongString(x)) return true;
  return false;
}

void dumpPlain(const json& v, std::string& out) {
  out += v.dump(-1, ' ', false, json::error_handler_t::replace);
}

void dumpInto(const json& v, std::string& out) {
  if (!holdsLongString(v)) return dumpPlain(v, out);
  if (v.is_string()) {
    const auto& s = v.get_ref<const std::string&>();
    if (!isVerbatim(s)) return dumpPlain(v, out);
    out += '"';
    out += s;
    out += '"';
    return;
  }
  const bool object = v.is_object();
  out += object ? '{' : '[';
  bool first = true;
  for (auto it = v.begin(); it != v.end(); ++it) {
    if (!first) out += ',';
    first = false;
    if (object) {
      dumpPlain(json(it.key()), out);
      out += ':';
    }
    dumpInto(*it, out);
  }
  out += object ? '}' : ']';
}

}  // namespace

std::string dumpJson(const nlohmann::json& value) {
  std::string out;
  dumpInto(value, out);
  return out;
}

Result<nlohmann::json> parseJson(std::string_view text, std::size_t maxValues,
                                 nlohmann::json* partial) {
  if (const std::optional<std::size_t> bad = firstInvalidUtf8(text)) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "0x%02X", static_cast<unsigned char>(text[*bad]));
    return Problem{"", "invalid JSON at " + lineAndColumn(text, *bad + 1) +
                           ": invalid UTF-8 (byte " + hex + "); JSON text must be UTF-8"};
  }
  TreeBuilder builder(maxValues);
  const bool ok = json::sax_parse(text.begin(), text.end(), &builder);
  if (ok) return std::move(builder.root());
  if (builder.problem()) {
    if (partial && builder.overBudget()) *partial = std::move(builder.root());
    return *builder.problem();
  }
  // nlohmann quotes the bytes it read, and may cut a character in two ("é" is c3 a9; it quotes
  // c3 alone): the message must stay UTF-8 to be sent back.
  return Problem{"", "invalid JSON at " + toValidUtf8(describeError(text, builder.errorPosition(),
                                                                    builder.errorMessage()))};
}

}  // namespace glint::protocol
