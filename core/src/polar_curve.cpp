#include "glint/core/polar_curve.h"

#include <algorithm>
#include <cmath>

namespace glint {

std::vector<double> uniformAngles(int count) {
  std::vector<double> angles(std::max(count, 0));
  for (int i = 0; i < count; ++i) angles[i] = kTwoPi * i / count;
  return angles;
}

bool anglesAreUniform(std::span<const double> angles) {
  const std::size_t n = angles.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (std::abs(angles[i] - kTwoPi * static_cast<double>(i) / static_cast<double>(n)) > 1e-12) {
      return false;
    }
  }
  return n > 0;
}

CurveSegment locateSegment(std::span<const double> angles, double theta, bool uniform) {
  const int n = static_cast<int>(angles.size());
  const double w = wrapAngle(theta);
  CurveSegment seg;
  if (uniform) {
    const double h = kTwoPi / n;
    const double scaled = w / h;
    seg.index = std::min(static_cast<int>(scaled), n - 1);
    seg.t = std::clamp(scaled - seg.index, 0.0, 1.0);
    seg.length = h;
    return seg;
  }
  // Non-uniform: the last angle <= w; before the first angle we are in the wrapping segment.
  const auto it = std::upper_bound(angles.begin(), angles.end(), w);
  const int i = it == angles.begin() ? n - 1 : static_cast<int>(it - angles.begin()) - 1;
  const double start = angles[i];
  const double end = i + 1 < n ? angles[i + 1] : angles[0] + kTwoPi;
  const double local = w >= start ? w - start : w + kTwoPi - start;
  seg.index = i;
  seg.length = end - start;
  seg.t = std::clamp(local / seg.length, 0.0, 1.0);
  return seg;
}

CurveValue evaluateCurve(std::span<const double> angles, std::span<const ControlPoint> points,
                         double theta) {
  const int n = static_cast<int>(points.size());
  const CurveSegment seg = locateSegment(angles, theta, anglesAreUniform(angles));
  const ControlPoint& p0 = points[seg.index];
  const ControlPoint& p1 = points[(seg.index + 1) % n];
  CurveValue v;
  v.radius =
      hermiteSegment(p0.radius, p0.tangentRight, p1.radius, p1.tangentLeft, seg.t, seg.length);
  v.derivative = hermiteSegmentDerivative(p0.radius, p0.tangentRight, p1.radius, p1.tangentLeft,
                                          seg.t, seg.length);
  if (!(v.radius >= kMinCurveRadius)) {
    v.radius = kMinCurveRadius;
    v.derivative = 0;
  }
  return v;
}

std::vector<ControlPoint> circlePoints(int count, double radius) {
  return std::vector<ControlPoint>(std::max(count, 0), ControlPoint{radius, 0, 0});
}

std::vector<ControlPoint> resampleCurve(std::span<const double> angles,
                                        std::span<const ControlPoint> points,
                                        std::span<const double> newAngles) {
  std::vector<ControlPoint> out;
  out.reserve(newAngles.size());
  for (double theta : newAngles) {
    const CurveValue v = evaluateCurve(angles, points, theta);
    const double radius = std::clamp(v.radius, kMinCurveRadius, kMaxCurveRadius);
    const double tangent = std::clamp(v.derivative, -kMaxCurveTangent, kMaxCurveTangent);
    out.push_back({radius, tangent, tangent});
  }
  return out;
}

}  // namespace glint
