// Basic value types shared by every part of the model.
//
// Directions and coordinates are double precision on the CPU: the reference evaluator is the
// oracle for the GPU, so it must not add error of its own. Layer texels are stored as float
// (what the GPU receives), and converted to double on lookup.
#pragma once

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace glint {

using Vec2 = glm::dvec2;
using Vec3 = glm::dvec3;
/// Linear RGB colour (never sRGB inside the model; sRGB only at output).
using Rgb = glm::dvec3;

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kTwoPi = 2.0 * kPi;

/// Most lighting configurations a highlight may hold (GPU uniform arrays are sized by it).
inline constexpr int kMaxConfigurations = 16;

// The helpers below are inline: the reference evaluator calls them several times per
// evaluation (bench/: out-of-line calls cost a third of its time).

/// True when every component is finite (neither NaN nor infinite).
inline bool isFinite(Vec2 v) {
  return std::isfinite(v.x) && std::isfinite(v.y);
}
inline bool isFinite(Vec3 v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// ---- directions -----------------------------------------------------------------------------
//
// The one rule for what a direction may be (a key, a light, a view, a normal, a tangent), applied
// alike by validation, every op, eval, render, pick and weights: three finite components, not all
// zero. Its length does not matter: any such vector names the direction v / |v|, however short
// (down to the smallest denormal, 5e-324) or long (up to the largest double, 1.8e308), because
// every normalisation divides by the largest component first, so |v|^2 never under- or overflows.
// Only the zero vector (and a non-finite one) has no direction.

/// Why `v` is not a direction ("must be finite numbers", "must not be the zero vector"), or
/// nullptr when it is one. The message follows the field's name or JSON pointer.
const char* directionProblem(Vec3 v);

/// `v` divided by its largest absolute component (so that component is +-1 and |v|^2 is in
/// [1, 3]); `v` itself when it is zero or not finite.
Vec3 scaledByLargest(Vec3 v);

Vec3 safeNormalizeSlow(Vec3 v, Vec3 fallback);

/// `v / |v|`, or `fallback` when v is zero or not finite (directionProblem(v) != nullptr). Never
/// returns NaN; vectors so short or long that |v|^2 under- or overflows are rescaled first.
inline Vec3 safeNormalize(Vec3 v, Vec3 fallback) {
  const double len2 = glm::dot(v, v);
  // NaN fails both comparisons.
  if (len2 > 1e-300 && len2 < 1e300) return v * (1.0 / std::sqrt(len2));
  return safeNormalizeSlow(v, fallback);
}

/// |v| without under- or overflow (inf only for a non-finite v).
double lengthOf(Vec3 v);

/// The angle between two directions in [0, pi], accurate for nearly equal or opposite ones
/// (atan2 of |a x b| and a.b on the unit vectors); 0 when either is not a direction.
double angleBetween(Vec3 a, Vec3 b);

/// Cubic smoothstep from 0 at `edge0` to 1 at `edge1` (clamped), as GLSL's smoothstep.
inline double smoothstep(double edge0, double edge1, double x) {
  const double t = std::clamp((x - edge0) / (edge1 - edge0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

/// Wraps an angle into [0, 2pi); non-finite angles become 0.
double wrapAngle(double theta);

/// atan2(y, x) in [0, 2pi) (0 at the origin).
inline double angleOf(double y, double x) {
  const double a = std::atan2(y, x);
  return a < 0 ? a + kTwoPi : (a >= kTwoPi ? 0.0 : a);
}

}  // namespace glint
