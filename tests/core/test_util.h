// Helpers shared by the core tests: seeded random directions and documents.
#pragma once

#include <cmath>
#include <random>

#include <glm/geometric.hpp>

#include "glint/core/document.h"

namespace glint::test {

inline Vec3 randomDirection(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  for (;;) {
    Vec3 v(n(rng), n(rng), n(rng));
    if (glm::length(v) > 1e-6) return glm::normalize(v);
  }
}

inline Vec3 randomUpperDirection(std::mt19937& rng) {
  Vec3 v = randomDirection(rng);
  v.z = std::abs(v.z);
  return v;
}

inline bool finite(Rgb c) {
  return std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z);
}

inline double maxAbs(Rgb a) {
  return std::max({std::abs(a.x), std::abs(a.y), std::abs(a.z)});
}

}  // namespace glint::test
