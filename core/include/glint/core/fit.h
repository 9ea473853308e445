// Fitting a polar curve to a sketched stroke (paper section 3, Figure 4(a)-(b); DESIGN.md
// "Fitting").
//
// The stroke is a polyline in sketching-plane coordinates. It is resampled uniformly by arc
// length to at most `maxSamples` points (a million-point stroke costs one linear pass), closed
// when `closed` is set, and each sample becomes (theta_j, r_j). Unknowns: (rho_i, tl_i, tr_i) per
// control point. Least squares (Ceres) over
//   sum_j  loss( d(theta_j) - r_j )                                     data, robust (Cauchy)
// + sum_i  (lambda_c (tl_i - tr_i))^2                                   tangent continuity
// + sum_i  (lambda_s (rho_{i-1} - 2 rho_i + rho_{i+1}) / h^2)^2           smoothness, fills gaps
// with kMinCurveRadius <= rho_i <= kMaxCurveRadius and |t| <= kMaxCurveTangent. The data term
// is linear in the unknowns, so the solve takes a few Gauss-Newton iterations. Without the
// continuity term a 60-point fit follows the sketch's noise (measured in bench/fit_bench).
//
// Partial re-fit (the paper's selection stroke): only control points whose angle lies in the arc
// [arcBegin, arcEnd] (counter-clockwise, wrapping) move; the rest are held constant, and only
// samples inside the arc count. The regularisers tie the arc's ends to the fixed points.
//
// Errors (never NaN, never a hang): fewer than 2 distinct points, non-finite coordinates, a
// stroke on the centre.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "glint/core/polar_curve.h"
#include "glint/core/result.h"
#include "glint/core/types.h"

namespace glint {

enum class FitLinearSolver { DenseQr, DenseSchur, SparseNormalCholesky };

/// An arc of the curve, counter-clockwise from `begin` to `end` (radians, wrapped).
struct AngleArc {
  double begin = 0;
  double end = 0;
  bool operator==(const AngleArc&) const = default;
  /// True when theta lies in the arc (inclusive).
  bool contains(double theta) const;
  /// The arc's angular length in [0, 2pi].
  double length() const;
};

struct FitOptions {
  int controlPoints = 60;          ///< n, when no existing curve is given
  int maxSamples = 2000;           ///< arc-length samples of the stroke
  bool closed = true;              ///< join the last point to the first
  double continuityWeight = 0.1;   ///< lambda_c
  double smoothnessWeight = 1e-4;  ///< lambda_s (bench/: 1e-3 rounded corners and capped accuracy)
  double lossScale = 0.02;         ///< Cauchy loss scale, in plane units
  FitLinearSolver solver = FitLinearSolver::SparseNormalCholesky;
  int maxIterations = 50;
  bool operator==(const FitOptions&) const = default;
};

struct FitReport {
  double rms = 0;         ///< RMS of d(theta_j) - r_j over the samples used
  double max = 0;         ///< largest |d(theta_j) - r_j|
  double starShaped = 1;  ///< share of the angles (in the fitted range) covered exactly once
  double coverage = 1;    ///< share of the angles covered at least once
  double overlap = 0;     ///< share covered more than once (a non-star-shaped sketch)
  int iterations = 0;
  double solveMs = 0;  ///< wall time of the Ceres solve (not deterministic)
  int samples = 0;     ///< samples used
  int inputPoints = 0;
  bool converged = false;
  /// Human-readable notes: "not star-shaped about the centre: ...", "clamped radius", ...
  std::vector<std::string> notes;
};

struct FitResult {
  PolarCurve curve;
  FitReport report;
};

/// Fits a new curve with options.controlPoints uniform angles.
Result<FitResult> fitCurve(std::span<const Vec2> stroke, const FitOptions& options);

/// Fits on given angles, starting from `current` (same size as angles); with `arc`, only the
/// control points inside it move.
Result<FitResult> fitCurve(std::span<const Vec2> stroke, std::span<const double> angles,
                           std::span<const ControlPoint> current, std::optional<AngleArc> arc,
                           const FitOptions& options);

/// Angular coverage of a polyline about the centre, as in FitReport (exposed for the UI's live
/// star-shape warning and for tests).
struct AngularCoverage {
  double once = 0;
  double atLeastOnce = 0;
  double moreThanOnce = 0;
};
AngularCoverage angularCoverage(std::span<const Vec2> stroke, bool closed);

const char* toString(FitLinearSolver solver);

}  // namespace glint
