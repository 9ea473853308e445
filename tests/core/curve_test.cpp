#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "glint/core/polar_curve.h"

namespace glint {
namespace {

std::vector<ControlPoint> randomPoints(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> radius(0.1, 0.6), tangent(-0.5, 0.5);
  std::vector<ControlPoint> pts(n);
  for (auto& p : pts) p = {radius(rng), tangent(rng), tangent(rng)};
  return pts;
}

TEST(PolarCurve, InterpolatesControlPoints) {
  std::mt19937 rng(1);
  const auto angles = uniformAngles(12);
  const auto pts = randomPoints(rng, 12);
  for (int i = 0; i < 12; ++i)
    EXPECT_NEAR(evaluateCurve(angles, pts, angles[i]).radius, pts[i].radius, 1e-12);
}

TEST(PolarCurve, IsPeriodicAndContinuousAtEveryControlPoint) {
  std::mt19937 rng(2);
  const auto angles = uniformAngles(9);
  const auto pts = randomPoints(rng, 9);
  EXPECT_NEAR(evaluateCurve(angles, pts, 0).radius, evaluateCurve(angles, pts, kTwoPi).radius,
              1e-12);
  EXPECT_NEAR(evaluateCurve(angles, pts, -1e-12).radius, pts[0].radius, 1e-9);
  for (double theta : angles) {
    const double before = evaluateCurve(angles, pts, theta - 1e-9).radius;
    const double after = evaluateCurve(angles, pts, theta + 1e-9).radius;
    EXPECT_NEAR(before, after, 1e-8);
  }
}

TEST(PolarCurve, DerivativeMatchesFiniteDifferencesAndTangents) {
  std::mt19937 rng(3);
  const auto angles = uniformAngles(7);
  const auto pts = randomPoints(rng, 7);
  std::uniform_real_distribution<double> theta(0, kTwoPi);
  for (int i = 0; i < 200; ++i) {
    const double t = theta(rng);
    const double h = 1e-6;
    const double fd =
        (evaluateCurve(angles, pts, t + h).radius - evaluateCurve(angles, pts, t - h).radius) /
        (2 * h);
    EXPECT_NEAR(evaluateCurve(angles, pts, t).derivative, fd, 1e-5);
  }
  // Leaving control point 2 the slope is its right tangent; arriving, its left one (a corner).
  const double a = angles[2];
  EXPECT_NEAR(evaluateCurve(angles, pts, a + 1e-9).derivative, pts[2].tangentRight, 1e-6);
  EXPECT_NEAR(evaluateCurve(angles, pts, a - 1e-9).derivative, pts[2].tangentLeft, 1e-6);
}

TEST(PolarCurve, NonUniformAnglesLocateTheRightSegment) {
  const std::vector<double> angles = {0.5, 1.0, 3.0, 5.5};
  EXPECT_FALSE(anglesAreUniform(angles));
  CurveSegment s = locateSegment(angles, 2.0, false);
  EXPECT_EQ(s.index, 1);
  EXPECT_NEAR(s.t, 0.5, 1e-12);
  // Before the first angle: the wrapping segment from 5.5 to 0.5 + 2pi.
  s = locateSegment(angles, 0.1, false);
  EXPECT_EQ(s.index, 3);
  EXPECT_NEAR(s.length, 0.5 + kTwoPi - 5.5, 1e-12);
  EXPECT_NEAR(s.t, (0.1 + kTwoPi - 5.5) / s.length, 1e-12);
  const std::vector<ControlPoint> pts = {{0.1, 0, 0}, {0.2, 0, 0}, {0.3, 0, 0}, {0.4, 0, 0}};
  EXPECT_NEAR(evaluateCurve(angles, pts, 3.0).radius, 0.3, 1e-12);
  EXPECT_NEAR(evaluateCurve(angles, pts, 0.5 + kTwoPi).radius, 0.1, 1e-12);
}

TEST(PolarCurve, ClampsBelowTheMinimumRadius) {
  const auto angles = uniformAngles(4);
  // Steep opposite tangents make the Hermite dip below zero between positive radii.
  const std::vector<ControlPoint> pts = {{0.01, 0, -5}, {0.01, 5, 0}, {0.3, 0, 0}, {0.3, 0, 0}};
  for (int i = 0; i < 100; ++i) {
    const CurveValue v = evaluateCurve(angles, pts, kTwoPi * i / 100);
    EXPECT_GE(v.radius, kMinCurveRadius);
    EXPECT_TRUE(std::isfinite(v.derivative));
  }
}

TEST(PolarCurve, NonFiniteAngleIsHandled) {
  const auto angles = uniformAngles(5);
  const auto pts = circlePoints(5, 0.2);
  EXPECT_NEAR(evaluateCurve(angles, pts, NAN).radius, 0.2, 1e-12);
  EXPECT_NEAR(evaluateCurve(angles, pts, INFINITY).radius, 0.2, 1e-12);
}

TEST(PolarCurve, ResamplingKeepsTheShape) {
  std::mt19937 rng(4);
  const auto angles = uniformAngles(12);
  auto pts = randomPoints(rng, 12);
  for (auto& p : pts) p.tangentLeft = p.tangentRight;  // smooth, so a denser curve can follow
  const auto dense = uniformAngles(96);
  const auto resampled = resampleCurve(angles, pts, dense);
  for (int i = 0; i < 500; ++i) {
    const double t = kTwoPi * i / 500;
    EXPECT_NEAR(evaluateCurve(dense, resampled, t).radius, evaluateCurve(angles, pts, t).radius,
                2e-3);
  }
  // And back to the original angles exactly at the control points.
  const auto back = resampleCurve(dense, resampled, angles);
  for (int i = 0; i < 12; ++i) EXPECT_NEAR(back[i].radius, pts[i].radius, 1e-9);
}

TEST(PolarCurve, TemplatedSegmentAgreesWithTheDoublePath) {
  const double t = 0.37, h = 0.5;
  const double d = hermiteSegment(0.2, 0.1, 0.3, -0.2, t, h);
  const auto b = hermiteBasis(t);
  EXPECT_NEAR(d, b.h00 * 0.2 + b.h10 * h * 0.1 + b.h01 * 0.3 + b.h11 * h * -0.2, 1e-15);
  EXPECT_NEAR(b.h00 + b.h01, 1.0, 1e-15);  // partition of unity of the value basis
}

}  // namespace
}  // namespace glint
