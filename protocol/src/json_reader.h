// The decoding half of the protocol's toolkit (private to protocol/).
//
// Decoding walks the JSON with a Value: a cursor that knows where it is (its JSON pointer, built
// only when a problem is reported, so a million-point stroke costs no strings) and where
// problems go. Reading a field never stops the decode: a bad value leaves its target at its
// default, reports one problem and returns false, and the walk goes on, so one response lists
// everything that is wrong.
//
// The whole vocabulary is one overload set, `read(value, target, extra...)`:
//   read(v, double&)                   finite number
//   read(v, int&, IntRange{lo, hi})    integer in [lo, hi] (3.0 counts; 3.5 and 1e30 do not)
//   read(v, std::vector<T>&, MaxItems{n}, extra...)   array of at most n, each read with extra
//   read(v, Enum&)                     one of the names in EnumNames<Enum>
//   read(v, Struct&, extra...)         an object, field by field through describe() (below)
// Extras are the facts the JSON type alone does not fix (ranges, limits, a layer's size).
//
// Structs are read by ObjectReader, which marks every field it is asked for and reports the
// rest as unknown when it goes out of scope. A struct's fields are listed once, in a function
//   template <class Io> void describe(Io& io, Like<T> auto& value)
// that calls io.required(name, member, extra...) and io.optional(...); the same function encodes
// when Io is ObjectWriter (json_writer.h), so the reader and writer cannot disagree on a name.
#pragma once

#include <array>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "glint/core/result.h"
#include "glint/core/types.h"

namespace glint::protocol::detail {

/// `T` is `U` or `const U`: lets one describe() serve decoding (U&) and encoding (const U&).
template <typename T, typename U>
concept Like = std::same_as<std::remove_const_t<T>, U>;

/// One reference token of a JSON pointer, escaped as RFC 6901 says ('~' -> "~0", '/' -> "~1").
std::string escapePointerToken(std::string_view token);

/// The problems of one decode. Keeps the first kMaxProblems and counts the rest, so that a
/// stroke of a million bad points yields a readable answer and costs no more than a good one.
class Problems {
 public:
  void add(std::string pointer, std::string message);
  /// Counts a problem without keeping it (once full).
  void drop() { ++dropped_; }
  /// True when further problems would only be counted.
  bool full() const;
  /// Problems reported so far, including those only counted.
  std::size_t count() const { return list_.size() + dropped_; }
  bool empty() const { return count() == 0; }
  /// The problems, ending with a note on how many were left out (if any).
  std::vector<Problem> take();

 private:
  std::vector<Problem> list_;
  std::size_t dropped_ = 0;
};

/// A cursor on a JSON value during a decode. Children refer to their parent, so Values live on
/// the stack of the walk and must not outlive the Value they came from.
class Value {
 public:
  /// The root of a decode; its pointer is "".
  Value(const nlohmann::json& json, Problems& problems) : json_(&json), problems_(&problems) {}

  const nlohmann::json& json() const { return *json_; }
  Problems& problems() const { return *problems_; }

  /// Reports a problem at this value.
  void fail(std::string message) const;
  /// This value's RFC 6901 JSON pointer.
  std::string pointer() const;

  /// The member `key` (whose value is `json`) of this object.
  Value member(std::string_view key, const nlohmann::json& json) const {
    return Value(&json, problems_, this, Step::Member, key, 0);
  }
  /// Element `index` of this array.
  Value element(std::size_t index) const {
    return Value(&(*json_)[index], problems_, this, Step::Element, {}, index);
  }

 private:
  enum class Step { Root, Member, Element };
  Value(const nlohmann::json* json, Problems* problems, const Value* parent, Step step,
        std::string_view key, std::size_t index)
      : json_(json), problems_(problems), parent_(parent), step_(step), key_(key), index_(index) {}

  const nlohmann::json* json_;
  Problems* problems_;
  const Value* parent_ = nullptr;
  Step step_ = Step::Root;
  std::string_view key_;   // Member: the key (a literal, or a key stored in the parent's JSON)
  std::size_t index_ = 0;  // Element: the index
};

// ---- extras ---------------------------------------------------------------------------------

/// Inclusive range of an integer field.
struct IntRange {
  long long min = 0;
  long long max = 0;
};

/// Most elements an array field may hold (checked before any element is read).
struct MaxItems {
  std::size_t value = 0;
};

/// Wire names of an enum: specialise with
///   static constexpr std::array<std::pair<E, std::string_view>, N> kValues{...};
template <typename E>
struct EnumNames;

template <typename E>
concept NamedEnum = std::is_enum_v<E> && requires {
  EnumNames<E>::kValues;
};

template <NamedEnum E>
std::string_view enumName(E value) {
  for (const auto& [v, name] : EnumNames<E>::kValues)
    if (v == value) return name;
  return "?";  // unreachable for values of the enum; named so that encoding never fails
}

/// "a, b, c": the names an enum field accepts, for its error message.
template <NamedEnum E>
std::string enumNameList() {
  std::string out;
  for (const auto& [v, name] : EnumNames<E>::kValues) {
    if (!out.empty()) out += ", ";
    out += name;
  }
  return out;
}

// ---- the read() overload set ----------------------------------------------------------------

bool read(const Value& v, bool& out);
bool read(const Value& v, double& out);
/// A finite number that also fits a float32 (layer texels are float).
bool read(const Value& v, float& out);
bool read(const Value& v, std::string& out);
bool read(const Value& v, int& out, IntRange range);
bool read(const Value& v, std::uint64_t& out, IntRange range);
/// [x, y] and [x, y, z] of finite numbers (Vec3 is also Rgb: [r, g, b]).
bool read(const Value& v, Vec2& out);
bool read(const Value& v, Vec3& out);
/// [r, g, b] of float32 (a colour texel).
bool read(const Value& v, glm::vec3& out);

template <NamedEnum E>
bool read(const Value& v, E& out) {
  if (v.json().is_string()) {
    const auto& text = v.json().template get_ref<const std::string&>();
    for (const auto& [value, name] : EnumNames<E>::kValues) {
      if (name == text) {
        out = value;
        return true;
      }
    }
  }
  v.fail("must be one of: " + enumNameList<E>());
  return false;
}

/// A present optional field: holds a value, which must read.
template <typename T, typename... Extra>
bool read(const Value& v, std::optional<T>& out, const Extra&... extra) {
  return read(v, out.emplace(), extra...);
}

class ObjectReader;

/// A struct with a describe() for ObjectReader: read as an object, field by field.
template <typename T, typename... Extra>
requires requires(ObjectReader& reader, T& target, const Extra&... extra) {
  describe(reader, target, extra...);
}
bool read(const Value& v, T& out, const Extra&... extra);

template <typename T, typename... Extra>
bool read(const Value& v, std::vector<T>& out, MaxItems max, const Extra&... extra) {
  const nlohmann::json& j = v.json();
  if (!j.is_array()) {
    v.fail("must be an array");
    return false;
  }
  if (j.size() > max.value) {
    v.fail("must hold at most " + std::to_string(max.value) + " items, not " +
           std::to_string(j.size()));
    return false;
  }
  out.clear();
  out.resize(j.size());
  bool ok = true;
  for (std::size_t i = 0; i < out.size(); ++i) ok = read(v.element(i), out[i], extra...) && ok;
  return ok;
}

// ---- objects --------------------------------------------------------------------------------

/// Reads the fields of one JSON object. Every field asked for (present or not) becomes known;
/// when the reader goes out of scope, each member of the object that is not known is reported
/// as "unknown field", so a misspelt field name is never silently dropped.
class ObjectReader {
 public:
  /// Reports "must be an object" when the value is not one; every read then does nothing.
  explicit ObjectReader(const Value& object);
  ~ObjectReader();
  ObjectReader(const ObjectReader&) = delete;
  ObjectReader& operator=(const ObjectReader&) = delete;

  bool isObject() const { return isObject_; }
  const Value& value() const { return object_; }

  /// The member, or nullopt when it is absent; a missing required member reports "is required".
  std::optional<Value> requiredMember(std::string_view key);
  std::optional<Value> optionalMember(std::string_view key);

  /// Reads a required field into `out`; false when it is missing or bad.
  template <typename T, typename... Extra>
  bool required(std::string_view key, T& out, const Extra&... extra) {
    const std::optional<Value> member = requiredMember(key);
    return member && read(*member, out, extra...);
  }

  /// Reads an optional field into `out` when present (else `out` keeps its default, or stays
  /// empty if it is a std::optional); false only when present and bad. JSON null is a value, not
  /// an absence: JavaScript writes NaN and Infinity as null, and those must not pass unseen.
  template <typename T, typename... Extra>
  bool optional(std::string_view key, T& out, const Extra&... extra) {
    const std::optional<Value> member = optionalMember(key);
    return !member || read(*member, out, extra...);
  }

  /// An optional field that the writer leaves out when it holds `omitted` (a field added to a
  /// struct later, so that values which do not use it encode as they did before it existed).
  /// Read exactly as optional().
  template <typename T>
  bool optionalUnless(std::string_view key, T& out, const T& /*omitted*/) {
    return optional(key, out);
  }

  /// Marks a field known without judging it (it is meaningless given another field's value).
  void skip(std::string_view key) { optionalMember(key); }
  /// Marks every field known: used when the object's schema is unknown (an unknown op kind), so
  /// that its fields are not each reported on top of the one real problem.
  void skipRest() { skipRest_ = true; }

 private:
  const Value& object_;
  bool isObject_;
  bool skipRest_ = false;
  std::vector<std::string_view> known_;
};

template <typename T, typename... Extra>
requires requires(ObjectReader& reader, T& target, const Extra&... extra) {
  describe(reader, target, extra...);
}
bool read(const Value& v, T& out, const Extra&... extra) {
  const std::size_t before = v.problems().count();
  {
    ObjectReader object(v);
    if (object.isObject()) describe(object, out, extra...);
  }  // unknown fields are reported here, and count against the struct
  return v.problems().count() == before;
}

}  // namespace glint::protocol::detail
