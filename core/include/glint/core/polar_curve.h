// The highlight's shape: a periodic polar spline curve (Crespin, Blanc, Schlick, "Implicit
// sweep objects", CGF 1996; paper section 4, "Highlight Shape").
//
// n control points at sorted angles theta_0 < ... < theta_{n-1} in [0, 2pi). Control point i has
// a radius rho_i > 0 and a left and a right tangent tl_i, tr_i, both d rho / d theta. Equal
// tangents give a smooth curve; unequal ones a corner (a rectangle has four).
//
// Between theta_i and theta_{i+1} (indices mod n, theta_n = theta_0 + 2pi), with interval length
// h = theta_{i+1} - theta_i and t = (theta - theta_i) / h in [0, 1), the radius is the cubic
// Hermite
//     d(theta) = h00(t) rho_i + h10(t) h tr_i + h01(t) rho_{i+1} + h11(t) h tl_{i+1}
// with h00 = 2t^3 - 3t^2 + 1, h10 = t^3 - 2t^2 + t, h01 = -2t^3 + 3t^2, h11 = t^3 - t^2, and
//     d'(theta) = (h00' rho_i + h10' h tr_i + h01' rho_{i+1} + h11' h tl_{i+1}) / h.
// The curve is linear in (rho, tl, tr), which is why configurations blend per control point and
// why the least-squares fit converges in a few iterations.
//
// For shading the radius is clamped: d >= kMinCurveRadius (a Hermite can dip below zero between
// positive control points). The fitter uses the unclamped form with bounds on rho instead.
//
// The evaluation is written once, as templates on the scalar type, so that Ceres' Jets (fitting),
// doubles (reference evaluator, tests) share it.
#pragma once

#include <cmath>
#include <span>
#include <vector>

#include "glint/core/types.h"

namespace glint {

/// Smallest radius a curve may take, on the plane's scale where 1 is 90 degrees off R.
inline constexpr double kMinCurveRadius = 1e-3;
/// Largest control-point radius. Radii above 1 cover the whole visible hemisphere.
inline constexpr double kMaxCurveRadius = 2.0;
/// Largest |tangent| (d rho / d theta) a control point may hold.
inline constexpr double kMaxCurveTangent = 50.0;
/// Fewest and most control points of a curve.
inline constexpr int kMinControlPoints = 3;
inline constexpr int kMaxControlPoints = 256;

struct ControlPoint {
  double radius = 0.1;
  double tangentLeft = 0;   ///< d rho / d theta arriving at the point
  double tangentRight = 0;  ///< d rho / d theta leaving the point
  bool operator==(const ControlPoint&) const = default;
};

/// n angles uniformly spaced from 0: theta_i = 2pi i / n.
std::vector<double> uniformAngles(int count);

/// The Hermite basis and its derivative at t; templated so Jets pass through when needed.
template <typename S>
struct HermiteBasis {
  S h00, h10, h01, h11;
};

template <typename S>
HermiteBasis<S> hermiteBasis(S t) {
  const S t2 = t * t;
  const S t3 = t2 * t;
  return {S(2.0) * t3 - S(3.0) * t2 + S(1.0), t3 - S(2.0) * t2 + t, S(-2.0) * t3 + S(3.0) * t2,
          t3 - t2};
}

template <typename S>
HermiteBasis<S> hermiteBasisDerivative(S t) {
  const S t2 = t * t;
  return {S(6.0) * t2 - S(6.0) * t, S(3.0) * t2 - S(4.0) * t + S(1.0), S(-6.0) * t2 + S(6.0) * t,
          S(3.0) * t2 - S(2.0) * t};
}

/// One Hermite segment: radius at local parameter t for the span [theta_i, theta_{i+1}] of length
/// h, from rho_i, its right tangent, rho_{i+1} and its left tangent. Unclamped.
template <typename S>
S hermiteSegment(S rho0, S tangentRight0, S rho1, S tangentLeft1, double t, double h) {
  const HermiteBasis<double> b = hermiteBasis(t);
  return b.h00 * rho0 + (b.h10 * h) * tangentRight0 + b.h01 * rho1 + (b.h11 * h) * tangentLeft1;
}

/// d/dtheta of hermiteSegment.
template <typename S>
S hermiteSegmentDerivative(S rho0, S tangentRight0, S rho1, S tangentLeft1, double t, double h) {
  const HermiteBasis<double> b = hermiteBasisDerivative(t);
  return (b.h00 * rho0 + (b.h10 * h) * tangentRight0 + b.h01 * rho1 + (b.h11 * h) * tangentLeft1) /
         h;
}

/// Which segment an angle falls in, and where.
struct CurveSegment {
  int index = 0;      ///< i: the segment runs from control point i to (i + 1) mod n
  double t = 0;       ///< local parameter in [0, 1)
  double length = 0;  ///< h, the angular length of the segment (> 0)
};

/// Locates theta (any real; wrapped) among sorted periodic angles. O(1) for uniform angles
/// (detected once by the caller through `uniform`), O(log n) otherwise.
CurveSegment locateSegment(std::span<const double> angles, double theta, bool uniform);

/// True when angles are (to 1e-12) theta_i = 2pi i / n.
bool anglesAreUniform(std::span<const double> angles);

/// A polar curve: the angles and the control points. In a document the angles are shared by every
/// configuration of a highlight (see highlight.h) and only the points differ.
struct PolarCurve {
  std::vector<double> angles;
  std::vector<ControlPoint> points;
  bool operator==(const PolarCurve&) const = default;
};

/// Evaluates d(theta) (clamped to kMinCurveRadius) and d'(theta) (0 where clamped).
struct CurveValue {
  double radius = 0;
  double derivative = 0;
};
CurveValue evaluateCurve(std::span<const double> angles, std::span<const ControlPoint> points,
                         double theta);

/// A circle of the given radius on the given angles.
std::vector<ControlPoint> circlePoints(int count, double radius);

/// Resamples a curve onto new angles, keeping its shape: radii are the old curve's d at the new
/// angles, tangents its d' there (left = right: a resampled corner is rounded to the new spacing).
std::vector<ControlPoint> resampleCurve(std::span<const double> angles,
                                        std::span<const ControlPoint> points,
                                        std::span<const double> newAngles);

}  // namespace glint
