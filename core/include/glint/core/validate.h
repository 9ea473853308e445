// Semantic checks of a document (types are checked by protocol/ when decoding JSON). Every
// problem names its JSON pointer, e.g. "/highlight/configs/2/points/5/radius: must be > 0".
#pragma once

#include <vector>

#include "glint/core/document.h"
#include "glint/core/result.h"

namespace glint {

std::vector<Problem> validateDocument(const Document& doc);

}  // namespace glint
