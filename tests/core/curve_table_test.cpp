// The polar Hermite curve's one table: (curve, theta) -> d(theta), computed here by core's
// evaluateCurve (polar_curve.h) and committed as tests/data/polar_curve_table.json. The studio's
// web/js/curve.js is checked against the same file under node (tests/web/curve_table.test.mjs),
// and the GLSL curve against core in the render tests, so the curve's three implementations
// cannot drift apart: change the curve here and this test fails until the table is regenerated
// (GLINT_WRITE_CURVE_TABLE=1 core_tests --gtest_filter='CurveTable.*'), which then fails the
// other two until they follow.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "glint/core/polar_curve.h"

namespace glint {
namespace {

struct NamedCurve {
  std::string name;
  std::string why;
  PolarCurve curve;
};

std::vector<NamedCurve> tableCurves() {
  std::vector<NamedCurve> out;
  {
    // Smooth: a three-lobed curve sampled with its own derivative as tangents.
    PolarCurve c{uniformAngles(24), {}};
    for (const double a : c.angles) {
      const double slope = -0.15 * std::sin(3 * a);
      c.points.push_back({0.3 + 0.05 * std::cos(3 * a), slope, slope});
    }
    out.push_back({"uniform-24", "uniform angles, C1 tangents", std::move(c)});
  }
  {
    // Corners: non-uniform angles, left and right tangents that differ, a long last segment
    // across the seam.
    PolarCurve c{{0.2, 0.9, 1.3, 2.5, 3.1, 4.4, 5.0}, {}};
    const double radii[] = {0.25, 0.4, 0.35, 0.2, 0.45, 0.3, 0.5};
    const double left[] = {0.3, -0.2, 0.5, 0.0, -0.6, 0.1, 0.8};
    const double right[] = {-0.4, 0.1, -0.5, 0.7, 0.2, -0.3, -0.9};
    for (int i = 0; i < 7; ++i) c.points.push_back({radii[i], left[i], right[i]});
    out.push_back({"corners-7", "non-uniform angles, tangent jumps, the seam inside a segment",
                   std::move(c)});
  }
  {
    // Clamped: steep tangents that take the cubic under kMinCurveRadius.
    PolarCurve c{uniformAngles(6), {}};
    // Arriving at the small points rising and leaving them falling: the cubic is under them on
    // both sides.
    for (int i = 0; i < 6; ++i)
      c.points.push_back(i % 2 ? ControlPoint{0.002, 2.0, -2.0} : ControlPoint{0.2, 0, 0});
    out.push_back({"clamped-6", "the cubic dips below the minimum radius 0.001", std::move(c)});
  }
  {
    PolarCurve c{uniformAngles(kMinControlPoints), {}};
    c.points = {{0.1, 0, 0.05}, {0.6, -0.1, 0.1}, {0.3, 0.2, -0.2}};
    out.push_back({"fewest-3", "the fewest control points a curve may have", std::move(c)});
  }
  return out;
}

std::vector<double> tableThetas(const PolarCurve& c) {
  std::vector<double> thetas;
  for (int k = 0; k < 48; ++k) thetas.push_back(kTwoPi * (k + 0.37) / 48);
  const std::size_t n = c.angles.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double next = i + 1 < n ? c.angles[i + 1] : c.angles[0] + kTwoPi;
    thetas.push_back(c.angles[i]);                 // on a control point
    thetas.push_back(0.5 * (c.angles[i] + next));  // a segment's middle
    thetas.push_back(c.angles[i] + 1e-9);          // just after a control point
    thetas.push_back(next - 1e-9);                 // just before the next
  }
  // The seam and angles outside [0, 2pi), which every implementation wraps.
  for (const double t : {0.0, kTwoPi - 1e-12, kTwoPi, -0.5, -kTwoPi - 1.0, 7.0, 40.0})
    thetas.push_back(t);
  return thetas;
}

std::string number(double v) {
  char text[40];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

// The table as JSON text, and every number in it in order (for the comparison below).
std::string tableText(std::vector<double>& numbers) {
  std::ostringstream s;
  const auto put = [&](double v) {
    numbers.push_back(v);
    s << number(v);
  };
  s << "{\n  \"about\": \"d(theta) of core's polar Hermite curve (core/include/glint/core/"
       "polar_curve.h, evaluateCurve: clamped at the minimum radius) for each curve at each "
       "theta, written by tests/core/curve_table_test.cpp; checked by it, by "
       "tests/web/curve_table.test.mjs against web/js/curve.js\",\n  \"curves\": [";
  const std::vector<NamedCurve> curves = tableCurves();
  for (std::size_t c = 0; c < curves.size(); ++c) {
    const PolarCurve& curve = curves[c].curve;
    s << (c ? "," : "") << "\n    {\"name\": \"" << curves[c].name << "\", \"why\": \""
      << curves[c].why << "\",\n     \"angles\": [";
    for (std::size_t i = 0; i < curve.angles.size(); ++i) {
      s << (i ? ", " : "");
      put(curve.angles[i]);
    }
    s << "],\n     \"points\": [";
    for (std::size_t i = 0; i < curve.points.size(); ++i) {
      const ControlPoint& p = curve.points[i];
      s << (i ? ",\n                " : "") << "{\"radius\": ";
      put(p.radius);
      s << ", \"tangentLeft\": ";
      put(p.tangentLeft);
      s << ", \"tangentRight\": ";
      put(p.tangentRight);
      s << "}";
    }
    s << "],\n     \"samples\": [";
    const std::vector<double> thetas = tableThetas(curve);
    for (std::size_t k = 0; k < thetas.size(); ++k) {
      s << (k ? ",\n                 " : "") << "[";
      put(thetas[k]);
      s << ", ";
      put(evaluateCurve(curve.angles, curve.points, thetas[k]).radius);
      s << "]";
    }
    s << "]}";
  }
  s << "\n  ]\n}\n";
  return s.str();
}

// Every number in a JSON text, in order (strings hold none but the curves' names and notes).
std::vector<double> numbersIn(const std::string& text) {
  std::vector<double> out;
  bool inString = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    if (ch == '"') inString = !inString;
    if (inString) continue;
    if (ch == '-' || (ch >= '0' && ch <= '9')) {
      char* end = nullptr;
      out.push_back(std::strtod(text.c_str() + i, &end));
      i = static_cast<std::size_t>(end - text.c_str()) - 1;
    }
  }
  return out;
}

const std::string kTablePath = std::string(GLINT_SOURCE_DIR) + "/tests/data/polar_curve_table.json";

TEST(CurveTable, TheCommittedTableIsCoresCurve) {
  std::vector<double> expected;
  const std::string text = tableText(expected);
  if (std::getenv("GLINT_WRITE_CURVE_TABLE")) {
    std::ofstream(kTablePath) << text;
    GTEST_SKIP() << "wrote " << kTablePath;
  }
  std::ifstream in(kTablePath);
  ASSERT_TRUE(in) << kTablePath << " is missing: run with GLINT_WRITE_CURVE_TABLE=1";
  const std::string committed((std::istreambuf_iterator<char>(in)), {});
  const std::vector<double> found = numbersIn(committed);
  ASSERT_EQ(found.size(), expected.size())
      << "the table's curves or angles changed: regenerate it with GLINT_WRITE_CURVE_TABLE=1";
  // %.17g round-trips a double; the tolerance only forgives a last-bit difference between the
  // compilers that build core (GCC here, clang for the sanitizers).
  for (std::size_t k = 0; k < found.size(); ++k)
    EXPECT_NEAR(found[k], expected[k], 1e-14 * std::max(1.0, std::abs(expected[k])))
        << "number " << k;
}

TEST(CurveTable, CoversTheCasesThatDiffer) {
  // The table is only worth its checks if it holds the cases where implementations differ: a
  // clamped value, angles outside [0, 2pi), and a tangent jump.
  int clamped = 0, outside = 0;
  for (const NamedCurve& c : tableCurves())
    for (const double t : tableThetas(c.curve)) {
      clamped += evaluateCurve(c.curve.angles, c.curve.points, t).radius == kMinCurveRadius;
      outside += t < 0 || t >= kTwoPi;
    }
  EXPECT_GT(clamped, 2);
  EXPECT_GT(outside, 8);
}

}  // namespace
}  // namespace glint
