// Document files: what `glint check`, `glint eval` and the server's seeding read.
//
// A file holds either a document (docs/protocol.md, "Document") or a recipe: a base document plus
// the ops that build it, {"v": 1, "recipe": "<id>", "document": {...}, "ops": [...]}. The
// examples in examples/ are recipes (core/examples.h says why). Loading a recipe applies its ops
// in order; a problem in op i points at "/ops/i/...".
#pragma once

#include <nlohmann/json_fwd.hpp>

#include "glint/core/examples.h"
#include "glint/core/result.h"

namespace glint::protocol {

nlohmann::json encodeRecipe(const ExampleRecipe& recipe);
Result<ExampleRecipe> decodeRecipe(const nlohmann::json& json);

/// A document from either form; recipes are built (their ops applied).
Result<Document> decodeDocumentFile(const nlohmann::json& json);

}  // namespace glint::protocol
