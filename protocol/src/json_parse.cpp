// parseJson: nlohmann's strict parser, driven through SAX so that the tree it builds can refuse
// what nlohmann accepts silently. A duplicate key would otherwise keep only its last value (a
// second "radius" quietly winning), and unbounded nesting would reach code that recurses.
#include <algorithm>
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
    insert(std::move(value));
    return true;
  }

  bool open(json&& container) {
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

  std::string pointer() const {
    std::string out;
    for (std::size_t i = 1; i < stack_.size(); ++i) out += "/" + stack_[i].segment;
    return out;
  }

  json root_;
  std::vector<Frame> stack_;
  std::optional<Problem> problem_;
  std::size_t position_ = 0;
  std::string message_;
};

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

Result<nlohmann::json> parseJson(std::string_view text) {
  TreeBuilder builder;
  const bool ok = json::sax_parse(text.begin(), text.end(), &builder);
  if (ok) return std::move(builder.root());
  if (builder.problem()) return *builder.problem();
  return Problem{"", "invalid JSON at " +
                         describeError(text, builder.errorPosition(), builder.errorMessage())};
}

}  // namespace glint::protocol
