// Strokes as real hands draw them (issue 11): stray points, jitter, uneven sampling, folds and
// radii beyond the curve's limits. Every stroke here is seeded, so a failure names its stroke.
#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "glint/core/fit.h"

namespace glint {
namespace {

// A random star-shaped outline: r(t) = r0 (1 + sum_k a_k cos(k t + phase_k)), k = 2..5.
struct Outline {
  double r0 = 0.3;
  double a[4] = {0, 0, 0, 0};
  double phase[4] = {0, 0, 0, 0};
  double operator()(double t) const {
    double s = 1;
    for (int k = 0; k < 4; ++k) s += a[k] * std::cos((k + 2) * t + phase[k]);
    return r0 * s;
  }
};

Outline circle(double r) {
  Outline o;
  o.r0 = r;
  return o;
}

Outline randomOutline(std::mt19937& rng) {
  std::uniform_real_distribution<double> radius(0.15, 0.45), amp(-0.07, 0.07), ph(0, kTwoPi);
  Outline o;
  o.r0 = radius(rng);
  for (int k = 0; k < 4; ++k) o.a[k] = amp(rng), o.phase[k] = ph(rng);
  return o;
}

struct Stroke {
  std::vector<Vec2> points;
  std::vector<int> glitches;  // indices of the stray points, ascending
};

// `count` points once around the outline from angle `start`, Gaussian jitter `sigma` per
// coordinate; with `uneven`, angular steps vary from 0.2 to 1.8 times their mean.
Stroke drawOutline(const Outline& o, int count, double sigma, bool uneven, std::mt19937& rng,
                   double start = 0) {
  std::uniform_real_distribution<double> stepOf(uneven ? 0.2 : 1.0, uneven ? 1.8 : 1.0);
  std::normal_distribution<double> jitter(0, 1);
  std::vector<double> steps(count);
  double total = 0;
  for (double& s : steps) total += (s = stepOf(rng));
  Stroke stroke;
  double t = start;
  for (double s : steps) {
    const double r = o(t);
    stroke.points.push_back(
        {r * std::cos(t) + sigma * jitter(rng), r * std::sin(t) + sigma * jitter(rng)});
    t += s / total * kTwoPi;
  }
  return stroke;
}

// A slip of the pen: `count` points, at least 12 apart, replaced by one far from the outline
// (outward by 0.2 to 0.6, or inward to under 0.4 of the radius), near the point's own angle.
void addGlitches(Stroke& stroke, const Outline& o, int count, std::mt19937& rng) {
  const int n = static_cast<int>(stroke.points.size());
  std::uniform_int_distribution<int> index(0, n - 1);
  std::uniform_real_distribution<double> out(0.2, 0.6), in(0.0, 0.4), turn(-0.15, 0.15);
  std::bernoulli_distribution outward(0.7);
  std::set<int> chosen;
  while (static_cast<int>(chosen.size()) < count) {
    const int i = index(rng);
    const bool near = std::any_of(chosen.begin(), chosen.end(), [&](int j) {
      const int d = std::abs(i - j);
      return std::min(d, n - d) < 12;
    });
    if (near) continue;
    chosen.insert(i);
    const Vec2 p = stroke.points[i];
    const double t = std::atan2(p.y, p.x) + turn(rng);
    const double r = outward(rng) ? o(t) + out(rng) : o(t) * in(rng) + 0.01;
    stroke.points[i] = {r * std::cos(t), r * std::sin(t)};
  }
  stroke.glitches.assign(chosen.begin(), chosen.end());
}

std::vector<Vec2> without(const Stroke& s) {
  std::vector<Vec2> kept;
  for (int i = 0; i < static_cast<int>(s.points.size()); ++i)
    if (!std::binary_search(s.glitches.begin(), s.glitches.end(), i)) kept.push_back(s.points[i]);
  return kept;
}

template <typename Truth>
double maxErrorAgainst(const PolarCurve& c, const Truth& truth) {
  double e = 0;
  for (int i = 0; i < 1000; ++i) {
    const double t = kTwoPi * (i + 0.5) / 1000;
    e = std::max(e, std::abs(evaluateCurve(c.angles, c.points, t).radius - truth(t)));
  }
  return e;
}

double maxDifference(const PolarCurve& a, const PolarCurve& b) {
  return maxErrorAgainst(a, [&](double t) { return evaluateCurve(b.angles, b.points, t).radius; });
}

bool hasNote(const FitReport& r, const std::string& words) {
  return std::any_of(r.notes.begin(), r.notes.end(),
                     [&](const std::string& n) { return n.find(words) != std::string::npos; });
}

std::string describe(const FitReport& r) {
  std::string s = "rms " + std::to_string(r.rms) + ", overlap " + std::to_string(r.overlap) +
                  ", dropped " + std::to_string(r.dropped) + ", jitter " +
                  std::to_string(r.jitter) + (r.converged ? ", converged" : ", not converged");
  for (const std::string& n : r.notes) s += "; " + n;
  return s;
}

// ---- the measured cases of issue 11 ---------------------------------------------------------

Stroke circleWithGlitches(int glitches) {
  // 600 points on a circle of radius 0.3; glitch k at index 37 + 71 k jumps out to radius 0.8.
  std::mt19937 rng(1);
  Stroke s = drawOutline(circle(0.3), 600, 0, false, rng);
  for (int k = 0; k < glitches; ++k) {
    const int i = 37 + 71 * k;
    s.points[i] *= 0.8 / 0.3;
    s.glitches.push_back(i);
  }
  return s;
}

TEST(FitRealStrokes, OneStrayPointDoesNotMakeASpike) {
  // Before: the glitch at its own point's angle made a spike to radius 0.54 beside a dip to
  // 0.278 (rms 0.085, no note); 0.02 rad to the side, a spike to 2.01 (rms 0.146, not
  // converged, no note). The issue measured a spike to 1.36 with rms 0.116.
  for (const double turn : {0.0, 0.02}) {
    Stroke s = circleWithGlitches(1);
    const double t = std::atan2(s.points[37].y, s.points[37].x) + turn;
    s.points[37] = {0.8 * std::cos(t), 0.8 * std::sin(t)};
    auto fit = fitCurve(s.points, FitOptions{});
    ASSERT_TRUE(fit.ok()) << fit.error();
    EXPECT_LT(maxErrorAgainst(fit->curve, circle(0.3)), 1e-3)
        << turn << ": " << describe(fit->report);
    EXPECT_EQ(fit->report.dropped, 1) << turn;
    EXPECT_EQ(fit->report.droppedPoints, s.glitches) << turn;
    EXPECT_TRUE(fit->report.converged) << turn;
    EXPECT_TRUE(hasNote(fit->report, "1 stray point")) << turn << ": " << describe(fit->report);
  }
}

TEST(FitRealStrokes, EightStrayPointsDoNotSpoilTheFit) {
  const Stroke s = circleWithGlitches(8);
  auto fit = fitCurve(s.points, FitOptions{});
  ASSERT_TRUE(fit.ok()) << fit.error();
  // Before: error 0.27, not converged, no note (the issue measured 0.89).
  EXPECT_LT(maxErrorAgainst(fit->curve, circle(0.3)), 1e-3) << describe(fit->report);
  EXPECT_TRUE(fit->report.converged);
  EXPECT_EQ(fit->report.dropped, 8);
  EXPECT_EQ(fit->report.droppedPoints, s.glitches);
  EXPECT_TRUE(hasNote(fit->report, "8 stray points")) << describe(fit->report);
}

TEST(FitRealStrokes, HandJitterIsNotAFold) {
  struct Case {
    int count;
    double sigma;
  };
  // Before: "15% of the angles are covered more than once" and 93%.
  for (const Case c : {Case{600, 0.003}, Case{3000, 0.005}}) {
    std::mt19937 rng(5);
    const Stroke s = drawOutline(circle(0.3), c.count, c.sigma, false, rng);
    auto fit = fitCurve(s.points, FitOptions{});
    ASSERT_TRUE(fit.ok()) << fit.error();
    EXPECT_FALSE(hasNote(fit->report, "not star-shaped"))
        << c.count << ": " << describe(fit->report);
    EXPECT_LT(fit->report.overlap, 0.02) << c.count;
    EXPECT_EQ(fit->report.dropped, 0) << c.count;
    // The measured jitter is the hand's: within a factor of 2 of sigma.
    EXPECT_GT(fit->report.jitter, 0.5 * c.sigma) << c.count;
    EXPECT_LT(fit->report.jitter, 2 * c.sigma) << c.count;
    EXPECT_LT(maxErrorAgainst(fit->curve, circle(0.3)), 3 * c.sigma) << c.count;
  }
}

TEST(FitRealStrokes, AClampAlwaysLeavesANote) {
  // Before: a stroke of radius 1e-4 was held at 1e-3 without a word.
  std::mt19937 rng(2);
  auto tiny = fitCurve(drawOutline(circle(1e-4), 200, 0, false, rng).points, FitOptions{});
  ASSERT_TRUE(tiny.ok()) << tiny.error();
  for (const ControlPoint& p : tiny->curve.points) EXPECT_NEAR(p.radius, kMinCurveRadius, 1e-12);
  EXPECT_TRUE(hasNote(tiny->report, "minimum radius 0.001")) << describe(tiny->report);
  // Part of a stroke inside the minimum, part beyond the maximum: both clamps are said.
  Outline wide = circle(1.0);
  wide.a[0] = 1.2;  // r from -0.2 to 2.2: through the centre's neighbourhood and past 2
  std::vector<Vec2> both;
  for (int i = 0; i < 720; ++i) {
    const double t = kTwoPi * i / 720;
    const double r = std::max(wide(t), 5e-4);
    both.push_back({r * std::cos(t), r * std::sin(t)});
  }
  auto fit = fitCurve(both, FitOptions{});
  ASSERT_TRUE(fit.ok()) << fit.error();
  EXPECT_TRUE(hasNote(fit->report, "minimum radius 0.001")) << describe(fit->report);
  EXPECT_TRUE(hasNote(fit->report, "maximum radius 2")) << describe(fit->report);
}

// ---- properties over seeded random strokes ---------------------------------------------------

constexpr int kRandomStrokes = 40;

struct RandomStroke {
  Outline outline;
  Stroke stroke;
  double sigma = 0;
};

RandomStroke randomStroke(unsigned seed, int glitches) {
  std::mt19937 rng(seed);
  RandomStroke r;
  r.outline = randomOutline(rng);
  const double sigmas[] = {0, 0.001, 0.002, 0.003, 0.005};
  r.sigma = sigmas[std::uniform_int_distribution<int>(0, 4)(rng)];
  const int count = std::uniform_int_distribution<int>(300, 3000)(rng);
  const bool uneven = std::bernoulli_distribution(0.5)(rng);
  const double start = std::uniform_real_distribution<double>(0, kTwoPi)(rng);
  r.stroke = drawOutline(r.outline, count, r.sigma, uneven, rng, start);
  addGlitches(r.stroke, r.outline, glitches, rng);
  return r;
}

TEST(FitProperty, StrayPointsAreDroppedAndChangeTheCurveByNoMoreThanTheNoise) {
  for (unsigned seed = 1; seed <= kRandomStrokes; ++seed) {
    const int glitches = static_cast<int>(seed % 9);  // 0 to 8
    const RandomStroke r = randomStroke(seed, glitches);
    auto fit = fitCurve(r.stroke.points, FitOptions{});
    ASSERT_TRUE(fit.ok()) << seed << ": " << fit.error();
    EXPECT_EQ(fit->report.droppedPoints, r.stroke.glitches)
        << "seed " << seed << ", sigma " << r.sigma << ": " << describe(fit->report);
    auto clean = fitCurve(without(r.stroke), FitOptions{});
    ASSERT_TRUE(clean.ok()) << seed << ": " << clean.error();
    EXPECT_LE(maxDifference(fit->curve, clean->curve), r.sigma + 1e-4)
        << "seed " << seed << ", " << glitches << " glitches, sigma " << r.sigma;
    EXPECT_LT(maxErrorAgainst(fit->curve, r.outline), 3 * r.sigma + 3e-3)
        << "seed " << seed << ", sigma " << r.sigma << ": " << describe(fit->report);
    EXPECT_FALSE(hasNote(fit->report, "not star-shaped"))
        << "seed " << seed << ", sigma " << r.sigma << ": " << describe(fit->report);
  }
}

TEST(FitProperty, SlipsTooSmallToDropChangeTheCurveByNoMoreThanTheNoise) {
  // Eight points lifted by 2 to 20 jitters: the larger ones are dropped, the smaller ones are
  // not, and neither moves the curve by more than 2.5 jitters, on strokes of 300 to 3,000 points
  // for 60 control points. Before the angular weights: up to 17 jitters (arc-length resampling
  // gave each out-and-back its share of samples). Before the trust weights, a slip just under the
  // drop threshold on a sparse stroke (5 points per control point, where the fit has the freedom
  // to follow single points) still moved it by 7.07 jitters; now under 2.5, and under what a
  // second draw of the same jitter moves it (2.3 to 2.9 jitters on those strokes).
  for (unsigned seed = 300; seed < 300 + kRandomStrokes; ++seed) {
    std::mt19937 rng(seed);
    RandomStroke r = randomStroke(seed, 0);
    if (r.sigma == 0) r = randomStroke(seed + 1000, 0);
    if (r.sigma == 0) continue;
    const std::vector<Vec2> clean = r.stroke.points;
    const int n = static_cast<int>(clean.size());
    std::uniform_real_distribution<double> lift(2 * r.sigma, 20 * r.sigma);
    for (int k = 0; k < 8; ++k) {
      Vec2& p = r.stroke.points[(k * n) / 8 + 5];
      p *= (glm::length(p) + lift(rng)) / glm::length(p);
    }
    auto fit = fitCurve(r.stroke.points, FitOptions{});
    auto reference = fitCurve(clean, FitOptions{});
    ASSERT_TRUE(fit.ok() && reference.ok()) << seed;
    EXPECT_LE(maxDifference(fit->curve, reference->curve), 2.5 * r.sigma)
        << "seed " << seed << ", sigma " << r.sigma << ": " << describe(fit->report);
  }
}

TEST(FitProperty, BurstsOfStrayPointsAreDropped) {
  // Two or three consecutive points far out, as a pen that skips for a moment.
  for (unsigned seed = 100; seed < 100 + kRandomStrokes / 2; ++seed) {
    RandomStroke r = randomStroke(seed, 0);
    std::mt19937 rng(seed);
    const int n = static_cast<int>(r.stroke.points.size());
    const int length = 2 + static_cast<int>(seed % 2);
    const int first = std::uniform_int_distribution<int>(0, n - length)(rng);
    const double lift = std::uniform_real_distribution<double>(0.25, 0.5)(rng);
    for (int k = 0; k < length; ++k) {
      Vec2& p = r.stroke.points[first + k];
      p *= (glm::length(p) + lift) / glm::length(p);
      r.stroke.glitches.push_back(first + k);
    }
    auto fit = fitCurve(r.stroke.points, FitOptions{});
    ASSERT_TRUE(fit.ok()) << seed << ": " << fit.error();
    EXPECT_EQ(fit->report.droppedPoints, r.stroke.glitches)
        << "seed " << seed << ": " << describe(fit->report);
    EXPECT_LT(maxErrorAgainst(fit->curve, r.outline), 3 * r.sigma + 3e-3) << "seed " << seed;
  }
}

TEST(FitProperty, OnlyARealFoldIsCalledNotStarShaped) {
  // Each random outline is drawn with noise and uneven sampling twice: once around, and once
  // with a Z-shaped fold (forward, back over `width` radians 0.04 further out, forward again
  // 0.04 further still). Only the second warns.
  for (unsigned seed = 200; seed < 200 + kRandomStrokes; ++seed) {
    std::mt19937 rng(seed);
    const RandomStroke plain = randomStroke(seed, 0);
    auto fit = fitCurve(plain.stroke.points, FitOptions{});
    ASSERT_TRUE(fit.ok()) << seed << ": " << fit.error();
    EXPECT_FALSE(hasNote(fit->report, "not star-shaped"))
        << "seed " << seed << ", sigma " << plain.sigma << ": " << describe(fit->report);

    const double width = std::uniform_real_distribution<double>(0.5, 1.2)(rng);
    const double at = std::uniform_real_distribution<double>(0, kTwoPi)(rng);
    std::normal_distribution<double> jitter(0, 1);
    std::vector<Vec2> folded;
    const auto add = [&](double t, double extra) {
      const double r = plain.outline(t) + extra;
      folded.push_back({r * std::cos(t) + plain.sigma * jitter(rng),
                        r * std::sin(t) + plain.sigma * jitter(rng)});
    };
    const int perRadian =
        static_cast<int>(static_cast<double>(plain.stroke.points.size()) / kTwoPi);
    const int along = static_cast<int>(width * perRadian);
    for (int i = 0; i <= along; ++i) add(at + width * i / along, 0);     // forward
    for (int i = along; i >= 0; --i) add(at + width * i / along, 0.04);  // back
    const int rest = static_cast<int>(kTwoPi * perRadian);
    for (int i = 0; i < rest; ++i) add(at + (kTwoPi - 0.05) * i / rest, 0.08);  // around
    auto foldFit = fitCurve(folded, FitOptions{});
    ASSERT_TRUE(foldFit.ok()) << seed << ": " << foldFit.error();
    EXPECT_TRUE(hasNote(foldFit->report, "not star-shaped"))
        << "seed " << seed << ", width " << width << ", sigma " << plain.sigma << ": "
        << describe(foldFit->report);
    EXPECT_EQ(foldFit->report.dropped, 0) << "seed " << seed;
  }
}

TEST(FitProperty, SharpCornersAndSparseStrokesAreNotStrayPoints) {
  // A dense five-pointed star (tips and valleys are corners of the stroke), a sparse 24-point
  // circle and the four corners of a rectangle: nothing is dropped, and the fit is the same as
  // the one before stray points were looked for (the circles', at least, stays exact).
  std::vector<Vec2> star;
  for (int i = 0; i < 10; ++i) {
    const double r0 = i % 2 ? 0.12 : 0.4, r1 = i % 2 ? 0.4 : 0.12;
    const double t0 = kTwoPi * i / 10, t1 = kTwoPi * (i + 1) / 10;
    const Vec2 a{r0 * std::cos(t0), r0 * std::sin(t0)}, b{r1 * std::cos(t1), r1 * std::sin(t1)};
    for (int k = 0; k < 60; ++k) star.push_back(a + (b - a) * (k / 60.0));
  }
  std::mt19937 rng(3);
  const std::vector<Vec2> sparse = drawOutline(circle(0.3), 24, 0, false, rng).points;
  const std::vector<Vec2> rectangle = {{0.42, -0.2}, {0.42, 0.2}, {-0.42, 0.2}, {-0.42, -0.2}};
  for (const std::vector<Vec2>* stroke : {&std::as_const(star), &sparse, &rectangle}) {
    auto fit = fitCurve(*stroke, FitOptions{});
    ASSERT_TRUE(fit.ok()) << fit.error();
    EXPECT_EQ(fit->report.dropped, 0) << stroke->size() << " points: " << describe(fit->report);
    EXPECT_FALSE(hasNote(fit->report, "not star-shaped")) << stroke->size();
  }
  // A sparse stroke with a stray point among its 24 still drops it (before: it made a spike).
  std::vector<Vec2> glitchy = sparse;
  glitchy[7] *= 0.9 / 0.3;
  auto fit = fitCurve(glitchy, FitOptions{});
  ASSERT_TRUE(fit.ok()) << fit.error();
  EXPECT_EQ(fit->report.droppedPoints, std::vector<int>{7}) << describe(fit->report);
}

}  // namespace
}  // namespace glint
