#include "json_reader.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "glint/protocol/codec.h"

namespace glint::protocol::detail {

std::string escapePointerToken(std::string_view token) {
  std::string out;
  out.reserve(token.size());
  for (const char c : token) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

// ---- Problems -------------------------------------------------------------------------------

void Problems::add(std::string pointer, std::string message) {
  if (full()) {
    drop();
    return;
  }
  list_.push_back({std::move(pointer), std::move(message)});
}

bool Problems::full() const {
  return list_.size() >= kMaxProblems;
}

std::vector<Problem> Problems::take() {
  std::vector<Problem> out = std::move(list_);
  if (dropped_ > 0)
    out.push_back({"", "and " + std::to_string(dropped_) + " more problems, not listed"});
  list_.clear();
  dropped_ = 0;
  return out;
}

// ---- Value ----------------------------------------------------------------------------------

void Value::fail(std::string message) const {
  // Building the pointer is the only costly part of a problem; skip it when it would be dropped.
  if (problems_->full()) {
    problems_->drop();
    return;
  }
  problems_->add(pointer(), std::move(message));
}

std::string Value::pointer() const {
  std::vector<const Value*> path;
  for (const Value* v = this; v->step_ != Step::Root; v = v->parent_) path.push_back(v);
  std::string out;
  for (auto it = path.rbegin(); it != path.rend(); ++it) {
    out += '/';
    out += (*it)->step_ == Step::Member ? escapePointerToken((*it)->key_)
                                        : std::to_string((*it)->index_);
  }
  return out;
}

// ---- ObjectReader ---------------------------------------------------------------------------

ObjectReader::ObjectReader(const Value& object)
    : object_(object), isObject_(object.json().is_object()) {
  if (!isObject_) object_.fail("must be an object");
}

ObjectReader::~ObjectReader() {
  if (!isObject_ || skipRest_) return;
  const nlohmann::json& j = object_.json();
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& key = it.key();
    if (std::find(known_.begin(), known_.end(), key) == known_.end())
      object_.member(key, it.value()).fail("unknown field");
  }
}

std::optional<Value> ObjectReader::optionalMember(std::string_view key) {
  if (!isObject_) return std::nullopt;
  known_.push_back(key);
  const nlohmann::json& j = object_.json();
  const auto it = j.find(key);
  if (it == j.end()) return std::nullopt;
  return object_.member(key, *it);
}

std::optional<Value> ObjectReader::requiredMember(std::string_view key) {
  if (!isObject_) return std::nullopt;
  std::optional<Value> member = optionalMember(key);
  if (!member) {
    // The pointer names the missing member itself: that is where the client must add it.
    const nlohmann::json missing;
    object_.member(key, missing).fail("is required");
  }
  return member;
}

// ---- primitives -----------------------------------------------------------------------------

namespace {

/// The integer a JSON number holds, if it holds one in [lo, hi]. A float with an integral value
/// counts (some writers emit 3.0); a huge integer the parser could only store as a float fails.
std::optional<long long> integerIn(const nlohmann::json& j, long long lo, long long hi) {
  if (j.is_number_unsigned()) {
    const auto u = j.get<std::uint64_t>();
    if (hi < 0 || u > static_cast<std::uint64_t>(hi)) return std::nullopt;
    const auto i = static_cast<long long>(u);
    return i >= lo ? std::optional(i) : std::nullopt;
  }
  if (j.is_number_integer()) {
    const auto i = j.get<std::int64_t>();
    return i >= lo && i <= hi ? std::optional<long long>(i) : std::nullopt;
  }
  if (j.is_number_float()) {
    const double d = j.get<double>();
    // lo and hi are far below 2^53 for every field, so these comparisons are exact.
    if (!std::isfinite(d) || d != std::floor(d) || d < static_cast<double>(lo) ||
        d > static_cast<double>(hi))
      return std::nullopt;
    return static_cast<long long>(d);
  }
  return std::nullopt;
}

bool readInteger(const Value& v, long long& out, IntRange range) {
  const std::optional<long long> i = integerIn(v.json(), range.min, range.max);
  if (!i) {
    v.fail("must be an integer between " + std::to_string(range.min) + " and " +
           std::to_string(range.max));
    return false;
  }
  out = *i;
  return true;
}

template <typename V>
bool readNumbers(const Value& v, V& out) {
  constexpr auto kLength = static_cast<std::size_t>(V::length());
  if (!v.json().is_array() || v.json().size() != kLength) {
    v.fail("must be an array of " + std::to_string(kLength) + " numbers");
    return false;
  }
  bool ok = true;
  for (std::size_t i = 0; i < kLength; ++i)
    ok = read(v.element(i), out[static_cast<typename V::length_type>(i)]) && ok;
  return ok;
}

}  // namespace

bool read(const Value& v, bool& out) {
  if (!v.json().is_boolean()) {
    v.fail("must be true or false");
    return false;
  }
  out = v.json().get<bool>();
  return true;
}

bool read(const Value& v, double& out) {
  const nlohmann::json& j = v.json();
  if (!j.is_number()) {
    // null is what JSON.stringify makes of NaN and Infinity, so name the real requirement.
    v.fail(j.is_null() ? "must be a finite number" : "must be a number");
    return false;
  }
  const double d = j.get<double>();
  if (!std::isfinite(d)) {
    v.fail("must be a finite number");
    return false;
  }
  out = d;
  return true;
}

bool read(const Value& v, float& out) {
  double d = 0;
  if (!read(v, d)) return false;
  const auto f = static_cast<float>(d);
  if (!std::isfinite(f)) {
    v.fail("must be a finite number within float32 range (about 3.4e38)");
    return false;
  }
  out = f;
  return true;
}

bool read(const Value& v, std::string& out) {
  if (!v.json().is_string()) {
    v.fail("must be a string");
    return false;
  }
  out = v.json().get_ref<const std::string&>();
  return true;
}

bool read(const Value& v, int& out, IntRange range) {
  long long i = 0;
  if (!readInteger(v, i, range)) return false;
  out = static_cast<int>(i);
  return true;
}

bool read(const Value& v, std::uint64_t& out, IntRange range) {
  long long i = 0;
  if (!readInteger(v, i, range)) return false;
  out = static_cast<std::uint64_t>(i);
  return true;
}

bool read(const Value& v, Vec2& out) {
  return readNumbers(v, out);
}
bool read(const Value& v, Vec3& out) {
  return readNumbers(v, out);
}
bool read(const Value& v, glm::vec3& out) {
  return readNumbers(v, out);
}

}  // namespace glint::protocol::detail
