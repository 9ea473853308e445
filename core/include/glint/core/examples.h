// The paper's scenarios as documents (section 5, Figures 7 to 10) and a plain default.
//
// An example is a recipe: a base document plus the ops an artist would apply to it (sketch
// fits, gradients, brush strokes). Building it applies the ops, so the examples exercise the
// same code paths as the studio, stay small and readable as JSON (examples/*.json), and the
// smiley of Figure 9 is drawn by brush strokes generated here rather than committed as a bitmap.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "glint/core/ops.h"

namespace glint {

struct ExampleRecipe {
  std::string id;       ///< file name without ".json"
  Document base;        ///< name and description set; layers mostly constant
  std::vector<Op> ops;  ///< applied in order to the base
  bool operator==(const ExampleRecipe&) const = default;
};

/// "default", "fig7-trefoil", "fig8-dispersion", "fig9-smiley", "fig10-colours".
std::vector<std::string> exampleIds();
std::optional<ExampleRecipe> exampleRecipe(std::string_view id);

/// The default document (the "default" example, built): one configuration at normal incidence
/// shaped like a Blinn-Phong lobe (a circle with a radially falling intensity), on a sphere.
Document makeDefaultDocument();

/// Applies a recipe's ops to its base; problems point into the recipe ("/ops/3/points/0").
/// The result has version 0: an example is a fresh document.
Result<Document> buildRecipe(const ExampleRecipe& recipe);

}  // namespace glint
