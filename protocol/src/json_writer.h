// The encoding half of the protocol's toolkit (private to protocol/): the mirror of
// json_reader.h. `encode(value, extra...)` takes exactly the extras that `read` takes for the
// same type (ignoring those that only constrain decoding), and ObjectWriter offers the
// required/optional calls of ObjectReader, so one describe() per struct drives both directions.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "json_reader.h"

namespace glint::protocol::detail {

// Declaration order matters here: calls on plain types (double, Vec3, ...) are resolved where the
// templates below are defined, not where they are used, so the plain overloads come first.

inline nlohmann::json encode(bool value) {
  return value;
}
/// Doubles print with the shortest digits that read back to the same double (nlohmann's
/// Grisu2), so values round-trip exactly through text. Non-finite values print as null.
inline nlohmann::json encode(double value) {
  return value;
}
/// The shortest decimal that reads back (as double, then float) to the same float, so that
/// 0.18f is written 0.18 rather than 0.18000000715255737.
nlohmann::json encode(float value);
inline nlohmann::json encode(const std::string& value) {
  return value;
}
inline nlohmann::json encode(int value, IntRange) {
  return value;
}
inline nlohmann::json encode(std::uint64_t value, IntRange) {
  return value;
}
inline nlohmann::json encode(Vec2 v) {
  return {v.x, v.y};
}
inline nlohmann::json encode(Vec3 v) {
  return {v.x, v.y, v.z};
}
nlohmann::json encode(glm::vec3 v);

template <NamedEnum E>
nlohmann::json encode(E value) {
  return std::string(enumName(value));
}

class ObjectWriter;

/// A struct with a describe(): an object, field by field.
template <typename T, typename... Extra>
requires requires(ObjectWriter& writer, const T& source, const Extra&... extra) {
  describe(writer, source, extra...);
}
nlohmann::json encode(const T& value, const Extra&... extra);

template <typename T, typename... Extra>
nlohmann::json encode(const std::vector<T>& values, MaxItems, const Extra&... extra) {
  nlohmann::json out = nlohmann::json::array();
  out.get_ref<nlohmann::json::array_t&>().reserve(values.size());
  for (const T& v : values) out.push_back(encode(v, extra...));
  return out;
}

template <typename T>
inline constexpr bool kIsOptional = false;
template <typename T>
inline constexpr bool kIsOptional<std::optional<T>> = true;

/// Writes the fields of one JSON object; the counterpart of ObjectReader. Every call reports
/// success, so the checks a describe() derives from earlier fields all pass when encoding.
class ObjectWriter {
 public:
  template <typename T, typename... Extra>
  bool required(std::string_view key, const T& value, const Extra&... extra) {
    json_[key] = encode(value, extra...);
    return true;
  }

  /// Always written, except an empty std::optional, which is omitted.
  template <typename T, typename... Extra>
  bool optional(std::string_view key, const T& value, const Extra&... extra) {
    if constexpr (kIsOptional<T>) {
      if (value) json_[key] = encode(*value, extra...);
    } else {
      json_[key] = encode(value, extra...);
    }
    return true;
  }

  /// Written unless it equals `omitted` (ObjectReader::optionalUnless).
  template <typename T>
  bool optionalUnless(std::string_view key, const T& value, const T& omitted) {
    if (!(value == omitted)) json_[key] = encode(value);
    return true;
  }

  void skip(std::string_view) {}

  nlohmann::json take() { return std::move(json_); }

 private:
  nlohmann::json json_ = nlohmann::json::object();
};

template <typename T, typename... Extra>
requires requires(ObjectWriter& writer, const T& source, const Extra&... extra) {
  describe(writer, source, extra...);
}
nlohmann::json encode(const T& value, const Extra&... extra) {
  ObjectWriter writer;
  describe(writer, value, extra...);
  return writer.take();
}

}  // namespace glint::protocol::detail
