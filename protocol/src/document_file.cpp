#include "glint/protocol/document_file.h"

#include <nlohmann/json.hpp>

#include "glint/protocol/codec.h"
#include "json_reader.h"

namespace glint::protocol {

nlohmann::json encodeRecipe(const ExampleRecipe& recipe) {
  nlohmann::json ops = nlohmann::json::array();
  for (const Op& op : recipe.ops) ops.push_back(encodeOp(op));
  return {{"v", kProtocolVersion},
          {"recipe", recipe.id},
          {"document", encodeDocument(recipe.base)},
          {"ops", std::move(ops)}};
}

Result<ExampleRecipe> decodeRecipe(const nlohmann::json& json) {
  std::vector<Problem> problems;
  if (!json.is_object()) return Problem{"", "must be an object"};
  for (const auto& [key, value] : json.items()) {
    if (key != "v" && key != "recipe" && key != "document" && key != "ops")
      problems.push_back({"/" + detail::escapePointerToken(key), "unknown field"});
  }
  if (!json.contains("v")) {
    problems.push_back(
        {"/v", "is required (the protocol version, " + std::to_string(kProtocolVersion) + ")"});
  } else if (json["v"] != kProtocolVersion) {
    return Problem{"/v", "unsupported protocol version " + json["v"].dump() +
                             "; this server speaks " + std::to_string(kProtocolVersion)};
  }
  ExampleRecipe recipe;
  if (!json.contains("recipe") || !json["recipe"].is_string())
    problems.push_back({"/recipe", "is required (a string: the recipe's id)"});
  else
    recipe.id = json["recipe"].get<std::string>();
  if (!json.contains("document")) {
    problems.push_back({"/document", "is required"});
  } else {
    auto base = decodeDocument(json["document"]);
    if (base)
      recipe.base = std::move(base.value());
    else
      for (const Problem& p : prefixed(base.problems(), "/document")) problems.push_back(p);
  }
  if (!json.contains("ops") || !json["ops"].is_array()) {
    problems.push_back({"/ops", "is required (an array of ops)"});
  } else {
    for (std::size_t i = 0; i < json["ops"].size(); ++i) {
      auto op = decodeOp(json["ops"][i]);
      if (op)
        recipe.ops.push_back(std::move(op.value()));
      else
        for (const Problem& p : prefixed(op.problems(), "/ops/" + std::to_string(i)))
          problems.push_back(p);
    }
  }
  if (!problems.empty()) return problems;
  return recipe;
}

Result<Document> decodeDocumentFile(const nlohmann::json& json) {
  if (json.is_object() && json.contains("recipe")) {
    auto recipe = decodeRecipe(json);
    if (!recipe) return recipe.problems();
    return buildRecipe(recipe.value());
  }
  return decodeDocument(json);
}

}  // namespace glint::protocol
