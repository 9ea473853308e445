#include <cmath>
#include <numeric>
#include <random>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "glint/core/blend.h"
#include "test_util.h"

namespace glint {
namespace {

void expectPartitionOfUnity(const BlendWeights& w) {
  double sum = 0;
  for (int k = 0; k < w.count; ++k) {
    ASSERT_TRUE(std::isfinite(w[k]));
    EXPECT_GE(w[k], 0.0);
    sum += w[k];
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);
}

double weightDistance(const BlendWeights& a, const BlendWeights& b) {
  double d = 0;
  for (int k = 0; k < a.count; ++k) d = std::max(d, std::abs(a[k] - b[k]));
  return d;
}

const std::vector<Vec3> kCanonical = {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}};

TEST(Blend, SingleKeyAlwaysWeighsOne) {
  const std::vector<Vec3> keys = {{0, 0, 1}};
  KeyBlender b(keys);
  EXPECT_EQ(b.mode(), BlendMode::Single);
  EXPECT_EQ(b.weights({1, 2, -3})[0], 1.0);
}

TEST(Blend, CanonicalKeysUseSquaredCosines) {
  KeyBlender b(kCanonical);
  ASSERT_EQ(b.mode(), BlendMode::Canonical);
  const Vec3 l = glm::normalize(Vec3(1, 2, 3));
  const BlendWeights w = b.weights(l * 5.0);  // unnormalised input
  EXPECT_NEAR(w[0], l.z * l.z, 1e-12);
  EXPECT_NEAR(w[1], l.x * l.x, 1e-12);
  EXPECT_NEAR(w[2], l.y * l.y, 1e-12);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(b.weights(kCanonical[k])[k], 1.0, 1e-15);
  // Halfway between the normal and the bitangent: equal weights.
  const BlendWeights half = b.weights(glm::normalize(Vec3(0, 1, 1)));
  EXPECT_NEAR(half[0], 0.5, 1e-12);
  EXPECT_NEAR(half[2], 0.5, 1e-12);
  EXPECT_NEAR(half[1], 0.0, 1e-12);
}

std::vector<std::vector<Vec3>> generalKeySets() {
  return {
      {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}},  // N and the compass
      {{0, 0, 1}, {0.7, 0, 0.7}},                                 // two keys: an arc
      {{0, 0, 1}, {1, 0, 0}, {-1, 0, 0}},                         // on one great circle
      {{0, 0, 1}, {0.5, 0.5, 0.7}, {-0.6, 0.3, 0.7}, {0.1, -0.8, 0.6}, {0.9, 0.1, 0.1}},
      {{0.3, 0.3, 1}, {1, 0, 0}, {0, 1, 0}},  // not the canonical
      {{0, 0, 1},
       {0.7, 0.7, 0.1},
       {0.7, -0.7, 0.1},
       {-0.7, 0.7, 0.1},
       {-0.7, -0.7, 0.1},
       {0.5, 0, 0.86},
       {-0.5, 0, 0.86},
       {0, 0.5, 0.86}},  // cocircular rings
  };
}

TEST(Blend, GeneralKeysArePartitionsOfUnityExactAtKeys) {
  std::mt19937 rng(11);
  for (const auto& keys : generalKeySets()) {
    KeyBlender b(keys);
    EXPECT_NE(b.mode(), BlendMode::Canonical);
    for (std::size_t k = 0; k < keys.size(); ++k) {
      const BlendWeights w = b.weights(keys[k]);
      EXPECT_NEAR(w[static_cast<int>(k)], 1.0, 1e-9) << "key " << k;
    }
    for (int i = 0; i < 3000; ++i) expectPartitionOfUnity(b.weights(test::randomDirection(rng)));
  }
}

TEST(Blend, WeightsAreContinuousInTheLight) {
  std::mt19937 rng(12);
  auto sets = generalKeySets();
  sets.push_back(kCanonical);
  for (const auto& keys : sets) {
    KeyBlender b(keys);
    for (int i = 0; i < 3000; ++i) {
      const Vec3 l = test::randomDirection(rng);
      if (l.z < -0.999) continue;  // -N is the one point where weights jump
      const Vec3 nudged = glm::normalize(l + 1e-7 * test::randomDirection(rng));
      // Weights are Lipschitz away from -N: a 1e-7 step moves them by far less than 1e-3.
      EXPECT_LT(weightDistance(b.weights(l), b.weights(nudged)), 1e-3)
          << "l = " << l.x << " " << l.y << " " << l.z;
    }
  }
}

TEST(Blend, BelowTheHorizonAndStraightDownAreFinite) {
  KeyBlender b(generalKeySets()[3]);
  expectPartitionOfUnity(b.weights({0, 0, -1}));
  expectPartitionOfUnity(b.weights({0.3, 0.1, -0.9}));
  expectPartitionOfUnity(b.weights({0, 0, 0}));
  expectPartitionOfUnity(b.weights({NAN, 0, 1}));
  // Below the horizon a light uses its projection onto the horizon.
  const BlendWeights below = b.weights({0.6, 0.8, -0.5});
  const BlendWeights horizon = b.weights({0.6, 0.8, 0});
  EXPECT_LT(weightDistance(below, horizon), 1e-12);
}

TEST(Blend, TriangulationCoversTheHullOfTheCompass) {
  KeyBlender b(generalKeySets()[0]);
  ASSERT_EQ(b.mode(), BlendMode::Triangulated);
  EXPECT_EQ(b.triangles().size(), 4u);  // N in the middle of four horizon keys
  // A light between N and the tangent key weighs only those two.
  const BlendWeights w = b.weights(glm::normalize(Vec3(1, 0, 1)));
  EXPECT_GT(w[0], 0.3);
  EXPECT_GT(w[1], 0.3);
  EXPECT_NEAR(w[0] + w[1], 1.0, 1e-12);
}

TEST(Blend, DuplicateKeysStayWellDefined) {
  const std::vector<Vec3> keys = {{0, 0, 1}, {0, 0, 1}, {1, 0, 0}};
  KeyBlender b(keys);
  std::mt19937 rng(5);
  for (int i = 0; i < 100; ++i) expectPartitionOfUnity(b.weights(test::randomDirection(rng)));
}

TEST(Blend, StereographicRoundTrip) {
  std::mt19937 rng(6);
  for (int i = 0; i < 100; ++i) {
    const Vec3 d = test::randomUpperDirection(rng);
    EXPECT_NEAR(glm::distance(directionFromStereographic(stereographicFromDirection(d)), d), 0,
                1e-12);
  }
}

}  // namespace
}  // namespace glint
