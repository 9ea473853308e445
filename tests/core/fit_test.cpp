#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "glint/core/fit.h"

namespace glint {
namespace {

template <typename RadiusOf>
std::vector<Vec2> polarStroke(int count, RadiusOf radiusOf, double noise = 0, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, noise > 0 ? noise : 1);
  std::vector<Vec2> pts;
  for (int i = 0; i < count; ++i) {
    const double t = kTwoPi * i / count;
    const double r = radiusOf(t) + (noise > 0 ? n(rng) : 0.0);
    pts.push_back({r * std::cos(t), r * std::sin(t)});
  }
  return pts;
}

double trefoil(double t) {
  return 0.3 * (0.62 + 0.38 * std::cos(3 * t));
}

void expectFiniteCurve(const PolarCurve& c) {
  for (const ControlPoint& p : c.points) {
    EXPECT_TRUE(std::isfinite(p.radius) && std::isfinite(p.tangentLeft) &&
                std::isfinite(p.tangentRight));
    EXPECT_GE(p.radius, kMinCurveRadius);
    EXPECT_LE(p.radius, kMaxCurveRadius);
  }
}

double maxErrorAgainst(const PolarCurve& c, double (*truth)(double)) {
  double e = 0;
  for (int i = 0; i < 1000; ++i) {
    const double t = kTwoPi * i / 1000;
    e = std::max(e, std::abs(evaluateCurve(c.angles, c.points, t).radius - truth(t)));
  }
  return e;
}

TEST(Fit, CircleIsExact) {
  auto fit =
      fitCurve(polarStroke(500, [](double) { return 0.25; }), FitOptions{.controlPoints = 12});
  ASSERT_TRUE(fit.ok()) << fit.error();
  for (const ControlPoint& p : fit->curve.points) EXPECT_NEAR(p.radius, 0.25, 2e-4);
  EXPECT_LT(fit->report.rms, 2e-4);
  EXPECT_NEAR(fit->report.starShaped, 1.0, 1e-9);
  EXPECT_TRUE(fit->report.notes.empty());
}

TEST(Fit, TrefoilAtTheDefaultSize) {
  FitOptions options;  // 60 control points, 1000 samples
  auto fit = fitCurve(polarStroke(2000, trefoil), options);
  ASSERT_TRUE(fit.ok()) << fit.error();
  EXPECT_EQ(fit->curve.points.size(), 60u);
  EXPECT_LT(maxErrorAgainst(fit->curve, trefoil), 2e-3);
  EXPECT_EQ(fit->report.samples, 1000);
  EXPECT_GT(fit->report.iterations, 0);
  EXPECT_GT(fit->report.solveMs, 0.0);
}

// A whole fit starts at the least-squares minimum of its (linear) residuals (fit.h, "Start"), so
// Ceres has only the loss and the bounds left to settle: a clean or jittery stroke converges in
// one or two iterations (four or five from the mean radius), to the curve a long solve finds.
TEST(Fit, StartsAtTheLeastSquaresMinimum) {
  struct Case {
    const char* name;
    std::vector<Vec2> stroke;
    double (*truth)(double);
  };
  const std::vector<Case> cases = {
      {"trefoil", polarStroke(3001, trefoil), trefoil},
      {"circle", polarStroke(3001, [](double) { return 0.3; }), [](double) { return 0.3; }},
      {"jittery trefoil", polarStroke(3001, trefoil, 0.003, 7), trefoil},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    auto fit = fitCurve(c.stroke, FitOptions{});
    ASSERT_TRUE(fit.ok()) << fit.error();
    EXPECT_TRUE(fit->report.converged);
    EXPECT_LE(fit->report.iterations, 2);
    // The same curve as a solve that starts from a circle and runs up to 200 iterations: within
    // a hundredth of the hand's jitter (both stop at Ceres' function tolerance), and as close to
    // the true shape.
    FitOptions reference;
    reference.linearStart = false;
    reference.maxIterations = 200;
    const PolarCurve circle{uniformAngles(60),
                            std::vector<ControlPoint>(60, ControlPoint{0.25, 0, 0})};
    auto slow = fitCurve(c.stroke, circle.angles, circle.points, std::nullopt, reference);
    ASSERT_TRUE(slow.ok()) << slow.error();
    double differs = 0;
    for (int i = 0; i < 1000; ++i) {
      const double t = kTwoPi * i / 1000;
      differs = std::max(differs,
                         std::abs(evaluateCurve(fit->curve.angles, fit->curve.points, t).radius -
                                  evaluateCurve(slow->curve.angles, slow->curve.points, t).radius));
    }
    EXPECT_LT(differs, std::max(1e-5, fit->report.jitter / 100));
    EXPECT_LT(maxErrorAgainst(fit->curve, c.truth), 1.05 * maxErrorAgainst(slow->curve, c.truth));
  }
}

TEST(Fit, RobustLossIgnoresStrayPoints) {
  auto pts = polarStroke(400, [](double) { return 0.25; });
  // A slip of the pen: one point jumps out to radius 0.9 at angle pi/2 (control point 4 of 16).
  pts[100] = {0.0, 0.9};
  // Without stray-point detection, arc-length resampling turns the stray point into a spike
  // holding a third of the samples; the Cauchy loss still keeps it to the control points around
  // it, and the rest of the curve stays put.
  FitOptions lossOnly{.controlPoints = 16};
  lossOnly.cleanStroke = false;
  auto fit = fitCurve(pts, lossOnly);
  ASSERT_TRUE(fit.ok());
  int moved = 0;
  for (const ControlPoint& p : fit->curve.points) moved += std::abs(p.radius - 0.25) > 0.02;
  EXPECT_LE(moved, 3);
  for (int i : {0, 1, 2, 7, 8, 10, 12, 14})
    EXPECT_NEAR(fit->curve.points[i].radius, 0.25, 0.005) << i;
  EXPECT_EQ(fit->report.dropped, 0);
  // By default the point is dropped before resampling, and nothing moves.
  auto dropped = fitCurve(pts, FitOptions{.controlPoints = 16});
  ASSERT_TRUE(dropped.ok());
  EXPECT_EQ(dropped->report.droppedPoints, std::vector<int>{100});
  for (const ControlPoint& p : dropped->curve.points) EXPECT_NEAR(p.radius, 0.25, 2e-4);
}

TEST(Fit, TangentContinuityTermTamesNoiseAtSixtyPoints) {
  const auto noisy = polarStroke(2000, trefoil, 0.004, 9);
  FitOptions without;
  without.continuityWeight = 0;
  without.smoothnessWeight = 0;
  FitOptions with;
  auto a = fitCurve(noisy, without);
  auto b = fitCurve(noisy, with);
  ASSERT_TRUE(a.ok() && b.ok());
  auto corners = [](const PolarCurve& c) {
    double s = 0;
    for (const ControlPoint& p : c.points) s += std::abs(p.tangentLeft - p.tangentRight);
    return s;
  };
  EXPECT_LT(corners(b->curve), 0.5 * corners(a->curve));
  EXPECT_LE(maxErrorAgainst(b->curve, trefoil), maxErrorAgainst(a->curve, trefoil));
}

TEST(Fit, EverySolverFindsTheSameCurve) {
  const auto pts = polarStroke(1000, trefoil);
  std::vector<PolarCurve> curves;
  for (auto s : {FitLinearSolver::DenseQr, FitLinearSolver::DenseSchur,
                 FitLinearSolver::SparseNormalCholesky}) {
    FitOptions o{.controlPoints = 20};
    o.solver = s;
    auto fit = fitCurve(pts, o);
    ASSERT_TRUE(fit.ok()) << toString(s) << ": " << fit.error();
    curves.push_back(fit->curve);
  }
  for (std::size_t k = 1; k < curves.size(); ++k)
    for (std::size_t i = 0; i < curves[0].points.size(); ++i)
      EXPECT_NEAR(curves[k].points[i].radius, curves[0].points[i].radius, 1e-5);
}

TEST(Fit, PartialRefitChangesOnlyTheArc) {
  const auto angles = uniformAngles(24);
  const auto current = circlePoints(24, 0.2);
  // Target: a bump to radius 0.35 between 0.5 and 1.5 rad.
  std::vector<Vec2> target;
  for (int i = 0; i <= 100; ++i) {
    const double t = 0.5 + i / 100.0;
    target.push_back({0.35 * std::cos(t), 0.35 * std::sin(t)});
  }
  const AngleArc arc{0.5, 1.5};
  auto fit = fitCurve(target, angles, current, arc, FitOptions{});
  ASSERT_TRUE(fit.ok()) << fit.error();
  // The stroke misses the curve by 0.15 at both ends: it is joined over 0.25 rad at each end
  // (fit.h), so the arc's middle follows it and its ends climb from the kept curve.
  for (int i = 0; i < 24; ++i) {
    const double r = fit->curve.points[i].radius;
    if (!arc.contains(angles[i])) {
      EXPECT_EQ(fit->curve.points[i], current[i]) << i;
    } else if (angles[i] > 0.75 && angles[i] < 1.25) {
      EXPECT_NEAR(r, 0.35, 0.01) << i;
    } else {
      EXPECT_GT(r, 0.19) << i;
      EXPECT_LT(r, 0.36) << i;
    }
  }
}

// The largest |d'| and the range of d over [from, to], on a fine grid.
struct CurveRange {
  double min = 1e9, max = -1e9, maxSlope = 0;
};
CurveRange rangeOf(const PolarCurve& c, double from, double to) {
  CurveRange out;
  for (int k = 0; k <= 4000; ++k) {
    const CurveValue v = evaluateCurve(c.angles, c.points, from + (to - from) * k / 4000.0);
    out.min = std::min(out.min, v.radius);
    out.max = std::max(out.max, v.radius);
    out.maxSlope = std::max(out.maxSlope, std::abs(v.derivative));
  }
  return out;
}

bool hasNote(const FitReport& report, const std::string& words) {
  return std::any_of(report.notes.begin(), report.notes.end(),
                     [&](const std::string& n) { return n.find(words) != std::string::npos; });
}

TEST(Fit, PartialRefitJoinsAStrokeWhoseEndsMissTheCurve) {
  // The curve is a circle of radius 0.3 on 60 angles; the arc [0.5, 1.5] is re-sketched as an
  // arc of radius R, drawn over the arc, beyond it and short of it. Before the join each end was
  // a step one segment (0.105 rad) wide: |d'| 0.97 and an overshoot to 0.3636 for R = 0.36.
  const auto angles = uniformAngles(60);
  const auto current = circlePoints(60, 0.3);
  const AngleArc arc{0.5, 1.5};
  const double join = 0.25;  // a quarter of the arc (under 0.35 rad)
  for (const double radius : {0.36, 0.25, 0.45}) {
    for (const auto& [from, to] : {std::pair{0.5, 1.5}, {0.3, 1.7}, {0.52, 1.48}}) {
      std::vector<Vec2> target;
      for (int i = 0; i <= 200; ++i) {
        const double t = from + (to - from) * i / 200.0;
        target.push_back({radius * std::cos(t), radius * std::sin(t)});
      }
      auto fit = fitCurve(target, angles, current, arc, FitOptions{});
      ASSERT_TRUE(fit.ok()) << fit.error();
      const double miss = std::abs(radius - 0.3);
      const CurveRange r = rangeOf(fit->curve, 0.3, 1.7);
      SCOPED_TRACE("R " + std::to_string(radius) + ", stroke from " + std::to_string(from));
      // No spike: the curve stays between the kept curve and the stroke, and its slope is the
      // join's, 1.5 miss / w at most (10% for the fit's smoothing). The segment across the arc's
      // end has samples on its inner part only: it may dip by up to 2% of the miss (1.3% here;
      // before the join the overshoot was 6%).
      EXPECT_GE(r.min, std::min(radius, 0.3) - 0.02 * miss);
      EXPECT_LE(r.max, std::max(radius, 0.3) + 0.02 * miss);
      EXPECT_LE(r.maxSlope, 1.1 * 1.5 * miss / join);
      // The middle of the arc follows the stroke; outside it nothing moved.
      EXPECT_NEAR(evaluateCurve(angles, fit->curve.points, 1.0).radius, radius, 1e-3);
      for (int i = 0; i < 60; ++i)
        if (!arc.contains(angles[i])) EXPECT_EQ(fit->curve.points[i], current[i]) << i;
      EXPECT_TRUE(hasNote(fit->report, "joined the stroke's ends smoothly"));
    }
  }
}

TEST(Fit, PartialRefitOfAStrokeThatMeetsTheCurveNeedsNoJoin) {
  // A bump that starts and ends on the curve: nothing to join, no note, and it is followed.
  const auto angles = uniformAngles(60);
  const auto current = circlePoints(60, 0.3);
  const auto bump = [](double t) { return 0.3 + 0.08 * std::pow(std::sin(kPi * (t - 0.5)), 2); };
  std::vector<Vec2> target;
  for (int i = 0; i <= 200; ++i) {
    const double t = 0.5 + i / 200.0;
    target.push_back({bump(t) * std::cos(t), bump(t) * std::sin(t)});
  }
  auto fit = fitCurve(target, angles, current, AngleArc{0.5, 1.5}, FitOptions{});
  ASSERT_TRUE(fit.ok()) << fit.error();
  EXPECT_FALSE(hasNote(fit->report, "joined"));
  EXPECT_NEAR(evaluateCurve(angles, fit->curve.points, 1.0).radius, bump(1.0), 1e-3);
  EXPECT_LT(rangeOf(fit->curve, 0.3, 1.7).max, 0.3801);
}

TEST(Fit, PartialRefitAcrossTheSeam) {
  const auto angles = uniformAngles(24);
  const auto current = circlePoints(24, 0.2);
  std::vector<Vec2> target;
  for (int i = 0; i <= 60; ++i) {
    const double t = -0.6 + 1.2 * i / 60.0;
    target.push_back({0.1 * std::cos(t), 0.1 * std::sin(t)});
  }
  const AngleArc arc{kTwoPi - 0.6, 0.6};
  auto fit = fitCurve(target, angles, current, arc, FitOptions{});
  ASSERT_TRUE(fit.ok()) << fit.error();
  EXPECT_LT(fit->curve.points[0].radius, 0.13);
  EXPECT_EQ(fit->curve.points[12], current[12]);
}

// ---- hard strokes: each gives a clear error or a finite curve, never NaN or a hang ----------

TEST(FitHardStrokes, FewerThanThreePoints) {
  for (std::size_t n : {0u, 1u, 2u}) {
    std::vector<Vec2> pts(n, Vec2(0.1, 0.2));
    auto fit = fitCurve(pts, FitOptions{});
    ASSERT_FALSE(fit.ok());
    EXPECT_EQ(fit.problems()[0].pointer, "/points");
  }
}

TEST(FitHardStrokes, AllPointsEqual) {
  auto fit = fitCurve(std::vector<Vec2>(50, Vec2(0.2, 0.1)), FitOptions{});
  ASSERT_FALSE(fit.ok());
  EXPECT_NE(fit.error().find("equal"), std::string::npos);
}

TEST(FitHardStrokes, PointsOnTheCentre) {
  auto fit = fitCurve(std::vector<Vec2>(50, Vec2(0, 0)), FitOptions{});
  ASSERT_FALSE(fit.ok());
  // Tiny scribbles around the centre: still a (tiny) finite curve.
  auto tiny = fitCurve(polarStroke(100, [](double) { return 1e-5; }), FitOptions{});
  ASSERT_TRUE(tiny.ok()) << tiny.error();
  expectFiniteCurve(tiny->curve);
}

TEST(FitHardStrokes, StraightLineThroughTheCentre) {
  std::vector<Vec2> line;
  for (int i = 0; i <= 100; ++i)
    line.push_back({-0.3 + 0.6 * i / 100.0, 0.1 * (-0.3 + 0.6 * i / 100.0)});
  FitOptions o;
  o.closed = false;
  auto fit = fitCurve(line, o);
  ASSERT_TRUE(fit.ok()) << fit.error();
  expectFiniteCurve(fit->curve);
  // The segment that crosses the centre sweeps half a turn; nothing else adds coverage.
  EXPECT_LE(fit->report.coverage, 0.55);
  EXPECT_FALSE(fit->report.notes.empty());
}

TEST(FitHardStrokes, OpenStrokeCoveringHalfTheAngles) {
  std::vector<Vec2> half;
  for (int i = 0; i <= 200; ++i) {
    const double t = kPi * i / 200;
    half.push_back({0.25 * std::cos(t), 0.25 * std::sin(t)});
  }
  FitOptions o;
  o.closed = false;
  auto fit = fitCurve(half, o);
  ASSERT_TRUE(fit.ok()) << fit.error();
  expectFiniteCurve(fit->curve);
  EXPECT_NEAR(fit->report.coverage, 0.5, 0.02);
  EXPECT_NEAR(fit->report.starShaped, 0.5, 0.02);
  // The uncovered half is filled smoothly: near the drawn radius, not collapsed.
  const double filled = evaluateCurve(fit->curve.angles, fit->curve.points, 1.5 * kPi).radius;
  EXPECT_GT(filled, 0.1);
  EXPECT_LT(filled, 0.4);
}

TEST(FitHardStrokes, Spiral) {
  std::vector<Vec2> spiral;
  for (int i = 0; i < 1000; ++i) {
    const double t = 3 * kTwoPi * i / 1000;  // three turns
    const double r = 0.05 + 0.3 * i / 1000;
    spiral.push_back({r * std::cos(t), r * std::sin(t)});
  }
  auto fit = fitCurve(spiral, FitOptions{});
  ASSERT_TRUE(fit.ok()) << fit.error();
  expectFiniteCurve(fit->curve);
  EXPECT_GT(fit->report.overlap, 0.9);
  EXPECT_LT(fit->report.starShaped, 0.1);
}

TEST(FitHardStrokes, FigureEight) {
  std::vector<Vec2> eight;
  for (int i = 0; i < 800; ++i) {
    const double t = kTwoPi * i / 800;
    eight.push_back({0.3 * std::sin(t), 0.15 * std::sin(2 * t) + 0.01});
  }
  auto fit = fitCurve(eight, FitOptions{});
  ASSERT_TRUE(fit.ok()) << fit.error();
  expectFiniteCurve(fit->curve);
  EXPECT_LT(fit->report.starShaped, 0.9);
}

TEST(FitHardStrokes, NonStarShapedC) {
  // A "C": an outer arc, then back along an inner arc, open on the right.
  std::vector<Vec2> c;
  for (int i = 0; i <= 200; ++i) {
    const double t = 0.6 + (kTwoPi - 1.2) * i / 200;
    c.push_back({0.3 * std::cos(t), 0.3 * std::sin(t)});
  }
  for (int i = 200; i >= 0; --i) {
    const double t = 0.6 + (kTwoPi - 1.2) * i / 200;
    c.push_back({0.2 * std::cos(t), 0.2 * std::sin(t)});
  }
  auto fit = fitCurve(c, FitOptions{});
  ASSERT_TRUE(fit.ok()) << fit.error();
  expectFiniteCurve(fit->curve);
  EXPECT_GT(fit->report.overlap, 0.7);
  ASSERT_FALSE(fit->report.notes.empty());
  EXPECT_NE(fit->report.notes[0].find("not star-shaped"), std::string::npos);
}

TEST(FitHardStrokes, AMillionPointsAreDownsampled) {
  const auto pts = polarStroke(1'000'000, trefoil, 0.001, 3);
  const auto start = std::chrono::steady_clock::now();
  auto fit = fitCurve(pts, FitOptions{});
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(fit.ok()) << fit.error();
  EXPECT_EQ(fit->report.samples, FitOptions{}.maxSamples);
  EXPECT_EQ(fit->report.inputPoints, 1'000'000);
  EXPECT_LT(maxErrorAgainst(fit->curve, trefoil), 3e-3);
  // Not a timing target (see bench/), only a guard against quadratic behaviour: the linear
  // pass over a million points takes milliseconds; quadratic would take hours.
  EXPECT_LT(seconds, 30.0);
}

TEST(FitHardStrokes, PointsFarOutsideTheUnitDisk) {
  auto fit = fitCurve(polarStroke(200, [](double) { return 1e6; }), FitOptions{});
  ASSERT_TRUE(fit.ok()) << fit.error();
  expectFiniteCurve(fit->curve);
  for (const ControlPoint& p : fit->curve.points) EXPECT_NEAR(p.radius, kMaxCurveRadius, 1e-6);
  EXPECT_FALSE(fit->report.notes.empty());
  auto huge = fitCurve(std::vector<Vec2>{{1e300, 0}, {0, 1e300}, {-1e300, 0}}, FitOptions{});
  EXPECT_FALSE(huge.ok());  // the length overflows: a clear error, not inf
}

TEST(FitHardStrokes, NaNOrInfIsAClearError) {
  auto pts = polarStroke(50, [](double) { return 0.2; });
  pts[17].y = NAN;
  auto fit = fitCurve(pts, FitOptions{});
  ASSERT_FALSE(fit.ok());
  EXPECT_EQ(fit.problems()[0].pointer, "/points/17");
  pts[17].y = INFINITY;
  EXPECT_FALSE(fitCurve(pts, FitOptions{}).ok());
}

TEST(FitHardStrokes, BadOptions) {
  const auto pts = polarStroke(50, [](double) { return 0.2; });
  EXPECT_EQ(fitCurve(pts, FitOptions{.controlPoints = 2}).problems()[0].pointer, "/controls");
  EXPECT_EQ(fitCurve(pts, FitOptions{.controlPoints = 100000}).problems()[0].pointer, "/controls");
}

TEST(AngularCoverage, CountsEachAngleOnceForACircle) {
  const auto c = angularCoverage(polarStroke(100, [](double) { return 0.2; }), true);
  EXPECT_NEAR(c.once, 1.0, 1e-9);
  EXPECT_NEAR(c.moreThanOnce, 0.0, 1e-9);
  const auto twice = angularCoverage(polarStroke(100, [](double) { return 0.2; }), false);
  EXPECT_GT(twice.once, 0.95);  // open: the last small gap is not covered
}

}  // namespace
}  // namespace glint
