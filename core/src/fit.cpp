#include "glint/core/fit.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>

#include <ceres/ceres.h>
#include <glm/geometric.hpp>

namespace glint {

namespace {

constexpr int kCoverageBins = 720;
// Samples closer to the centre than this have no meaningful angle.
constexpr double kCentreRadius = 1e-6;

struct PolarSample {
  double theta;
  double radius;
};

// d(theta_j) - r_j for one sample; the parameter blocks are the segment's two control points,
// each (rho, tangentLeft, tangentRight).
struct SampleResidual {
  double t, h, r;
  template <typename S>
  bool operator()(const S* p0, const S* p1, S* residual) const {
    residual[0] = hermiteSegment(p0[0], p0[2], p1[0], p1[1], t, h) - S(r);
    return true;
  }
};

// Soft tangent continuity: tangentLeft - tangentRight (a corner costs, so noise does not make one).
struct ContinuityResidual {
  double weight;
  template <typename S>
  bool operator()(const S* p, S* residual) const {
    residual[0] = S(weight) * (p[1] - p[2]);
    return true;
  }
};

// Smoothness over three neighbours: the second divided difference of rho, and both tangents
// against the central slope of rho. Only these constrain control points that no sample reaches.
struct SmoothnessResidual {
  double weight, hLeft, hRight;
  template <typename S>
  bool operator()(const S* prev, const S* cur, const S* next, S* residual) const {
    const S slopeLeft = (cur[0] - prev[0]) / hLeft;
    const S slopeRight = (next[0] - cur[0]) / hRight;
    const S central = (next[0] - prev[0]) / (hLeft + hRight);
    residual[0] = S(weight) * S(2.0) * (slopeRight - slopeLeft) / (hLeft + hRight);
    residual[1] = S(weight) * (cur[1] - central);
    residual[2] = S(weight) * (cur[2] - central);
    return true;
  }
};

ceres::LinearSolverType ceresSolver(FitLinearSolver s) {
  switch (s) {
    case FitLinearSolver::DenseQr:
      return ceres::DENSE_QR;
    case FitLinearSolver::DenseSchur:
      return ceres::DENSE_SCHUR;
    case FitLinearSolver::SparseNormalCholesky:
      return ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ||
                     ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)
                 ? ceres::SPARSE_NORMAL_CHOLESKY
                 : ceres::DENSE_QR;
  }
  return ceres::DENSE_QR;
}

// Signed angle from a to b in (-pi, pi].
double angleDelta(double a, double b) {
  double d = std::fmod(b - a, kTwoPi);
  if (d > kPi) d -= kTwoPi;
  if (d <= -kPi) d += kTwoPi;
  return d;
}

// Uniform arc-length resampling of the polyline (closed: including the closing segment).
std::vector<Vec2> resampleByArcLength(std::span<const Vec2> stroke, bool closed, int count,
                                      double totalLength) {
  std::vector<Vec2> out;
  out.reserve(count);
  const std::size_t segments = closed ? stroke.size() : stroke.size() - 1;
  const double step = totalLength / (closed ? count : std::max(count - 1, 1));
  double nextAt = 0;
  double walked = 0;
  for (std::size_t i = 0; i < segments && static_cast<int>(out.size()) < count; ++i) {
    const Vec2 a = stroke[i];
    const Vec2 b = stroke[(i + 1) % stroke.size()];
    const double len = glm::distance(a, b);
    while (nextAt <= walked + len && static_cast<int>(out.size()) < count) {
      const double t = len > 0 ? (nextAt - walked) / len : 0.0;
      out.push_back(a + (b - a) * std::clamp(t, 0.0, 1.0));
      nextAt += step;
    }
    walked += len;
  }
  if (!closed && static_cast<int>(out.size()) < count) out.push_back(stroke.back());
  return out;
}

AngularCoverage coverageOfSamples(std::span<const Vec2> pts, bool closed) {
  std::vector<int> hits(kCoverageBins, 0);
  const std::size_t segments = closed ? pts.size() : pts.size() - 1;
  const double binWidth = kTwoPi / kCoverageBins;
  for (std::size_t i = 0; i < segments; ++i) {
    const Vec2 a = pts[i], b = pts[(i + 1) % pts.size()];
    if (glm::length(a) < kCentreRadius || glm::length(b) < kCentreRadius) continue;
    const double ta = wrapAngle(std::atan2(a.y, a.x));
    const double delta = angleDelta(ta, std::atan2(b.y, b.x));
    // Bins whose centre lies in the half-open sweep [start, start + |delta|).
    const double start = delta >= 0 ? ta : wrapAngle(ta + delta);
    const double sweep = std::abs(delta);
    const int first = static_cast<int>(std::ceil(start / binWidth - 0.5));
    for (int bin = first;; ++bin) {
      const double centre = (bin + 0.5) * binWidth;
      if (centre >= start + sweep) break;
      ++hits[((bin % kCoverageBins) + kCoverageBins) % kCoverageBins];
    }
  }
  AngularCoverage c;
  for (int h : hits) {
    if (h == 1) c.once += 1;
    if (h >= 1) c.atLeastOnce += 1;
    if (h > 1) c.moreThanOnce += 1;
  }
  c.once /= kCoverageBins;
  c.atLeastOnce /= kCoverageBins;
  c.moreThanOnce /= kCoverageBins;
  return c;
}

std::string percent(double share) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f%%", share * 100.0);
  return buf;
}

}  // namespace

bool AngleArc::contains(double theta) const {
  const double b = wrapAngle(begin);
  const double offset = wrapAngle(theta - b);
  return offset <= length() + 1e-12;
}

double AngleArc::length() const {
  const double l = wrapAngle(end - begin);
  // begin == end selects the full circle.
  return l == 0 ? kTwoPi : l;
}

const char* toString(FitLinearSolver solver) {
  switch (solver) {
    case FitLinearSolver::DenseQr:
      return "dense-qr";
    case FitLinearSolver::DenseSchur:
      return "dense-schur";
    case FitLinearSolver::SparseNormalCholesky:
      return "sparse-normal-cholesky";
  }
  return "?";
}

AngularCoverage angularCoverage(std::span<const Vec2> stroke, bool closed) {
  if (stroke.size() < 2) return {};
  return coverageOfSamples(stroke, closed);
}

Result<FitResult> fitCurve(std::span<const Vec2> stroke, const FitOptions& options) {
  const int n = std::clamp(options.controlPoints, kMinControlPoints, kMaxControlPoints);
  if (options.controlPoints != n) {
    return Problem{"/controls", "must be between " + std::to_string(kMinControlPoints) + " and " +
                                    std::to_string(kMaxControlPoints)};
  }
  const std::vector<double> angles = uniformAngles(n);
  return fitCurve(stroke, angles, {}, std::nullopt, options);
}

Result<FitResult> fitCurve(std::span<const Vec2> stroke, std::span<const double> angles,
                           std::span<const ControlPoint> current, std::optional<AngleArc> arc,
                           const FitOptions& options) {
  const int n = static_cast<int>(angles.size());
  if (n < kMinControlPoints || n > kMaxControlPoints)
    return Problem{"/controls", "must be between " + std::to_string(kMinControlPoints) + " and " +
                                    std::to_string(kMaxControlPoints)};
  if (!current.empty() && static_cast<int>(current.size()) != n)
    return Problem{"/curve", "has " + std::to_string(current.size()) + " points for " +
                                 std::to_string(n) + " angles"};
  if (arc && current.empty()) return Problem{"/arc", "a partial re-fit needs the current curve"};
  if (options.maxSamples < 16 || options.maxSamples > 100000)
    return Problem{"/maxSamples", "must be between 16 and 100000"};
  if (stroke.size() < 3) return Problem{"/points", "needs at least 3 points"};
  for (std::size_t i = 0; i < stroke.size(); ++i)
    if (!isFinite(stroke[i]))
      return Problem{"/points/" + std::to_string(i), "must be finite numbers"};

  // A partial target stroke is an open polyline; a whole sketch is closed when asked.
  const bool closed = options.closed && !arc;
  double totalLength = 0;
  const std::size_t segments = closed ? stroke.size() : stroke.size() - 1;
  for (std::size_t i = 0; i < segments; ++i)
    totalLength += glm::distance(stroke[i], stroke[(i + 1) % stroke.size()]);
  if (!(totalLength > 1e-9)) return Problem{"/points", "all points are equal: nothing to fit"};
  if (!std::isfinite(totalLength))
    return Problem{"/points", "the stroke is too long to measure (coordinates too large)"};

  const std::vector<Vec2> resampledStroke =
      resampleByArcLength(stroke, closed, options.maxSamples, totalLength);

  FitReport report;
  report.inputPoints = static_cast<int>(stroke.size());
  const AngularCoverage coverage = coverageOfSamples(resampledStroke, closed);
  report.starShaped = coverage.once;
  report.coverage = coverage.atLeastOnce;
  report.overlap = coverage.moreThanOnce;

  std::vector<PolarSample> samples;
  samples.reserve(resampledStroke.size());
  bool clamped = false;
  for (const Vec2& p : resampledStroke) {
    const double r = glm::length(p);
    if (r < kCentreRadius) continue;
    const double theta = wrapAngle(std::atan2(p.y, p.x));
    if (arc && !arc->contains(theta)) continue;
    if (r > kMaxCurveRadius) clamped = true;
    samples.push_back({theta, std::min(r, kMaxCurveRadius)});
  }
  if (samples.empty()) {
    if (arc) return Problem{"/points", "no point of the stroke lies inside the selected arc"};
    return Problem{"/points", "the stroke lies on the centre of the plane: it has no direction"};
  }

  // Unknowns, one block per control point: (rho, tangentLeft, tangentRight).
  std::vector<std::array<double, 3>> params(n);
  std::vector<bool> free(n, true);
  if (arc) {
    for (int i = 0; i < n; ++i) free[i] = arc->contains(angles[i]);
    if (std::none_of(free.begin(), free.end(), [](bool f) { return f; }))
      return Problem{"/arc", "contains no control point; select a wider arc"};
  }
  {
    // Start from the current curve, or from the mean radius near each control point.
    std::vector<double> sum(n, 0), count(n, 0);
    const bool uniform = anglesAreUniform(angles);
    for (const PolarSample& s : samples) {
      const CurveSegment seg = locateSegment(angles, s.theta, uniform);
      const int nearest = seg.t < 0.5 ? seg.index : (seg.index + 1) % n;
      sum[nearest] += s.radius;
      count[nearest] += 1;
    }
    std::vector<double> radii;
    for (const PolarSample& s : samples) radii.push_back(s.radius);
    std::nth_element(radii.begin(), radii.begin() + radii.size() / 2, radii.end());
    const double median = radii[radii.size() / 2];
    for (int i = 0; i < n; ++i) {
      if (arc) {
        params[i] = {current[i].radius, current[i].tangentLeft, current[i].tangentRight};
      } else {
        params[i] = {count[i] > 0 ? sum[i] / count[i] : median, 0, 0};
      }
      params[i][0] = std::clamp(params[i][0], kMinCurveRadius, kMaxCurveRadius);
      params[i][1] = std::clamp(params[i][1], -kMaxCurveTangent, kMaxCurveTangent);
      params[i][2] = std::clamp(params[i][2], -kMaxCurveTangent, kMaxCurveTangent);
    }
  }

  ceres::Problem problem;
  const bool uniform = anglesAreUniform(angles);
  // Cauchy's loss: stray points pull little, and a linear model keeps it well conditioned.
  // One loss object shared by all data residuals; the problem owns (and deletes) it once.
  ceres::LossFunction* loss = new ceres::CauchyLoss(options.lossScale);
  for (const PolarSample& s : samples) {
    const CurveSegment seg = locateSegment(angles, s.theta, uniform);
    auto* cost = new ceres::AutoDiffCostFunction<SampleResidual, 1, 3, 3>(
        new SampleResidual{seg.t, seg.length, s.radius});
    problem.AddResidualBlock(cost, loss, params[seg.index].data(),
                             params[(seg.index + 1) % n].data());
  }
  // Regularisers, scaled by samples per control point so their strength does not depend on the
  // sampling density.
  const double density = std::sqrt(static_cast<double>(samples.size()) / n);
  auto interval = [&](int i) {  // angular length from point i to i + 1
    return i + 1 < n ? angles[i + 1] - angles[i] : angles[0] + kTwoPi - angles[i];
  };
  for (int i = 0; i < n; ++i) {
    const int prev = (i + n - 1) % n, next = (i + 1) % n;
    if (!free[i] && !free[prev] && !free[next]) continue;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ContinuityResidual, 1, 3>(
                                 new ContinuityResidual{options.continuityWeight * density}),
                             nullptr, params[i].data());
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<SmoothnessResidual, 3, 3, 3, 3>(new SmoothnessResidual{
            options.smoothnessWeight * density, interval(prev), interval(i)}),
        nullptr, params[prev].data(), params[i].data(), params[next].data());
  }
  for (int i = 0; i < n; ++i) {
    double* block = params[i].data();
    if (!problem.HasParameterBlock(block)) continue;
    if (!free[i]) {
      problem.SetParameterBlockConstant(block);
      continue;
    }
    problem.SetParameterLowerBound(block, 0, kMinCurveRadius);
    problem.SetParameterUpperBound(block, 0, kMaxCurveRadius);
    for (int k = 1; k < 3; ++k) {
      problem.SetParameterLowerBound(block, k, -kMaxCurveTangent);
      problem.SetParameterUpperBound(block, k, kMaxCurveTangent);
    }
  }

  ceres::Solver::Options solverOptions;
  solverOptions.linear_solver_type = ceresSolver(options.solver);
  solverOptions.max_num_iterations = std::max(options.maxIterations, 1);
  solverOptions.num_threads = 1;  // deterministic, and the server runs fits beside rendering
  solverOptions.logging_type = ceres::SILENT;
  solverOptions.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  const auto start = std::chrono::steady_clock::now();
  ceres::Solve(solverOptions, &problem, &summary);
  report.solveMs =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  report.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  report.converged = summary.termination_type == ceres::CONVERGENCE;
  if (summary.termination_type == ceres::FAILURE || !summary.IsSolutionUsable())
    return Problem{"/points", "the fit failed: " + summary.message};

  FitResult result;
  result.curve.angles.assign(angles.begin(), angles.end());
  result.curve.points.resize(n);
  for (int i = 0; i < n; ++i) {
    const auto& p = params[i];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      return Problem{"/points", "the fit did not produce a finite curve"};
    result.curve.points[i] = {p[0], p[1], p[2]};
  }

  double sumSq = 0;
  for (const PolarSample& s : samples) {
    const double e = evaluateCurve(angles, result.curve.points, s.theta).radius - s.radius;
    sumSq += e * e;
    report.max = std::max(report.max, std::abs(e));
  }
  report.samples = static_cast<int>(samples.size());
  report.rms = std::sqrt(sumSq / static_cast<double>(samples.size()));

  if (!arc && coverage.moreThanOnce > 0.02)
    report.notes.push_back("not star-shaped about the centre: " + percent(coverage.moreThanOnce) +
                           " of the angles are covered more than once; fitted the best "
                           "star-shaped curve");
  if (!arc && coverage.atLeastOnce < 0.9)
    report.notes.push_back("the stroke covers " + percent(coverage.atLeastOnce) +
                           " of the angles; the rest was filled smoothly");
  if (clamped)
    report.notes.push_back("points beyond radius " + std::to_string(kMaxCurveRadius).substr(0, 3) +
                           " were clamped to it");
  result.report = std::move(report);
  return result;
}

}  // namespace glint
