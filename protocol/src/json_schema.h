// The third direction of the protocol's toolkit (private to protocol/): JSON Schemas of the
// wire values, written by walking the same describe() functions that decode (json_reader.h) and
// encode (json_writer.h). A field that the reader requires is required here, an enum lists the
// reader's names, an IntRange is the schema's minimum and maximum, a MaxItems its maxItems, and
// every object refuses members it does not list (the reader's "unknown field"). The schemas are
// therefore as strict as the reader on everything a JSON Schema can say; what only the whole
// value can say (an index that must exist in this document, a layer's blob length, a name's
// bytes) stays with the decoder and core's validateDocument / validateOp.
//
// The dialect is OpenAPI 3.0's Schema Object (the server's /api/openapi.json is OpenAPI 3.0.3):
// no "const" and no type arrays; a one-value "enum" instead. References point into
// "#/components/schemas/".
//
// `schema(registry, value, extra...)` takes exactly the extras that `read` takes for the same
// type. Structs named by SchemaName<T> become components (referenced by "$ref"); others are
// written inline where they are used.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "json_reader.h"

namespace glint::protocol::detail {

/// The components being written: a named schema is written once, the first time it is used.
class SchemaRegistry {
 public:
  /// {"$ref": "#/components/schemas/NAME"}, writing the component with `build()` when it is new.
  template <typename Build>
  nlohmann::json ref(const std::string& name, Build&& build) {
    if (!components_.contains(name)) {
      components_[name] = nullptr;  // a placeholder, so that a recursive use ends here
      components_[name] = build();
    }
    return {{"$ref", "#/components/schemas/" + name}};
  }
  /// Adds (or replaces) a component written by hand from others (Op's oneOf, Stroke).
  void define(const std::string& name, nlohmann::json schema) {
    components_[name] = std::move(schema);
  }
  nlohmann::json take() { return std::move(components_); }

 private:
  nlohmann::json components_ = nlohmann::json::object();
};

/// The component name of a struct whose schema is shared (specialise with a kName).
template <typename T>
struct SchemaName;

template <typename T>
concept NamedSchema = requires {
  SchemaName<T>::kName;
};

// Plain types first, as in json_writer.h: the templates below resolve calls on them where they
// are defined.

inline nlohmann::json schema(SchemaRegistry&, bool) {
  return {{"type", "boolean"}};
}
inline nlohmann::json schema(SchemaRegistry&, double) {
  return {{"type", "number"}};
}
inline nlohmann::json schema(SchemaRegistry&, float) {
  return {{"type", "number"}, {"format", "float"}};
}
inline nlohmann::json schema(SchemaRegistry&, const std::string&) {
  return {{"type", "string"}};
}
inline nlohmann::json schema(SchemaRegistry&, int, IntRange range) {
  return {{"type", "integer"}, {"minimum", range.min}, {"maximum", range.max}};
}
inline nlohmann::json schema(SchemaRegistry&, std::uint64_t, IntRange range) {
  return {{"type", "integer"}, {"minimum", range.min}, {"maximum", range.max}};
}
/// `count` finite numbers: [x, y], [x, y, z], [r, g, b].
inline nlohmann::json numberTuple(int count, const char* description) {
  return {{"type", "array"},
          {"items", {{"type", "number"}}},
          {"minItems", count},
          {"maxItems", count},
          {"description", description}};
}
inline nlohmann::json schema(SchemaRegistry&, Vec2) {
  return numberTuple(2, "[x, y]");
}
inline nlohmann::json schema(SchemaRegistry&, Vec3) {
  return numberTuple(3, "[x, y, z], or [r, g, b] for a colour");
}
inline nlohmann::json schema(SchemaRegistry&, glm::vec3) {
  return numberTuple(3, "[r, g, b] (float32)");
}

template <NamedEnum E>
nlohmann::json schema(SchemaRegistry&, E) {
  nlohmann::json names = nlohmann::json::array();
  for (const auto& [value, name] : EnumNames<E>::kValues) names.push_back(std::string(name));
  nlohmann::json out = {{"type", "string"}};
  out["enum"] = std::move(names);
  return out;
}

class SchemaWriter;

/// A struct with a describe(): an object, field by field.
template <typename T, typename... Extra>
requires requires(SchemaWriter& writer, const T& value, const Extra&... extra) {
  describe(writer, value, extra...);
}
nlohmann::json schema(SchemaRegistry& registry, const T& value, const Extra&... extra);

template <typename T, typename... Extra>
nlohmann::json schema(SchemaRegistry& registry, const std::vector<T>&, MaxItems max,
                      const Extra&... extra) {
  return {{"type", "array"}, {"items", schema(registry, T{}, extra...)}, {"maxItems", max.value}};
}

template <typename T, typename... Extra>
nlohmann::json schema(SchemaRegistry& registry, const std::optional<T>&, const Extra&... extra) {
  return schema(registry, T{}, extra...);
}

/// The Io of describe() that writes an object's schema: the counterpart of ObjectReader.
class SchemaWriter {
 public:
  explicit SchemaWriter(SchemaRegistry& registry) : registry_(registry) {}

  template <typename T, typename... Extra>
  bool required(std::string_view key, const T& value, const Extra&... extra) {
    properties_[std::string(key)] = schema(registry_, value, extra...);
    required_.push_back(std::string(key));
    return true;
  }
  template <typename T, typename... Extra>
  bool optional(std::string_view key, const T& value, const Extra&... extra) {
    properties_[std::string(key)] = schema(registry_, value, extra...);
    return true;
  }
  /// An optional field the writer omits when it holds its default (ObjectReader::optionalUnless).
  template <typename T>
  bool optionalUnless(std::string_view key, const T& value, const T& /*omitted*/) {
    return optional(key, value);
  }
  /// A field the reader marks known without judging it: any value.
  void skip(std::string_view key) { properties_[std::string(key)] = nlohmann::json::object(); }

  /// Adds a member that describe() does not list (the op's "kind", the document's "v").
  void required(std::string_view key, nlohmann::json memberSchema) {
    properties_[std::string(key)] = std::move(memberSchema);
    required_.push_back(std::string(key));
  }

  nlohmann::json take() {
    nlohmann::json out = {{"type", "object"}};
    out["properties"] = std::move(properties_);
    out["additionalProperties"] = false;
    if (!required_.empty()) out["required"] = std::move(required_);
    return out;
  }

 private:
  SchemaRegistry& registry_;
  nlohmann::json properties_ = nlohmann::json::object();
  nlohmann::json required_ = nlohmann::json::array();
};

template <typename T, typename... Extra>
requires requires(SchemaWriter& writer, const T& value, const Extra&... extra) {
  describe(writer, value, extra...);
}
nlohmann::json schema(SchemaRegistry& registry, const T& value, const Extra&... extra) {
  auto build = [&] {
    SchemaWriter writer(registry);
    describe(writer, value, extra...);
    return writer.take();
  };
  if constexpr (NamedSchema<T>) {
    return registry.ref(std::string(SchemaName<T>::kName), build);
  } else {
    return build();
  }
}

}  // namespace glint::protocol::detail
