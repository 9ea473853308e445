// A JSON Schema checker for the tests: the keywords wireSchemas() writes (OpenAPI 3.0's Schema
// Object subset: $ref into #/components/schemas, type, properties, required,
// additionalProperties: false, items, minItems, maxItems, enum, minimum, maximum, oneOf), so
// that the protocol tests can hold every encoded value to the schemas the server publishes.
// The server's black-box tests check the same schemas with Python's jsonschema.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace glint::test {

class SchemaChecker {
 public:
  /// `components`: name -> schema, as wireSchemas() answers.
  explicit SchemaChecker(nlohmann::json components) : components_(std::move(components)) {}

  /// The problems of `value` against the component `name` ("pointer: message"); empty: valid.
  std::vector<std::string> check(const nlohmann::json& value, const std::string& name) const {
    std::vector<std::string> out;
    checkValue(value, components_.at(name), "", out);
    return out;
  }

 private:
  const nlohmann::json& resolve(const nlohmann::json& schema) const {
    const nlohmann::json* s = &schema;
    while (s->contains("$ref")) {
      const std::string ref = (*s)["$ref"];
      s = &components_.at(ref.substr(std::string("#/components/schemas/").size()));
    }
    return *s;
  }

  static bool hasType(const nlohmann::json& v, const std::string& type) {
    if (type == "object") return v.is_object();
    if (type == "array") return v.is_array();
    if (type == "string") return v.is_string();
    if (type == "boolean") return v.is_boolean();
    if (type == "number") return v.is_number();
    if (type == "integer")
      return v.is_number_integer() ||
             (v.is_number_float() && v.get<double>() == static_cast<double>(v.get<long long>()));
    return false;
  }

  void checkValue(const nlohmann::json& v, const nlohmann::json& schemaIn, const std::string& at,
                  std::vector<std::string>& out) const {
    const nlohmann::json& s = resolve(schemaIn);
    auto fail = [&](const std::string& message) { out.push_back(at + ": " + message); };
    if (s.contains("oneOf")) {
      int matches = 0;
      std::vector<std::string> why;
      for (const nlohmann::json& alternative : s["oneOf"]) {
        std::vector<std::string> problems;
        checkValue(v, alternative, at, problems);
        if (problems.empty())
          ++matches;
        else if (why.empty())
          why = problems;
      }
      if (matches != 1)
        fail("matches " + std::to_string(matches) + " of oneOf's schemas" +
             (why.empty() ? "" : " (the first says: " + why.front() + ")"));
    }
    if (s.contains("type") && !hasType(v, s["type"]))
      return fail("is not of type " + s["type"].dump());
    if (s.contains("enum") && std::find(s["enum"].begin(), s["enum"].end(), v) == s["enum"].end())
      fail("is not one of " + s["enum"].dump());
    if (v.is_number()) {
      if (s.contains("minimum") && v.get<double>() < s["minimum"].get<double>())
        fail("is below the minimum " + s["minimum"].dump());
      if (s.contains("maximum") && v.get<double>() > s["maximum"].get<double>())
        fail("is above the maximum " + s["maximum"].dump());
    }
    if (v.is_array()) {
      if (s.contains("minItems") && v.size() < s["minItems"].get<std::size_t>())
        fail("has fewer than " + s["minItems"].dump() + " items");
      if (s.contains("maxItems") && v.size() > s["maxItems"].get<std::size_t>())
        fail("has more than " + s["maxItems"].dump() + " items");
      if (s.contains("items"))
        for (std::size_t i = 0; i < v.size(); ++i)
          checkValue(v[i], s["items"], at + "/" + std::to_string(i), out);
    }
    if (v.is_object()) {
      const nlohmann::json properties = s.value("properties", nlohmann::json::object());
      for (const std::string& key : s.value("required", std::vector<std::string>{}))
        if (!v.contains(key)) fail("lacks the required \"" + key + "\"");
      for (const auto& [key, member] : v.items()) {
        if (properties.contains(key))
          checkValue(member, properties[key], at + "/" + key, out);
        else if (s.value("additionalProperties", true) == false)
          fail("has \"" + key + "\", which the schema does not list");
      }
    }
  }

  nlohmann::json components_;
};

}  // namespace glint::test
