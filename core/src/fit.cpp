#include "glint/core/fit.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <numeric>
#include <optional>

#include <ceres/ceres.h>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <glm/geometric.hpp>

namespace glint {

namespace {

constexpr int kCoverageBins = 720;
// Samples closer to the centre than this have no meaningful angle.
constexpr double kCentreRadius = 1e-6;

// Stray points (fit.h): each point is compared with its 2 kStrayHalfWindow neighbours along the
// stroke, and dropped when its radius lies more than kStrayThreshold local scales from theirs.
constexpr int kStrayHalfWindow = 4;
constexpr double kStrayThreshold = 6.0;
// Strokes shorter than this are too coarse to tell a stray point from a corner.
constexpr std::size_t kStrayMinPoints = 12;
// The report lists at most this many dropped indices (FitReport::droppedPoints).
constexpr std::size_t kMaxReportedDrops = 64;
// Jitter (fit.h): an angular reversal counts as a fold only when it goes back by more than
// kFoldJitters times the measured jitter over the radius, capped at kMaxFoldTolerance.
constexpr double kFoldJitters = 10.0;
constexpr double kMaxFoldTolerance = 0.5;
// Angular weights (fit.h): a stretch of stroke that only moves radially still counts this much.
constexpr double kMinAngularWeight = 0.02;
// Median absolute deviation to standard deviation, for Gaussian noise.
constexpr double kMadToSigma = 1.4826;
// Arc joins (fit.h): the target stroke is cross-faded into the current curve over this share of
// the selected arc's length at each end, at most kMaxArcJoin radians; a miss larger than
// kArcJoinNoteMiss (plane units, or 3 jitters when that is larger) is said in a note.
// Trust (fit.h): a point's data weight is Tukey's biweight (1 - u^2)^2 of u = its distance from
// the nearer side line over kTrustCutoff spreads of that distance for a clean point: a line
// through 4 points of noise sigma, continued one step, is off by sigma sqrt(1.5), and the point
// itself by sigma: sqrt(2.5) = 1.58 sigma.
constexpr double kTrustCutoff = 3.0;
constexpr double kSideLineSpread = 1.58;
constexpr double kTrustFlat = 0.3;
constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr double kArcJoinShare = 0.25;
constexpr double kMaxArcJoin = 0.35;
constexpr double kArcJoinNoteMiss = 1e-3;

struct PolarSample {
  double theta;
  double radius;
  double weight = 1;  // the data term's weight (fit.h, "Angular weights")
};

// d(theta_j) - r_j for one sample; the parameter blocks are the segment's two control points,
// each (rho, tangentLeft, tangentRight). d is linear in them (hermiteSegment), so the Jacobian is
// the segment's basis weights, constant: computed once here, not differentiated per iteration.
class SampleResidual final : public ceres::SizedCostFunction<1, 3, 3> {
 public:
  SampleResidual(double t, double h, double r) : t_(t), h_(h), r_(r) {
    const HermiteBasis<double> b = hermiteBasis(t);
    // hermiteSegment's weights of (rho0, tangentRight0) in p0 and (rho1, tangentLeft1) in p1.
    first_ = {b.h00, 0, b.h10 * h};
    second_ = {b.h01, b.h11 * h, 0};
  }
  bool Evaluate(double const* const* p, double* residual, double** jacobians) const override {
    residual[0] = hermiteSegment(p[0][0], p[0][2], p[1][0], p[1][1], t_, h_) - r_;
    if (jacobians) {
      if (jacobians[0]) std::copy(first_.begin(), first_.end(), jacobians[0]);
      if (jacobians[1]) std::copy(second_.begin(), second_.end(), jacobians[1]);
    }
    return true;
  }
  const std::array<double, 3>& first() const { return first_; }    ///< d residual / d p0
  const std::array<double, 3>& second() const { return second_; }  ///< d residual / d p1
  double target() const { return r_; }

 private:
  double t_, h_, r_;
  std::array<double, 3> first_{}, second_{};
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

// One residual block of the fit as the linear start sees it: its cost function, the control
// points its parameter blocks are, and the weight of its squares (a sample's angular weight; 1
// for the regularisers).
struct LinearTerm {
  const ceres::CostFunction* cost;
  std::array<int, 3> points;
  int blocks;
  double weight;
};

// The start of a whole fit (fit.h, "Start"): every residual is linear in the control points, so
// one Gauss-Newton step from wherever they are lands on the minimum of the weighted squares of
// `terms`, without the loss and the bounds. The normal equations are summed from each cost
// function's own residuals and Jacobians (nothing of their formulas is repeated here) and solved
// sparse. Returns false, leaving `params` as they were, when the system cannot be solved.
bool moveToLinearMinimum(const std::vector<LinearTerm>& terms,
                         std::vector<std::array<double, 3>>& params) {
  const auto unknowns = static_cast<Eigen::Index>(3 * params.size());
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(terms.size() * 36);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(unknowns);
  constexpr int kMaxResiduals = 3;
  double residual[kMaxResiduals];
  double jacobian[3][kMaxResiduals * 3];
  for (const LinearTerm& term : terms) {
    const double* blocks[3];
    double* jacobians[3];
    for (int b = 0; b < term.blocks; ++b) {
      blocks[b] = params[static_cast<std::size_t>(term.points[static_cast<std::size_t>(b)])].data();
      jacobians[b] = jacobian[b];
    }
    const int rows = term.cost->num_residuals();
    if (rows > kMaxResiduals || !term.cost->Evaluate(blocks, residual, jacobians)) return false;
    for (int a = 0; a < term.blocks; ++a) {
      const Eigen::Index rowBase = 3 * term.points[static_cast<std::size_t>(a)];
      for (int i = 0; i < 3; ++i) {
        double g = 0;
        for (int k = 0; k < rows; ++k) g += jacobian[a][k * 3 + i] * residual[k];
        rhs[rowBase + i] -= term.weight * g;
        for (int b = 0; b < term.blocks; ++b) {
          const Eigen::Index colBase = 3 * term.points[static_cast<std::size_t>(b)];
          for (int j = 0; j < 3; ++j) {
            double h = 0;
            for (int k = 0; k < rows; ++k) h += jacobian[a][k * 3 + i] * jacobian[b][k * 3 + j];
            if (h != 0) entries.emplace_back(rowBase + i, colBase + j, term.weight * h);
          }
        }
      }
    }
  }
  Eigen::SparseMatrix<double> normal(unknowns, unknowns);
  normal.setFromTriplets(entries.begin(), entries.end());
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(normal);
  if (solver.info() != Eigen::Success) return false;
  const Eigen::VectorXd step = solver.solve(rhs);
  if (solver.info() != Eigen::Success || !step.allFinite()) return false;
  for (std::size_t i = 0; i < params.size(); ++i)
    for (std::size_t k = 0; k < 3; ++k) params[i][k] += step[static_cast<Eigen::Index>(3 * i + k)];
  return true;
}

// Signed angle from a to b in (-pi, pi].
double angleDelta(double a, double b) {
  double d = std::fmod(b - a, kTwoPi);
  if (d > kPi) d -= kTwoPi;
  if (d <= -kPi) d += kTwoPi;
  return d;
}

// Uniform arc-length resampling of the polyline (closed: including the closing segment). With
// `trust` (one value per point), `sampleTrust` gets each sample's: the lower of its segment's
// ends (a segment to a slipped point is as far off as that point, most of its way).
std::vector<Vec2> resampleByArcLength(std::span<const Vec2> stroke, bool closed, int count,
                                      double totalLength, std::span<const double> trust = {},
                                      std::vector<double>* sampleTrust = nullptr) {
  std::vector<Vec2> out;
  out.reserve(count);
  const bool trusted = sampleTrust && trust.size() == stroke.size();
  if (trusted) sampleTrust->clear();
  const std::size_t segments = closed ? stroke.size() : stroke.size() - 1;
  const double step = totalLength / (closed ? count : std::max(count - 1, 1));
  double nextAt = 0;
  double walked = 0;
  for (std::size_t i = 0; i < segments && static_cast<int>(out.size()) < count; ++i) {
    const Vec2 a = stroke[i];
    const Vec2 b = stroke[(i + 1) % stroke.size()];
    const double len = glm::distance(a, b);
    while (nextAt <= walked + len && static_cast<int>(out.size()) < count) {
      const double t = std::clamp(len > 0 ? (nextAt - walked) / len : 0.0, 0.0, 1.0);
      out.push_back(a + (b - a) * t);
      if (trusted) sampleTrust->push_back(std::min(trust[i], trust[(i + 1) % stroke.size()]));
      nextAt += step;
    }
    walked += len;
  }
  if (!closed && static_cast<int>(out.size()) < count) {
    out.push_back(stroke.back());
    if (trusted) sampleTrust->push_back(trust.back());
  }
  return out;
}

double medianOf(std::vector<double>& v) {
  if (v.size() == 8) {
    // The stray test's windows: a branch-free sorting network (Batcher's odd-even merge sort,
    // 19 compare-exchanges) is several times quicker than nth_element here, same median.
    static constexpr int kNetwork[19][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3}, {4, 6},
                                            {5, 7}, {1, 2}, {5, 6}, {0, 4}, {1, 5}, {2, 6}, {3, 7},
                                            {2, 4}, {3, 5}, {1, 2}, {3, 4}, {5, 6}};
    double* x = v.data();
    for (const auto& [i, j] : kNetwork) {
      const double lo = std::min(x[i], x[j]);
      x[j] = std::max(x[i], x[j]);
      x[i] = lo;
    }
    return 0.5 * (x[3] + x[4]);
  }
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2) return *mid;
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

// The least-squares line through (x_k, y_k), at x = 0, its slope shrunk as when each x is off
// by xNoise (ridge: S_xx + count xNoise^2): the mean when the x hardly differ.
double lineThroughAtZero(const std::vector<double>& x, const std::vector<double>& y,
                         double xNoise) {
  const double count = static_cast<double>(x.size());
  double meanX = 0, meanY = 0;
  for (std::size_t k = 0; k < x.size(); ++k) meanX += x[k], meanY += y[k];
  meanX /= count;
  meanY /= count;
  double sxx = 0, sxy = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    sxx += (x[k] - meanX) * (x[k] - meanX);
    sxy += (x[k] - meanX) * (y[k] - meanY);
  }
  const double ridge = sxx + count * xNoise * xNoise;
  if (!(ridge > 1e-18)) return meanY;
  return meanY - meanX * sxy / ridge;
}

// What the stroke says about itself (fit.h, "Stray points" and "Star shape"): the points whose
// radius is far from the median radius of their stroke neighbours, measured in the
// neighbourhood's own scale, and the hand's jitter from how far the other points are from it.
struct StrokeAnalysis {
  std::vector<int> stray;  // ascending
  double jitter = 0;
  // Per input point, how much its data counts (fit.h, "Trust"): Tukey's biweight of its
  // deviation over the drop threshold, 1 on the curve, 0 where it would be dropped.
  std::vector<double> trust;
};

// The median of 8 neighbours of Gaussian noise sigma is itself off by sigma sqrt(pi / 16): a
// point's deviation from it has a standard deviation of sigma sqrt(1 + pi / 16).
const double kDeviationToSigma = 1.0 / std::sqrt(1.0 + kPi / (4.0 * kStrayHalfWindow));

StrokeAnalysis analyseStroke(std::span<const Vec2> stroke, bool closed) {
  const std::size_t n = stroke.size();
  StrokeAnalysis out;
  if (n < kStrayMinPoints) return out;
  std::vector<double> radius(n), radialStep(n, 0);
  for (std::size_t i = 0; i < n; ++i) radius[i] = glm::length(stroke[i]);
  // radialStep[i]: how far the radius moves from point i to point i + 1 (the closing segment
  // last, when closed); moving: the lengths of the steps that move at all.
  std::vector<double> moving;
  for (std::size_t i = 0; i + 1 < n || (closed && i < n); ++i) {
    radialStep[i] = std::abs(radius[(i + 1) % n] - radius[i]);
    const double step = glm::distance(stroke[i], stroke[(i + 1) % n]);
    if (step > 0) moving.push_back(step);
  }
  const auto h = static_cast<std::ptrdiff_t>(kStrayHalfWindow);
  const auto size = static_cast<std::ptrdiff_t>(n);
  // Each point's deviation from its neighbours' median radius, and the window's own scale.
  std::vector<double> deviation(n), localScale(n), radii, steps, spread;
  for (std::ptrdiff_t i = 0; i < size; ++i) {
    // The window: h points each side, wrapping when closed, shifted inward at an open end.
    const std::ptrdiff_t first =
        closed ? i - h : std::clamp<std::ptrdiff_t>(i - h, 0, size - 1 - 2 * h);
    radii.clear();
    steps.clear();
    for (std::ptrdiff_t k = first; k <= first + 2 * h; ++k) {
      const auto j = static_cast<std::size_t>((k % size + size) % size);
      if (k < first + 2 * h) steps.push_back(radialStep[j]);
      if (static_cast<std::ptrdiff_t>(j) != i) radii.push_back(radius[j]);
    }
    const double centre = medianOf(radii);
    spread.clear();
    for (double r : radii) spread.push_back(std::abs(r - centre));
    const auto at = static_cast<std::size_t>(i);
    deviation[at] = std::abs(radius[at] - centre);
    localScale[at] = std::max(kMadToSigma * medianOf(spread), medianOf(steps));
  }
  // The stroke's jitter, and a floor under every window's scale: the jitter (a window of 8 can
  // look calmer than the hand is) and half the median moving step (a clean stroke has neither
  // jitter nor spread, and round-off must not read as a slip).
  std::vector<double> all = deviation;
  const double jitter = kMadToSigma * kDeviationToSigma * medianOf(all);
  const double floor = std::max(jitter, 0.5 * (moving.empty() ? 0 : medianOf(moving)));
  std::vector<double> kept;
  for (std::size_t i = 0; i < n; ++i) {
    if (deviation[i] > kStrayThreshold * std::max(localScale[i], floor))
      out.stray.push_back(static_cast<int>(i));
    else
      kept.push_back(deviation[i]);
  }
  if (!kept.empty()) out.jitter = kMadToSigma * kDeviationToSigma * medianOf(kept);
  // Trust (fit.h): how far each point lies from where either side of the stroke, continued as a
  // line in the angle, puts it. A corner's tip lies on both sides' lines; a slip on neither.
  const double trustScale = kTrustCutoff * kSideLineSpread * std::max(out.jitter, floor);
  out.trust.assign(n, 1.0);
  std::vector<bool> dropped(n, false);
  for (const int i : out.stray) dropped[static_cast<std::size_t>(i)] = true;
  std::vector<double> offsets, values;
  for (std::ptrdiff_t i = 0; i < size; ++i) {
    // A point close to its neighbours' median is no slip worth weighing down (a slip is as far
    // from that median as from the side lines): it keeps weight 1 without the lines.
    if (deviation[static_cast<std::size_t>(i)] <= kTrustFlat * trustScale) continue;
    const Vec2 p = stroke[static_cast<std::size_t>(i)];
    // The jitter across the stroke moves the neighbours' angles by about jitter / r.
    const double angleNoise = out.jitter / std::max(radius[static_cast<std::size_t>(i)], 1e-9);
    double nearest = kInfinity;
    for (const int side : {-1, 1}) {
      offsets.clear();
      values.clear();
      // The h nearest points on this side that are not dropped (looking at most 2h away).
      for (std::ptrdiff_t k = 1; k <= 2 * h && static_cast<std::ptrdiff_t>(values.size()) < h;
           ++k) {
        const std::ptrdiff_t at = i + side * k;
        if (!closed && (at < 0 || at >= size)) break;
        const auto j = static_cast<std::size_t>((at % size + size) % size);
        if (dropped[j]) continue;
        // The angle from point i to point j by its sine (the cross product over the radii),
        // which is the angle to 0.2% for neighbours a tenth of a radian apart or less, with no
        // atan2 per neighbour; atan2 where they are a quarter turn or more apart.
        const Vec2 q = stroke[j];
        const double cross = p.x * q.y - p.y * q.x, dot = p.x * q.x + p.y * q.y;
        const double offset =
            dot > 0 ? cross / std::max(radius[static_cast<std::size_t>(i)] * radius[j], 1e-300)
                    : std::atan2(cross, dot);
        offsets.push_back(offset);
        values.push_back(radius[j]);
      }
      if (offsets.size() < 2) continue;
      nearest = std::min(nearest, std::abs(radius[static_cast<std::size_t>(i)] -
                                           lineThroughAtZero(offsets, values, angleNoise)));
    }
    if (nearest == kInfinity) continue;
    const double u = nearest / trustScale;
    // Flat up to kTrustFlat (most clean points keep weight 1, so a clean stroke's problem is
    // the one it was), then the biweight's shoulder down to 0 at u = 1.
    const double v = (u - kTrustFlat) / (1 - kTrustFlat);
    out.trust[static_cast<std::size_t>(i)] = u <= kTrustFlat ? 1
                                             : v < 1         ? (1 - v * v) * (1 - v * v)
                                                             : 0;
  }
  return out;
}

// Adds the bins whose centre lies in the half-open sweep [start, start + sweep) (unwrapped
// angles; a sweep over 2 pi counts its bins more than once).
void addSweep(std::vector<int>& hits, double start, double sweep) {
  const double binWidth = kTwoPi / kCoverageBins;
  start = wrapAngle(start);
  const int first = static_cast<int>(std::ceil(start / binWidth - 0.5));
  for (int bin = first;; ++bin) {
    const double centre = (bin + 0.5) * binWidth;
    if (centre >= start + sweep) break;
    ++hits[((bin % kCoverageBins) + kCoverageBins) % kCoverageBins];
  }
}

// Angular coverage of the polyline, after its reversals of angle smaller than the jitter allows
// are ignored (fit.h, "Star shape"): the unwrapped angle is followed with hysteresis, and each
// sweep between two accepted reversals covers its bins once.
AngularCoverage coverageOf(std::span<const Vec2> pts, bool closed, double jitter) {
  std::vector<int> hits(kCoverageBins, 0);
  // Unwrapped angle of each point off the centre, and how far back it may go as jitter.
  double unwrapped = 0, previous = 0;
  bool started = false;
  bool moving = false;  // a direction has been taken
  int direction = 0;
  double pivot = 0, extreme = 0, low = 0, high = 0;
  const std::size_t count = closed ? pts.size() + 1 : pts.size();
  for (std::size_t i = 0; i < count; ++i) {
    const Vec2 p = pts[i % pts.size()];
    const double r = glm::length(p);
    if (r < kCentreRadius) continue;
    const double a = std::atan2(p.y, p.x);
    const double tolerance = std::min(kFoldJitters * jitter / r, kMaxFoldTolerance);
    if (!started) {
      started = true;
      unwrapped = pivot = low = high = wrapAngle(a);
      previous = a;
      continue;
    }
    unwrapped += angleDelta(previous, a);
    previous = a;
    if (!moving) {
      low = std::min(low, unwrapped);
      high = std::max(high, unwrapped);
      if (high - low > tolerance) {
        moving = true;
        direction = unwrapped == high ? 1 : -1;
        pivot = direction > 0 ? low : high;
        extreme = unwrapped;
      }
      continue;
    }
    if (direction * (unwrapped - extreme) >= 0) {
      extreme = unwrapped;
    } else if (direction * (extreme - unwrapped) > tolerance) {
      addSweep(hits, std::min(pivot, extreme), std::abs(extreme - pivot));
      pivot = extreme;
      extreme = unwrapped;
      direction = -direction;
    }
  }
  if (moving) addSweep(hits, std::min(pivot, extreme), std::abs(extreme - pivot));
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

std::string countOf(int count, const char* one, const char* many) {
  return std::to_string(count) + " " + (count == 1 ? one : many);
}

// How far the target stroke's first and last samples in the arc lie from the current curve:
// the miss of the sample nearest each end of the arc, within the join.
struct ArcJoinMiss {
  double begin = 0, end = 0;
  double beginDistance = kTwoPi, endDistance = kTwoPi;
  void see(bool nearBegin, double distance, double offset) {
    double& best = nearBegin ? beginDistance : endDistance;
    if (distance >= best) return;
    best = distance;
    (nearBegin ? begin : end) = offset;
  }
};

std::string formatPlaneUnits(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", value);
  return text;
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

AngularCoverage angularCoverage(std::span<const Vec2> stroke, bool closed, double jitter) {
  if (stroke.size() < 2) return {};
  return coverageOf(stroke, closed, std::isfinite(jitter) ? std::max(jitter, 0.0) : 0.0);
}

double strokeJitter(std::span<const Vec2> stroke, bool closed) {
  return analyseStroke(stroke, closed).jitter;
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

  FitReport report;
  report.inputPoints = static_cast<int>(stroke.size());

  // Stray points leave before anything is measured or resampled (fit.h, "Stray points").
  StrokeAnalysis analysis;
  if (options.cleanStroke) analysis = analyseStroke(stroke, closed);
  // A stroke is never dropped down to fewer points than a fit needs (nor distrusted).
  if (analysis.stray.size() + 3 > stroke.size()) {
    analysis.stray.clear();
    analysis.trust.clear();
  }
  const std::vector<int>& stray = analysis.stray;
  std::vector<Vec2> kept;
  std::vector<double> keptTrust;
  if (!stray.empty()) {
    kept.reserve(stroke.size() - stray.size());
    keptTrust.reserve(stroke.size() - stray.size());
    std::size_t next = 0;
    for (std::size_t i = 0; i < stroke.size(); ++i) {
      if (next < stray.size() && static_cast<std::size_t>(stray[next]) == i) {
        ++next;
        continue;
      }
      kept.push_back(stroke[i]);
      keptTrust.push_back(analysis.trust[i]);
    }
    const std::size_t keptSegments = closed ? kept.size() : kept.size() - 1;
    totalLength = 0;
    for (std::size_t i = 0; i < keptSegments; ++i)
      totalLength += glm::distance(kept[i], kept[(i + 1) % kept.size()]);
    report.dropped = static_cast<int>(stray.size());
    report.droppedPoints.assign(
        stray.begin(),
        stray.begin() + static_cast<std::ptrdiff_t>(std::min(stray.size(), kMaxReportedDrops)));
  }
  const std::span<const Vec2> clean = stray.empty() ? stroke : std::span<const Vec2>(kept);

  report.jitter = analysis.jitter;
  const AngularCoverage coverage = coverageOf(clean, closed, report.jitter);
  report.starShaped = coverage.once;
  report.coverage = coverage.atLeastOnce;
  report.overlap = coverage.moreThanOnce;

  std::vector<double> sampleTrust;
  const std::vector<Vec2> resampledStroke = resampleByArcLength(
      clean, closed, options.maxSamples, totalLength,
      stray.empty() ? std::span<const double>(analysis.trust) : keptTrust, &sampleTrust);

  std::vector<PolarSample> samples;
  samples.reserve(resampledStroke.size());
  int insideMinimum = 0, beyondMaximum = 0;
  const std::size_t resampled = resampledStroke.size();
  for (std::size_t k = 0; k < resampled; ++k) {
    const Vec2 p = resampledStroke[k];
    const double r = glm::length(p);
    if (r < kCentreRadius) continue;
    const double theta = wrapAngle(std::atan2(p.y, p.x));
    if (arc && !arc->contains(theta)) continue;
    insideMinimum += r < kMinCurveRadius;
    beyondMaximum += r > kMaxCurveRadius;
    double weight = 1;
    if (options.cleanStroke) {
      // The share of the sample's stretch of stroke that turns about the centre (fit.h).
      const Vec2 a = resampledStroke[k > 0 ? k - 1 : (closed ? resampled - 1 : k)];
      const Vec2 b = resampledStroke[k + 1 < resampled ? k + 1 : (closed ? 0 : k)];
      const double along = glm::distance(a, b);
      if (along > 0 && glm::length(a) >= kCentreRadius && glm::length(b) >= kCentreRadius)
        weight =
            std::clamp(r * std::abs(angleDelta(std::atan2(a.y, a.x), std::atan2(b.y, b.x))) / along,
                       kMinAngularWeight, 1.0);
    }
    if (!sampleTrust.empty()) weight *= sampleTrust[k];
    samples.push_back({theta, std::clamp(r, kMinCurveRadius, kMaxCurveRadius), weight});
  }
  if (arc && arc->length() < kTwoPi) {
    // The stroke's ends join the curve kept outside the arc (fit.h, "Partial re-fit").
    const double join = std::min(kArcJoinShare * arc->length(), kMaxArcJoin);
    ArcJoinMiss miss;
    for (PolarSample& s : samples) {
      const double fromBegin = wrapAngle(s.theta - arc->begin);
      const double toEnd = wrapAngle(arc->end - s.theta);
      const bool nearBegin = fromBegin <= toEnd;
      const double u = std::min(fromBegin, toEnd) / join;
      if (u >= 1) continue;
      const double keptRadius = evaluateCurve(angles, current, s.theta).radius;
      miss.see(nearBegin, std::min(fromBegin, toEnd), std::abs(s.radius - keptRadius));
      const double fade = u * u * (3 - 2 * u);  // smoothstep: C1 at both ends of the join
      s.radius = keptRadius + (s.radius - keptRadius) * fade;
    }
    const double noted = std::max(kArcJoinNoteMiss, 3 * report.jitter);
    if (miss.begin > noted || miss.end > noted)
      report.notes.push_back(
          "joined the stroke's ends smoothly to the curve outside the arc (it "
          "missed the curve by " +
          formatPlaneUnits(miss.begin) + " at the arc's start and " + formatPlaneUnits(miss.end) +
          " at its end)");
  }
  {
    // Mean weight 1: the regularisers keep their strength against the data.
    double sum = 0;
    for (const PolarSample& s : samples) sum += s.weight;
    if (sum > 0)
      for (PolarSample& s : samples) s.weight *= static_cast<double>(samples.size()) / sum;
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
    // Start from the current curve (a partial re-fit, or a whole one without the linear start),
    // or from the mean radius near each control point.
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
      if (arc || (!options.linearStart && !current.empty())) {
        params[i] = {current[i].radius, current[i].tangentLeft, current[i].tangentRight};
      } else {
        params[i] = {count[i] > 0 ? sum[i] / count[i] : median, 0, 0};
      }
      params[i][0] = std::clamp(params[i][0], kMinCurveRadius, kMaxCurveRadius);
      params[i][1] = std::clamp(params[i][1], -kMaxCurveTangent, kMaxCurveTangent);
      params[i][2] = std::clamp(params[i][2], -kMaxCurveTangent, kMaxCurveTangent);
    }
  }

  // The cost and loss functions are this function's (declared before the problem, so they
  // outlive it), each sample's in one allocation for all: a fit of 1,000 samples made 2,000 heap
  // allocations of a few dozen bytes here, about a tenth of its time.
  const auto cauchy = std::make_unique<ceres::CauchyLoss>(options.lossScale);
  std::vector<std::optional<SampleResidual>> sampleCosts(samples.size());
  std::vector<std::optional<ceres::ScaledLoss>> scaledLosses(samples.size());
  std::vector<std::unique_ptr<ceres::CostFunction>> regularisers;
  regularisers.reserve(2 * static_cast<std::size_t>(n));
  ceres::Problem::Options problemOptions;
  problemOptions.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problemOptions.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problemOptions);
  const bool uniform = anglesAreUniform(angles);
  std::vector<LinearTerm> terms;  // what the linear start sums
  terms.reserve(samples.size() + 2 * static_cast<std::size_t>(n));
  // Cauchy's loss: stray points pull little, and a linear model keeps it well conditioned.
  // Weighted samples get it scaled by their weight.
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const PolarSample& s = samples[k];
    const CurveSegment seg = locateSegment(angles, s.theta, uniform);
    SampleResidual* cost = &sampleCosts[k].emplace(seg.t, seg.length, s.radius);
    terms.push_back({cost, {seg.index, (seg.index + 1) % n, 0}, 2, s.weight});
    ceres::LossFunction* loss = cauchy.get();
    if (s.weight != 1)
      loss = &scaledLosses[k].emplace(cauchy.get(), s.weight, ceres::DO_NOT_TAKE_OWNERSHIP);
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
    auto* continuity = new ceres::AutoDiffCostFunction<ContinuityResidual, 1, 3>(
        new ContinuityResidual{options.continuityWeight * density});
    regularisers.emplace_back(continuity);
    problem.AddResidualBlock(continuity, nullptr, params[i].data());
    terms.push_back({continuity, {i, 0, 0}, 1, 1.0});
    auto* smoothness = new ceres::AutoDiffCostFunction<SmoothnessResidual, 3, 3, 3, 3>(
        new SmoothnessResidual{options.smoothnessWeight * density, interval(prev), interval(i)});
    regularisers.emplace_back(smoothness);
    problem.AddResidualBlock(smoothness, nullptr, params[prev].data(), params[i].data(),
                             params[next].data());
    terms.push_back({smoothness, {prev, i, next}, 3, 1.0});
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

  if (!arc && options.linearStart && moveToLinearMinimum(terms, params)) {
    for (auto& p : params) {
      p[0] = std::clamp(p[0], kMinCurveRadius, kMaxCurveRadius);
      p[1] = std::clamp(p[1], -kMaxCurveTangent, kMaxCurveTangent);
      p[2] = std::clamp(p[2], -kMaxCurveTangent, kMaxCurveTangent);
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
  // Every clamp is said: samples held at a radius limit, and control points the bounds stopped.
  int atMinimum = 0, atMaximum = 0, atSlope = 0;
  for (int i = 0; i < n; ++i) {
    if (!free[i]) continue;
    const ControlPoint& p = result.curve.points[i];
    // Ceres stops at a bound to within round-off.
    atMinimum += p.radius <= kMinCurveRadius * (1 + 1e-9);
    atMaximum += p.radius >= kMaxCurveRadius * (1 - 1e-9);
    atSlope += std::max(std::abs(p.tangentLeft), std::abs(p.tangentRight)) >=
               kMaxCurveTangent * (1 - 1e-9);
  }
  const auto clampNote = [&](const char* limit, int strokePoints, const char* where, int controls) {
    if (strokePoints == 0 && controls == 0) return;
    std::string note = std::string("held at the ") + limit + ":";
    if (strokePoints > 0)
      note += " " +
              percent(static_cast<double>(strokePoints) / static_cast<double>(samples.size())) +
              " of the stroke lies " + where;
    if (strokePoints > 0 && controls > 0) note += ";";
    if (controls > 0) note += " " + countOf(controls, "control point", "control points") + " at it";
    report.notes.push_back(std::move(note));
  };
  clampNote("minimum radius 0.001", insideMinimum, "closer to the centre", atMinimum);
  clampNote("maximum radius 2", beyondMaximum, "beyond it", atMaximum);
  clampNote("maximum slope 50 (d rho / d theta)", 0, "", atSlope);
  if (report.dropped > 0) {
    std::string note = "dropped " + countOf(report.dropped, "stray point", "stray points") +
                       " far from " + (report.dropped == 1 ? "its" : "their") +
                       " neighbours (point" + (report.dropped == 1 ? " " : "s ");
    for (std::size_t k = 0; k < std::min<std::size_t>(stray.size(), 5); ++k)
      note += (k ? ", " : "") + std::to_string(stray[k]);
    note += stray.size() > 5 ? ", ...)" : ")";
    report.notes.push_back(std::move(note));
  }
  result.report = std::move(report);
  return result;
}

}  // namespace glint
