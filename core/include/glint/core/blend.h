// Blending lighting configurations (paper section 2, "Overview"; docs/model.md "Blending
// configurations").
//
// Each configuration has a key-direction K_k in the local frame (T, B, N). For a light direction
// l in that frame, weights w_k(l) >= 0 with sum w_k = 1, continuous in l and w_k(K_k) = 1.
//
//   One key:             w = 1.
//   The canonical keys   T, B, N (in any order): w = (l.T^2, l.B^2, l.N^2) for unit l: smooth,
//                        symmetric (-T counts as T), exact at each key.
//   Any other set:       barycentric coordinates on a Delaunay triangulation of the keys in the
//                        stereographic projection from -N, p = (l.x, l.y) / (1 + l.z). The map is
//                        conformal and sends circles to circles, so the planar Delaunay
//                        triangulation is the spherical Delaunay triangulation of the keys; unlike
//                        the gnomonic map it keeps keys on the horizon (such as T and B) finite.
//                        Lights outside the keys' hull fall to its nearest point (Euclidean
//                        projection onto a convex polygon is continuous), keys on one arc
//                        interpolate along it. Lights below the horizon (l.z < 0) use their
//                        projection onto the horizon; straight down (-N) uses N.
//
// Near-coincident keys. Validation keeps keys kMinKeySeparation apart; barycentric weights on a
// triangle with an edge that short would swing from one key to the other over a few 1e-5 rad of
// light, which float32 (the shaders) cannot follow. So keys closer than kKeyMergeAngle (single
// linkage: a chain of such keys is one group) blend as one key at their group's normalised mean
// direction, and the group's weight is shared equally among its keys. The weights stay continuous
// in the light, vary no faster than the distance between groups allows, and equal 1 at a key for
// every key that has no neighbour within kKeyMergeAngle (1 / size of its group otherwise).
//
// Why not spherical barycentric coordinates on geodesic triangles: normalised cone coefficients on
// geodesic triangles cannot tell inside from outside consistently once keys sit on the horizon
// (the canonical T and B do), and mixing straight-edge point location with curved edges breaks
// continuity. The stereographic form keeps every promise above; docs/model.md says so too.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "glint/core/types.h"

namespace glint {

/// Validation's minimum angle between two keys (radians; validate.h). A little under the
/// `1 - cos < 1e-9` rule it replaces (4.47e-5 rad), so that every document that validated still
/// does.
inline constexpr double kMinKeySeparation = 4e-5;
/// Keys closer than this angle (radians, about 0.057 degrees) blend as one (see above): at this
/// separation a float32 light direction (error ~1e-7 rad) moves a weight by ~1e-4.
inline constexpr double kKeyMergeAngle = 1e-3;

/// Blend weights, one per configuration, in document order.
struct BlendWeights {
  std::array<double, kMaxConfigurations> values{};
  int count = 0;

  double operator[](int k) const { return values[k]; }
  std::span<const double> span() const { return {values.data(), static_cast<std::size_t>(count)}; }
  /// Index of the largest weight (the first one on ties); -1 when empty.
  int dominant() const;
};

enum class BlendMode {
  Single,       ///< one configuration
  Canonical,    ///< keys T, B, N: squared direction cosines
  Arc,          ///< keys on one great circle: interpolation along it
  Triangulated  ///< stereographic Delaunay barycentric
};

/// Precomputes the blend for a set of keys (the triangulation), then answers weights quickly.
class KeyBlender {
 public:
  KeyBlender() = default;
  /// Keys are normalised; they must be finite and non-zero, at most kMaxConfigurations of them
  /// (validated by the document, see validate.h). Keys below the horizon are lifted onto it.
  explicit KeyBlender(std::span<const Vec3> keys);

  BlendMode mode() const { return mode_; }
  /// Weights for a light direction in the local frame (need not be normalised).
  BlendWeights weights(Vec3 localLight) const;
  /// The triangles of the triangulation (indices into the keys); empty unless Triangulated.
  const std::vector<std::array<int, 3>>& triangles() const { return triangles_; }
  /// What the shaders need to reproduce the blend (renderer/src/gpu_data.cpp).
  const std::vector<std::array<int, 2>>& hullEdges() const { return hullEdges_; }
  const std::vector<Vec2>& projectedKeys() const { return projected_; }
  /// Canonical mode: the local axis (0 T, 1 B, 2 N) of key k.
  int canonicalAxis(int k) const { return canonicalAxisOfKey_[k]; }
  /// Keys merged with a neighbour closer than kKeyMergeAngle: key k receives groupOf(k)'s weight
  /// times shareOf(k). groupOf(k) is the group's first key, which alone appears in triangles()
  /// and hullEdges(), at the group's mean (projectedKeys()). Without merges: k and 1.
  int groupOf(int k) const { return groupOf_[k]; }
  double shareOf(int k) const { return share_[k]; }
  bool merged() const { return merged_; }

 private:
  BlendWeights generalWeights(Vec3 localLight) const;
  BlendWeights arcWeights(Vec2 p) const;
  BlendWeights triangulatedWeights(Vec2 p) const;

  BlendMode mode_ = BlendMode::Single;
  int count_ = 0;
  std::array<int, 3> canonicalAxisOfKey_{};  // Canonical: which axis (0 T, 1 B, 2 N) key k is
  std::vector<Vec2> projected_;              // stereographic images of the keys
  std::vector<std::array<int, 3>> triangles_;
  std::vector<std::array<int, 2>> hullEdges_;  // boundary of the triangulation (or the arc)
  std::vector<int> arcOrder_;                  // Arc: keys sorted along the line
  std::array<int, kMaxConfigurations> groupOf_{};
  std::array<double, kMaxConfigurations> share_{};
  bool merged_ = false;
};

// The single and canonical cases are inline: they are the evaluator's hot path.
inline BlendWeights KeyBlender::weights(Vec3 localLight) const {
  if (mode_ == BlendMode::Canonical) {
    const Vec3 l = safeNormalize(localLight, Vec3(0, 0, 1));
    const Vec3 sq = l * l;  // squared direction cosines, summing to 1
    const double inv = 1.0 / (sq.x + sq.y + sq.z);
    BlendWeights w;
    w.count = 3;
    for (int k = 0; k < 3; ++k) w.values[k] = sq[canonicalAxisOfKey_[k]] * inv;
    return w;
  }
  if (mode_ == BlendMode::Single && count_ == 1) {
    BlendWeights w;
    w.count = 1;
    w.values[0] = 1;
    return w;
  }
  if (!merged_) return generalWeights(localLight);
  const BlendWeights grouped = generalWeights(localLight);
  BlendWeights w;
  w.count = grouped.count;
  for (int k = 0; k < w.count; ++k) w.values[k] = grouped.values[groupOf_[k]] * share_[k];
  return w;
}

/// Stereographic projection from -N of a unit direction in the local frame, after lifting
/// directions below the horizon onto it. Exposed for tests and the light widget.
Vec2 stereographicFromDirection(Vec3 localDirection);
Vec3 directionFromStereographic(Vec2 p);

}  // namespace glint
