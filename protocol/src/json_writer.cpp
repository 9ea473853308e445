#include "json_writer.h"

#include <charconv>
#include <cmath>

namespace glint::protocol::detail {

nlohmann::json encode(float value) {
  if (!std::isfinite(value)) return static_cast<double>(value);
  char digits[32];
  const auto printed = std::to_chars(digits, digits + sizeof digits, value);
  double shortest = 0;
  std::from_chars(digits, printed.ptr, shortest);
  // Reading the float's shortest digits as a double and rounding that to float can, in rare
  // cases, round twice to a neighbour; the exact value then stands in (it always reads back).
  if (static_cast<float>(shortest) != value) shortest = static_cast<double>(value);
  return shortest;
}

nlohmann::json encode(glm::vec3 v) {
  return {encode(v.x), encode(v.y), encode(v.z)};
}

}  // namespace glint::protocol::detail
