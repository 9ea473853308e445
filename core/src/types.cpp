#include "glint/core/types.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

namespace glint {

Vec3 safeNormalizeSlow(Vec3 v, Vec3 fallback) {
  if (!isFinite(v)) return fallback;
  const double m = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
  if (!(m > 0)) return fallback;
  const Vec3 w = v / m;  // the largest component is now +-1: no under- or overflow
  return w / glm::length(w);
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
