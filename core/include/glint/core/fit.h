// Fitting a polar curve to a sketched stroke (paper section 3, Figure 4(a)-(b); docs/model.md
// "Fitting a stroke").
//
// Stray points. A slip of the pen (one point, or a burst of two or three, far off the line) is
// found per input point, before anything is resampled, against the stroke's own local scale: for
// point i, the 2h = 8 points around it along the stroke (wrapping when closed, the window shifted
// inward at an open end) give the median radius m_i of its neighbours, and point i is stray when
//   |r_i - m_i| > 6 max(1.4826 MAD_i, median |dr|_i, sigma, step / 2)
// where MAD_i is the median of |r_j - m_i| over the neighbours (1.4826 MAD is the standard
// deviation for Gaussian noise: Hampel's identifier, Hampel 1974, JASA 69(346); Pearson 2002,
// "Outliers in process modeling and identification", IEEE TCST 10(1)), median |dr|_i the median
// radial step |r_{j+1} - r_j| of the window's 8 segments, sigma the stroke's jitter (below: a
// window of 8 can look calmer than the hand is) and step the stroke's median moving step (a
// clean stroke has neither jitter nor spread, and round-off must not read as a slip). The radius
// is what the polar fit sees, and the scale is what the stroke itself shows: how much its radius
// trembles and how fast it changes between points. A point the pen reached by drawing is never
// further from its neighbours' median than a few radial steps (the tip of a hairpin on a radial
// arm is 2.5 steps out, 1.7 scales), so corners and tips stay; a glitch to radius 0.8 on a
// 600-point circle of radius 0.3 is 0.5 out where the scale is 0.0016. The median of 8 survives 3
// strays in a window, so a burst of up to 3 points is found whole. Strokes under 12 points are
// too coarse to judge and keep every point. Stray points are dropped (FitReport::dropped,
// droppedPoints, a note) and the stroke is joined across them. Dropping before resampling
// matters: resampling by arc length gives an out-and-back spike of length 2 (0.8 - 0.3) a third
// of a 600-point circle's samples, more than any robust loss can reject, while a dropped point
// has no samples at all.
//
// Trust. A slip too small to be dropped still pulls a fit that has as many unknowns as the
// stroke has points (300 points for 60 control points: three unknowns each): weights do not
// matter where every residual can be made zero. So each kept point also gets a trust t_i in
// [0, 1], the weight of its data, from a test that tells a slip from a corner: the h = 4 nearest
// kept points on each side of it along the stroke, fitted by a line in the polar angle (its slope
// shrunk as if each angle were off by sigma / r_i, a ridge, so that jitter across a dense stroke
// does not tilt it), each predict r_i; e_i is the distance to the nearer prediction. A corner's
// tip lies on both sides' lines (e = 0), a slip on neither. For a clean point e has a spread of
// about 1.58 sigma (a line through 4 points continued one step is off by sigma sqrt(1.5), the
// point itself by sigma), so with u = e_i / (3 * 1.58 max(sigma, step / 2)) (0 to 1 up to 4.7
// jitters) t_i = 1 for u <= 0.3 and (1 - v^2)^2 with v = (u - 0.3) / 0.7 beyond (the shoulder of
// Tukey's biweight, Beaton and Tukey 1974, Technometrics 16(2)): most clean points keep weight
// 1, so a clean stroke's problem is the one it was, and a point whose deviation from its
// neighbours' median is under 0.3 of that scale keeps 1 without its lines being fitted. A sample
// counts the lower trust of its segment's two ends (a segment to a slipped point is off most of
// its way). Eight slips of 2 to 20 jitters now move a curve by at most 2.5 jitters even on
// strokes of 5 points per control point (7.07 before), under what a second draw of the same
// jitter moves it (2.3 to 2.9 jitters there). Price: about 0.05 ms of a 2 ms fit.
//
// Jitter. sigma = 1.4826 median_i |r_i - m_i| / sqrt(1 + pi / 16) (the median of 8 Gaussian
// neighbours is itself off by sigma sqrt(pi / 16)), over every point for the floor above and over
// the kept points for FitReport::jitter; on a smooth stroke the curvature adds next to nothing,
// since a radius that changes monotonically along the window has its median between its two
// neighbours.
//
// Star shape. The coverage of the angles (FitReport::starShaped, coverage, overlap) follows the
// unwrapped polar angle of the kept points with hysteresis (a zigzag filter): a reversal of
// direction counts only once the angle has gone back by more than
//   tol_j = min(10 sigma / r_j, 0.5 rad)
// (jitter sigma across the stroke at radius r_j turns the angle by about sigma / r_j), and each
// sweep between two counted reversals covers its angles once. Hand jitter (sigma <= 0.005 in
// the property tests) then never reads as a fold, while a stroke that really goes back over 0.5
// rad or more (a C, a Z, a spiral) still covers those angles twice and is said to be not
// star-shaped. With sigma = 0 (a clean stroke) every reversal counts, as before.
//
// The fit. The kept stroke is resampled uniformly by arc length to at most `maxSamples` points (a
// million-point stroke costs a few linear passes), closed when `closed` is set, and each sample
// becomes (theta_j, r_j), r_j clamped to [kMinCurveRadius, kMaxCurveRadius]. Unknowns:
// (rho_i, tl_i, tr_i) per control point. Least squares (Ceres) over
//   sum_j  w_j loss( d(theta_j) - r_j )                                 data, robust (Cauchy)
// + sum_i  (lambda_c (tl_i - tr_i))^2                                   tangent continuity
// + sum_i  (lambda_s (rho_{i-1} - 2 rho_i + rho_{i+1}) / h^2)^2           smoothness, fills gaps
// with kMinCurveRadius <= rho_i <= kMaxCurveRadius and |t| <= kMaxCurveTangent. Without the
// continuity term a 60-point fit follows the sketch's noise (measured in bench/fit_bench).
//
// Start. Every residual is linear in the unknowns (the data term through the Hermite basis, the
// regularisers by construction), and each sample's Jacobian is its segment's basis weights,
// constant (SampleResidual computes them once). So a whole fit (FitOptions::linearStart, the
// default) first takes one Gauss-Newton step from the mean radius, which lands exactly on the
// minimum of the weighted squares without the loss and the bounds (the normal equations, sparse,
// solved by Eigen's SimplicialLDLT; clamped into the bounds). Ceres then settles only what the
// Cauchy loss and the bounds change: 1 or 2 iterations instead of 4 or 5, the same curve (the
// tests compare it with a 200-iteration solve from a circle). Without the linear start a whole
// fit starts from the given curve, if any (a warm start), else from the mean radius; a partial
// re-fit always starts from the current curve.
//
// Angular weights. The curve is a function of the angle, so a sample counts for the angle its
// stretch of stroke sweeps, not for its arc length: w_j = r_j |theta_{j+1} - theta_{j-1}| /
// |p_{j+1} - p_{j-1}| (1 where the stroke goes round the centre, 0 where it runs straight out),
// at least 0.02 and scaled to a mean of 1 (so the regularisers keep their strength), applied as
// a ceres::ScaledLoss around the Cauchy loss. An out-and-back too small to be dropped then
// weighs almost nothing: 8 slips of 2 to 20 jitters move a curve by at most 2.5 jitters (17
// without) on strokes of at least 8 points per control point. The Cauchy loss stays as the last
// line. Every clamp leaves a note: samples held at the minimum or maximum radius, and control
// points the radius or slope bounds stopped.
//
// FitOptions::cleanStroke = false takes the stroke as drawn: nothing dropped, no jitter measured
// (every angular reversal counts as a fold) and every sample of weight 1, as before all of this.
//
// Partial re-fit (the paper's selection stroke): only control points whose angle lies in the arc
// [arcBegin, arcEnd] (counter-clockwise, wrapping) move; the rest are held constant, and only
// samples inside the arc count. The regularisers tie the arc's ends to the fixed points.
// A target stroke whose ends miss the curve (drawn a little inside or outside it, as hands do)
// would leave a step one segment wide at each end of the arc, a kink or a spike. So the stroke's
// ends are joined to the kept curve first: within w = min(arc length / 4, 0.35 rad) of either end
// of the arc, a sample's radius r at angle theta becomes d(theta) + (r - d(theta)) s(u), where d
// is the current curve, u the angular distance to the arc's end over w, and s(u) = 3u^2 - 2u^3
// (0 with zero slope at the arc's end, 1 with zero slope at w). The middle of the arc follows the
// stroke exactly; its ends meet the curve with continuous radius and slope. A miss over 0.001
// (or 3 jitters) is said in a note. A full-circle arc (begin == end) has no ends to join.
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
  int maxSamples = 1000;           ///< arc-length samples of the stroke
  bool closed = true;              ///< join the last point to the first
  double continuityWeight = 0.1;   ///< lambda_c
  double smoothnessWeight = 1e-4;  ///< lambda_s (bench/: 1e-3 rounded corners and capped accuracy)
  double lossScale = 0.02;         ///< Cauchy loss scale, in plane units
  bool cleanStroke = true;         ///< drop stray points, tolerate jitter, weigh by angle (above)
  bool linearStart = true;         ///< start a whole fit at the least-squares minimum (above)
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
  int dropped = 0;                 ///< input points dropped as stray (far from their neighbours)
  std::vector<int> droppedPoints;  ///< their indices in the stroke, ascending (the first 64)
  double jitter = 0;               ///< the stroke's measured hand jitter, plane units
  /// Human-readable notes: "not star-shaped about the centre: ...", "held at the minimum
  /// radius 0.001: ...", "dropped 1 stray point far from its neighbours (point 37)", ...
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
/// With `jitter` (plane units, as strokeJitter measures it), angular reversals smaller than the
/// jitter allows at their radius are not counted as folds.
AngularCoverage angularCoverage(std::span<const Vec2> stroke, bool closed, double jitter = 0);

/// The stroke's hand jitter (FitReport::jitter, see above): the robust standard deviation of a
/// point's radius about the median radius of its 8 stroke neighbours, stray points left out; 0
/// under 12 points.
double strokeJitter(std::span<const Vec2> stroke, bool closed);

const char* toString(FitLinearSolver solver);

}  // namespace glint
