// Directions of any finite size (types.h): one rule for what a direction may be, and every
// normalisation exact to rounding across the whole double range, from denormals to 1.8e308;
// keys at the minimum separation blend well conditioned (blend.h). Issue 11's measured cases are
// regression tests here.
#include <cfloat>
#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "glint/core/blend.h"
#include "glint/core/evaluator.h"
#include "glint/core/examples.h"
#include "glint/core/ops.h"
#include "glint/core/validate.h"
#include "test_util.h"

namespace glint {
namespace {

// A component anywhere in the double range: sign, 53 random bits, an exponent uniform over every
// binade from the smallest denormal to the largest finite; sometimes exactly 0.
double anyDouble(std::mt19937_64& rng) {
  std::uniform_int_distribution<int> exponent(-1074, 1023);
  std::uniform_real_distribution<double> mantissa(1.0, 2.0);
  if (rng() % 8 == 0) return 0.0;
  const double v = std::ldexp(mantissa(rng), exponent(rng));
  return (rng() & 1) ? -v : v;
}

Vec3 anyVector(std::mt19937_64& rng) {
  // Components of one vector are often of similar size in practice; mix both kinds.
  if (rng() % 2 == 0) return {anyDouble(rng), anyDouble(rng), anyDouble(rng)};
  const int e = std::uniform_int_distribution<int>(-1070, 1020)(rng);
  std::uniform_real_distribution<double> u(-2, 2);
  return Vec3(std::ldexp(u(rng), e), std::ldexp(u(rng), e), std::ldexp(u(rng), e));
}

// v / |v| in 80-bit long double, whose exponent range holds the square of every double.
Vec3 referenceUnit(Vec3 v) {
  const long double x = v.x, y = v.y, z = v.z;
  const long double len = std::sqrt(x * x + y * y + z * z);
  return {static_cast<double>(x / len), static_cast<double>(y / len), static_cast<double>(z / len)};
}

long double referenceLength(Vec3 v) {
  const long double x = v.x, y = v.y, z = v.z;
  return std::sqrt(x * x + y * y + z * z);
}

double maxDifference(Vec3 a, Vec3 b) {
  return std::max({std::abs(a.x - b.x), std::abs(a.y - b.y), std::abs(a.z - b.z)});
}

double weightDistance(const BlendWeights& a, const BlendWeights& b) {
  double d = 0;
  for (int k = 0; k < a.count; ++k) d = std::max(d, std::abs(a[k] - b[k]));
  return d;
}

TEST(Direction, OneRuleFiniteAndNotZero) {
  EXPECT_EQ(directionProblem({0, 0, 1}), nullptr);
  EXPECT_EQ(directionProblem({1e300, 0, 1e300}), nullptr);
  EXPECT_EQ(directionProblem({DBL_MAX, DBL_MAX, DBL_MAX}), nullptr);
  EXPECT_EQ(directionProblem({5e-324, 0, 0}), nullptr);  // the smallest denormal
  EXPECT_EQ(directionProblem({0, 0, 1e-200}), nullptr);  // issue 11: was "the zero vector"
  EXPECT_EQ(directionProblem({0, 0, -0.0}), directionProblem({0, 0, 0}));
  ASSERT_NE(directionProblem({0, 0, 0}), nullptr);
  EXPECT_NE(std::string(directionProblem({0, 0, 0})).find("zero vector"), std::string::npos);
  ASSERT_NE(directionProblem({NAN, 0, 1}), nullptr);
  EXPECT_NE(std::string(directionProblem({0, INFINITY, 1})).find("finite"), std::string::npos);
}

// Property: for random vectors across the whole double range, normalising agrees with an exact
// reference to rounding, and so do length, angles, the local frame's tangent and the blend.
TEST(Direction, NormalisationIsExactAcrossTheWholeDoubleRange) {
  std::mt19937_64 rng(11);
  const std::vector<Vec3> general = {{0, 0, 1}, {1, 0, 0.2}, {-0.5, 0.8, 0.3}, {0.1, -0.9, 0.4}};
  const KeyBlender generalBlender(general);
  const KeyBlender canonical(std::vector<Vec3>{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}});
  int checked = 0;
  for (int i = 0; i < 200000; ++i) {
    const Vec3 v = anyVector(rng);
    ASSERT_TRUE(isFinite(v));
    if (v == Vec3(0)) {
      EXPECT_NE(directionProblem(v), nullptr);
      continue;
    }
    ASSERT_EQ(directionProblem(v), nullptr) << v.x << " " << v.y << " " << v.z;
    const Vec3 unit = safeNormalize(v, Vec3(7));
    const Vec3 ref = referenceUnit(v);
    ASSERT_LE(maxDifference(unit, ref), 4e-16) << v.x << " " << v.y << " " << v.z;
    // To rounding, or to the denormal spacing when |v| itself is a denormal.
    const long double length = referenceLength(v);
    ASSERT_LE(std::abs(static_cast<long double>(lengthOf(v)) - length),
              std::max(4e-16L * length, static_cast<long double>(DBL_TRUE_MIN)));
    ASSERT_LE(angleBetween(v, ref), 1e-15);
    // The tangent keeps its direction whatever its length (the normal is +Z).
    const double sine = std::hypot(ref.x, ref.y);
    if (sine > 1e-5) {
      const LocalFrame f = makeLocalFrame(Vec3(0, 0, 1), v);
      ASSERT_FALSE(f.tangentFromFallback) << v.x << " " << v.y << " " << v.z;
      ASSERT_LE(maxDifference(f.tangent, Vec3(ref.x / sine, ref.y / sine, 0)), 1e-14);
    }
    // The blend sees only the direction.
    ASSERT_LE(weightDistance(generalBlender.weights(v), generalBlender.weights(ref)), 1e-12);
    ASSERT_LE(weightDistance(canonical.weights(v), canonical.weights(ref)), 1e-12);
    ++checked;
  }
  EXPECT_GT(checked, 150000);
}

// Property: the evaluator (eval, pick, render's reference) sees only directions too.
TEST(Direction, TheEvaluatorSeesOnlyTheDirection) {
  const Document doc = buildRecipe(*exampleRecipe("fig10-colours")).value();
  const HighlightEvaluator evaluator(doc.highlight);
  std::mt19937_64 rng(12);
  std::mt19937 dirs(13);
  for (int i = 0; i < 20000; ++i) {
    ShadingInputs in{anyVector(rng), anyVector(rng), anyVector(rng), anyVector(rng)};
    if (directionProblem(in.normal) || directionProblem(in.tangent) || directionProblem(in.light) ||
        directionProblem(in.view))
      continue;
    if (i % 2 == 0)
      in.light = test::randomUpperDirection(dirs) * std::ldexp(1.0, int(rng() % 2000) - 1000);
    const ShadingInputs unit{referenceUnit(in.normal), referenceUnit(in.tangent),
                             referenceUnit(in.light), referenceUnit(in.view)};
    const HighlightSample a = evaluator.sample(in), b = evaluator.sample(unit);
    ASSERT_TRUE(test::finite(a.highlight));
    ASSERT_LE(weightDistance(a.weights, b.weights), 1e-9);
    ASSERT_EQ(a.frame.tangentFromFallback, b.frame.tangentFromFallback);
    if (std::abs(a.s - 1) > 1e-6 && a.plane.radius > 1e-6) {  // away from the outline and R
      ASSERT_LE(test::maxAbs(a.highlight - b.highlight), 1e-6) << i;
    }
  }
}

// Property: an op that validates leaves a document that validates, for keys and lights of any
// size (issue 11: [1e300, 0, 1e300] was accepted and stored as [0, 0, 0]).
TEST(Direction, OpsThatValidateLeaveValidDocuments) {
  std::mt19937_64 rng(14);
  Document doc = buildRecipe(*exampleRecipe("fig7-trefoil")).value();
  int applied = 0;
  for (int i = 0; i < 3000; ++i) {
    const Vec3 v = anyVector(rng);
    Op op;
    switch (i % 3) {
      case 0:
        op = SetKeyDirectionOp{static_cast<int>(rng() % doc.highlight.configs.size()), v};
        break;
      case 1:
        op = AddConfigurationOp{-1, v, "extreme", std::nullopt, std::nullopt};
        break;
      default:
        op = SetLightsOp{{{v, Rgb(1)}}};
    }
    if (!validateOp(doc, op).empty()) {
      EXPECT_EQ(validateDocument(doc).size(), 0u);
      continue;
    }
    const Document before = doc;
    Result<AppliedOp> r = applyOp(doc, op);
    ASSERT_TRUE(r.ok()) << r.error();
    const std::vector<Problem> problems = validateDocument(doc);
    ASSERT_TRUE(problems.empty()) << problems.front().toString() << " after key " << v.x << " "
                                  << v.y << " " << v.z;
    for (const Configuration& c : doc.highlight.configs)
      ASSERT_NEAR(glm::length(c.key), 1.0, 1e-15);
    ++applied;
    if (doc.highlight.configs.size() >= 8)
      doc = buildRecipe(*exampleRecipe("fig7-trefoil")).value();
  }
  EXPECT_GT(applied, 300);
}

TEST(Direction, HugeKeyIsStoredAsItsDirection) {
  Document doc = buildRecipe(*exampleRecipe("fig7-trefoil")).value();
  for (Vec3 key : {Vec3(1e300, 0, 1e300), Vec3(5e-324, 0, 5e-324), Vec3(DBL_MAX, 0, DBL_MAX)}) {
    const SetKeyDirectionOp op{1, key};
    ASSERT_TRUE(validateOp(doc, op).empty());
    ASSERT_TRUE(applyOp(doc, op).ok());
    EXPECT_LE(maxDifference(doc.highlight.configs[1].key, Vec3(M_SQRT1_2, 0, M_SQRT1_2)), 2.3e-16);
    EXPECT_TRUE(validateDocument(doc).empty());
    // The key weighs 1 at its own direction, whatever the light's length.
    const KeyBlender b(std::vector<Vec3>{doc.highlight.configs[0].key, doc.highlight.configs[1].key,
                                         doc.highlight.configs[2].key});
    EXPECT_NEAR(b.weights(key)[1], 1.0, 1e-12);
  }
}

TEST(Direction, TangentsOfAnyLengthKeepTheirDirection) {
  for (double scale : {1e-320, 1e-200, 1e-160, 1.0, 1e160, 1e300, DBL_MAX}) {
    const LocalFrame f = makeLocalFrame(Vec3(0, 0, 1), Vec3(scale, 0, 0));
    EXPECT_FALSE(f.tangentFromFallback) << scale;
    EXPECT_EQ(f.tangent, Vec3(1, 0, 0)) << scale;
  }
  EXPECT_TRUE(makeLocalFrame(Vec3(0, 0, 1), Vec3(0, 0, 0)).tangentFromFallback);
}

// ---- keys at the minimum separation ------------------------------------------------------------

Vec3 turned(Vec3 axisFrom, double radians) {  // from +Z towards axisFrom's horizontal part
  const Vec3 h = glm::normalize(Vec3(axisFrom.x, axisFrom.y, 0));
  return std::cos(radians) * Vec3(0, 0, 1) + std::sin(radians) * h;
}

TEST(KeySeparation, ValidationUsesTheDocumentedAngle) {
  Document doc = buildRecipe(*exampleRecipe("fig7-trefoil")).value();
  // fig7's keys are N, B, T: put key 1 just outside and just inside the minimum from N.
  const SetKeyDirectionOp ok{1, turned({0, 1, 0}, kMinKeySeparation * 1.01)};
  EXPECT_TRUE(validateOp(doc, ok).empty());
  const SetKeyDirectionOp tooClose{1, turned({0, 1, 0}, kMinKeySeparation * 0.99)};
  const std::vector<Problem> p = validateOp(doc, tooClose);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NE(p[0].message.find("rad apart"), std::string::npos) << p[0].message;
  // Every document the old rule (1 - cos < 1e-9, 4.47e-5 rad) accepted is still accepted.
  EXPECT_LT(kMinKeySeparation, std::acos(1 - 1e-9));
}

// Keys as close as validation allows: the weights must not swing from one key to the other
// within a few 1e-5 rad of light (issue 11: GPU and reference differed by 0.47 at the tie).
TEST(KeySeparation, WeightsStayWellConditionedAtTheMinimumSeparation) {
  const std::vector<Vec3> keys = {
      {0, 0, 1}, turned({1, 0, 0}, kMinKeySeparation * 1.01), {1, 0, 0.3}, {-0.4, 0.9, 0.2}};
  const KeyBlender b(keys);
  // Sweep the light across the pair, 1e-6 rad a step, from -1e-3 to 1e-3 rad about N.
  double steepest = 0;
  BlendWeights last = b.weights(turned({1, 0, 0}, -1e-3));
  for (int i = -999; i <= 1000; ++i) {
    const BlendWeights w = b.weights(turned({1, 0, 0}, i * 1e-6));
    double sum = 0;
    for (int k = 0; k < w.count; ++k) sum += w[k];
    ASSERT_NEAR(sum, 1.0, 1e-12);
    steepest = std::max(steepest, weightDistance(w, last) / 1e-6);
    last = w;
  }
  // A slope of 1 / kKeyMergeAngle moves a weight by 1e-4 for float32's 1e-7 rad.
  EXPECT_LT(steepest, 1.0 / kKeyMergeAngle) << "weights change by " << steepest << " per rad";
  // The merged pair shares its weight; a float32 light gives the same weights to 1e-4.
  const Vec3 tie = turned({1, 0, 0}, kMinKeySeparation * 0.505);
  const BlendWeights w = b.weights(tie);
  EXPECT_NEAR(w[0], w[1], 1e-12);
  const BlendWeights f = b.weights(Vec3(glm::vec3(tie)));
  EXPECT_LT(weightDistance(w, f), 1e-4);
}

TEST(KeySeparation, KeysFartherThanTheMergeAngleBlendAsBefore) {
  const std::vector<Vec3> keys = {
      {0, 0, 1}, turned({1, 0, 0}, kKeyMergeAngle * 1.5), {1, 0, 0.3}, {-0.4, 0.9, 0.2}};
  const KeyBlender b(keys);
  EXPECT_FALSE(b.merged());
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(b.weights(keys[k])[k], 1.0, 1e-9) << k;
}

TEST(KeySeparation, AChainOfCloseKeysIsOneGroup) {
  const std::vector<Vec3> keys = {{0, 0, 1},
                                  turned({1, 0, 0}, 0.9 * kKeyMergeAngle),
                                  turned({1, 0, 0}, 1.8 * kKeyMergeAngle),
                                  {1, 0, 0.3}};
  const KeyBlender b(keys);
  ASSERT_TRUE(b.merged());
  EXPECT_EQ(b.groupOf(1), 0);
  EXPECT_EQ(b.groupOf(2), 0);
  EXPECT_EQ(b.groupOf(3), 3);
  const BlendWeights w = b.weights(Vec3(0, 0, 1));
  EXPECT_NEAR(w[0] + w[1] + w[2] + w[3], 1.0, 1e-12);
  EXPECT_NEAR(w[0], w[1], 1e-15);
  EXPECT_NEAR(w[1], w[2], 1e-15);
  // Every key in one group: all share the weight everywhere.
  const KeyBlender one(std::vector<Vec3>{{0, 0, 1}, turned({0, 1, 0}, 1e-4)});
  EXPECT_EQ(one.mode(), BlendMode::Single);
  EXPECT_NEAR(one.weights(Vec3(1, 0, 0.1))[1], 0.5, 1e-15);
}

}  // namespace
}  // namespace glint
