// Local shading frame, mirror direction and the sketching plane (docs/model.md "Frames"; paper
// section 4, equations 1 and 2).
//
// At a shading point: unit normal N, tangent T from the mesh made orthogonal to N by
// Gram-Schmidt, bitangent B = N x T. Light L and view V are unit vectors pointing away from the
// surface. The mirror direction is R = 2 (N.L) N - L. The sketching plane is perpendicular to R,
// with frame X = normalize(T x R), Y = R x X. A view direction V lands on the plane at
// x = V.X, y = V.Y (and z = V.R, the depth along R).
//
// Degenerate cases, all without NaN:
//   * N of zero length: N = +Z (the caller should not shade such a point; it is still finite).
//   * T of zero length, or within 1e-6 rad of N: T comes from N alone by the branchless
//     orthonormal basis of Duff et al., "Building an Orthonormal Basis, Revisited" (JCGT 2017),
//     and `tangentFromFallback` is set.
//   * R along T (|T x R| < kPlaneFrameEpsilon): X = normalize(B x R) instead. Since
//     |T x R|^2 = 1 - (T.R)^2 >= (N.R)^2 = (N.L)^2, this can only happen when N.L is near 0,
//     i.e. light on the horizon, where the horizon fade (evaluator.h) is at most
//     smoothstep(0, 0.02, 1e-5) = 7.5e-7. So the frame's unavoidable seam (hairy-ball theorem)
//     lies where the highlight is at most 7.5e-7 of its full value.
#pragma once

#include "glint/core/types.h"

namespace glint {

/// Below this |T x R| the plane frame switches from T to B (same threshold in the shaders).
inline constexpr double kPlaneFrameEpsilon = 1e-5;

struct LocalFrame {
  Vec3 tangent{1, 0, 0};
  Vec3 bitangent{0, 1, 0};
  Vec3 normal{0, 0, 1};
  bool tangentFromFallback = false;  ///< T was degenerate; Duff et al.'s basis was used.
};

/// Branchless orthonormal basis from a unit normal (Duff et al. 2017, listing 3): returns a
/// unit tangent orthogonal to `n`, continuous except on the plane z = 0's sign flip.
Vec3 tangentFromNormal(Vec3 n);

// The functions below are inline: the reference evaluator's hot path calls each of them.

/// Orthonormal frame from a (possibly unnormalised) normal and mesh tangent.
inline LocalFrame makeLocalFrame(Vec3 normal, Vec3 tangent) {
  LocalFrame f;
  f.normal = safeNormalize(normal, Vec3(0, 0, 1));
  // A tangent of any finite, non-zero length keeps its direction (types.h): one so short or long
  // that its squared length under- or overflows is first divided by its largest component.
  const double rawLength2 = glm::dot(tangent, tangent);
  const Vec3 t = rawLength2 > 1e-300 && rawLength2 < 1e300 ? tangent : scaledByLargest(tangent);
  // Gram-Schmidt: remove the normal's component from the mesh tangent.
  const Vec3 projected = t - glm::dot(t, f.normal) * f.normal;
  const double tangentLength2 = glm::dot(t, t);
  const double projectedLength2 = glm::dot(projected, projected);
  // A tangent within 1e-6 rad of the normal (|T x N| < 1e-6 |T|, about 5.7e-5 degrees), zero or
  // not finite has no usable direction.
  if (projectedLength2 > 1e-12 * tangentLength2 && projectedLength2 > 0 &&
      projectedLength2 < 1e300) {
    f.tangent = projected * (1.0 / std::sqrt(projectedLength2));
  } else {
    f.tangent = tangentFromNormal(f.normal);
    f.tangentFromFallback = true;
  }
  f.bitangent = glm::cross(f.normal, f.tangent);
  return f;
}

/// Expresses a world direction in the local frame: (d.T, d.B, d.N).
inline Vec3 localFromWorld(const LocalFrame& frame, Vec3 world) {
  return {glm::dot(world, frame.tangent), glm::dot(world, frame.bitangent),
          glm::dot(world, frame.normal)};
}
/// Inverse of localFromWorld.
inline Vec3 worldFromLocal(const LocalFrame& frame, Vec3 local) {
  return local.x * frame.tangent + local.y * frame.bitangent + local.z * frame.normal;
}

/// Rodrigues' rotation of `v` by `radians` about the unit axis `axis` (right-handed).
inline Vec3 rotateAbout(Vec3 v, Vec3 axis, double radians) {
  const double c = std::cos(radians), s = std::sin(radians);
  return v * c + glm::cross(axis, v) * s + axis * (glm::dot(axis, v) * (1.0 - c));
}

/// R = 2 (N.L) N - L, for unit N and L.
inline Vec3 mirrorDirection(Vec3 normal, Vec3 light) {
  return 2.0 * glm::dot(normal, light) * normal - light;
}

struct SketchPlaneFrame {
  Vec3 x{1, 0, 0};
  Vec3 y{0, 1, 0};
  Vec3 r{0, 0, 1};             ///< the mirror direction, the plane's normal
  bool usedBitangent = false;  ///< R was (nearly) along T: X = normalize(B x R)
};

inline SketchPlaneFrame makeSketchPlaneFrame(const LocalFrame& frame, Vec3 mirror) {
  SketchPlaneFrame p;
  p.r = safeNormalize(mirror, frame.normal);
  const Vec3 txr = glm::cross(frame.tangent, p.r);
  const double len2 = glm::dot(txr, txr);
  if (len2 >= kPlaneFrameEpsilon * kPlaneFrameEpsilon) {
    p.x = txr * (1.0 / std::sqrt(len2));
  } else {
    // R (nearly) along T: B is then orthogonal to R, so B x R has unit length.
    p.x = safeNormalize(glm::cross(frame.bitangent, p.r), frame.normal);
    p.usedBitangent = true;
  }
  p.y = glm::cross(p.r, p.x);
  return p;
}

/// Where a view direction lands on the sketching plane.
struct PlaneCoords {
  double x = 0;       ///< V.X
  double y = 0;       ///< V.Y
  double z = 1;       ///< V.R; only z > 0 can be lit
  double radius = 0;  ///< sqrt(x^2 + y^2), the sine of the angle between V and R
  double theta = 0;   ///< atan2(y, x) in [0, 2pi); 0 when radius is 0 (view exactly on R)
};

inline PlaneCoords planeCoordinates(const SketchPlaneFrame& plane, Vec3 view) {
  PlaneCoords c;
  c.x = glm::dot(view, plane.x);
  c.y = glm::dot(view, plane.y);
  c.z = glm::dot(view, plane.r);
  c.radius = std::sqrt(c.x * c.x + c.y * c.y);
  c.theta = c.radius > 0 ? angleOf(c.y, c.x) : 0.0;
  return c;
}

}  // namespace glint
