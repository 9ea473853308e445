#include "glint/core/types.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

namespace glint {

const char* directionProblem(Vec3 v) {
  if (!isFinite(v)) return "must be finite numbers";
  if (v == Vec3(0)) return "must not be the zero vector (a direction needs a non-zero component)";
  return nullptr;
}

Vec3 scaledByLargest(Vec3 v) {
  const double m = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
  if (!(m > 0) || !std::isfinite(m)) return v;
  // Dividing by m is exact in the exponent and rounds each component once; for a denormal m the
  // quotient 1 / m would overflow, which the division avoids.
  return v / m;
}

Vec3 safeNormalizeSlow(Vec3 v, Vec3 fallback) {
  if (directionProblem(v)) return fallback;
  const Vec3 w = scaledByLargest(v);  // the largest component is now +-1: no under- or overflow
  return w / glm::length(w);
}

double lengthOf(Vec3 v) {
  if (!isFinite(v)) return INFINITY;
  const double m = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
  if (!(m > 0)) return 0;
  return m * glm::length(v / m);
}

double angleBetween(Vec3 a, Vec3 b) {
  if (directionProblem(a) || directionProblem(b)) return 0;
  const Vec3 u = safeNormalize(a, Vec3(0, 0, 1)), w = safeNormalize(b, Vec3(0, 0, 1));
  return std::atan2(glm::length(glm::cross(u, w)), glm::dot(u, w));
}

double wrapAngle(double theta) {
  if (!std::isfinite(theta)) return 0;
  double w = std::fmod(theta, kTwoPi);
  if (w < 0) w += kTwoPi;
  // fmod of a tiny negative number plus 2pi rounds to exactly 2pi.
  if (w >= kTwoPi) w = 0;
  return w;
}

}  // namespace glint
