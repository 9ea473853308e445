#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "glint/core/frame.h"
#include "test_util.h"

namespace glint {
namespace {

void expectOrthonormal(const LocalFrame& f) {
  EXPECT_NEAR(glm::length(f.tangent), 1.0, 1e-12);
  EXPECT_NEAR(glm::length(f.bitangent), 1.0, 1e-12);
  EXPECT_NEAR(glm::length(f.normal), 1.0, 1e-12);
  EXPECT_NEAR(glm::dot(f.tangent, f.normal), 0.0, 1e-12);
  EXPECT_NEAR(glm::dot(f.tangent, f.bitangent), 0.0, 1e-12);
  EXPECT_NEAR(glm::dot(f.bitangent, f.normal), 0.0, 1e-12);
  // Right-handed: B = N x T.
  EXPECT_NEAR(glm::distance(glm::cross(f.normal, f.tangent), f.bitangent), 0.0, 1e-12);
}

TEST(LocalFrame, GramSchmidtKeepsTheTangentsDirection) {
  const LocalFrame f = makeLocalFrame({0, 0, 2}, {3, 0, 1});  // unnormalised, not orthogonal
  expectOrthonormal(f);
  EXPECT_FALSE(f.tangentFromFallback);
  EXPECT_NEAR(f.tangent.x, 1.0, 1e-12);
  EXPECT_NEAR(f.bitangent.y, 1.0, 1e-12);
}

TEST(LocalFrame, DegenerateTangentsFallBackToDuffsBasis) {
  for (Vec3 t : {Vec3(0, 0, 0), Vec3(0, 0, 5), Vec3(0, 0, -1), Vec3(1e-9, 0, 1), Vec3(NAN, 0, 0),
                 Vec3(INFINITY, 1, 0)}) {
    const LocalFrame f = makeLocalFrame({0, 0, 1}, t);
    expectOrthonormal(f);
    EXPECT_TRUE(f.tangentFromFallback);
  }
}

TEST(LocalFrame, ZeroOrNonFiniteNormalIsStillAFrame) {
  for (Vec3 n : {Vec3(0, 0, 0), Vec3(NAN, 1, 0), Vec3(1e-300, 0, 0)}) {
    const LocalFrame f = makeLocalFrame(n, {1, 0, 0});
    expectOrthonormal(f);
  }
}

// The "bad vectors" of Duff et al. 2017 (section 3): normals close to -Z that break Frisvad's
// basis in float, and a few near the poles and axes.
TEST(LocalFrame, DuffEtAlBadVectors) {
  const Vec3 bad[] = {
      {0.00038527316, 0.00038460016, -0.99999988079},
      {-0.00019813581, -0.00008946839, -0.99999997635},
      {0.0, 0.0, -1.0},
      {0.0, 0.0, 1.0},
      {1e-10, -1e-10, -1.0},
      {-0.0, 0.0, -0.0 + 1e-300},
      {1.0, 0.0, 0.0},
      {0.0, 1.0, 0.0},
  };
  for (Vec3 n : bad) {
    const Vec3 unit = makeLocalFrame(n, {0, 0, 0}).normal;
    const Vec3 t = tangentFromNormal(unit);
    EXPECT_NEAR(glm::length(t), 1.0, 1e-9) << n.x << " " << n.y << " " << n.z;
    EXPECT_NEAR(glm::dot(t, unit), 0.0, 1e-9);
    expectOrthonormal(makeLocalFrame(n, {0, 0, 0}));
  }
}

TEST(LocalFrame, RandomFramesAreOrthonormal) {
  std::mt19937 rng(7);
  for (int i = 0; i < 2000; ++i) {
    expectOrthonormal(
        makeLocalFrame(test::randomDirection(rng) * 3.0, test::randomDirection(rng) * 0.1));
  }
}

TEST(Mirror, ReflectsAboutTheNormal) {
  const Vec3 r = mirrorDirection({0, 0, 1}, glm::normalize(Vec3(1, 0, 1)));
  EXPECT_NEAR(glm::distance(r, glm::normalize(Vec3(-1, 0, 1))), 0.0, 1e-12);
}

TEST(SketchPlane, FrameIsOrthonormalAndFollowsTheFormula) {
  const LocalFrame f = makeLocalFrame({0, 0, 1}, {1, 0, 0});
  const Vec3 r = glm::normalize(Vec3(0.2, 0.3, 1));
  const SketchPlaneFrame p = makeSketchPlaneFrame(f, r);
  EXPECT_FALSE(p.usedBitangent);
  EXPECT_NEAR(glm::distance(p.x, glm::normalize(glm::cross(f.tangent, r))), 0.0, 1e-12);
  EXPECT_NEAR(glm::distance(p.y, glm::cross(r, p.x)), 0.0, 1e-12);
  EXPECT_NEAR(glm::dot(p.x, p.r), 0.0, 1e-12);
}

TEST(SketchPlane, MirrorAlongTangentUsesTheBitangentWithoutNaN) {
  const LocalFrame f = makeLocalFrame({0, 0, 1}, {1, 0, 0});
  for (Vec3 r : {Vec3(1, 0, 0), Vec3(-1, 0, 0), Vec3(1, 1e-7, 1e-7)}) {
    const SketchPlaneFrame p = makeSketchPlaneFrame(f, r);
    EXPECT_TRUE(p.usedBitangent);
    EXPECT_TRUE(isFinite(p.x) && isFinite(p.y));
    EXPECT_NEAR(glm::length(p.x), 1.0, 1e-9);
    EXPECT_NEAR(glm::dot(p.x, p.r), 0.0, 1e-9);
  }
  // Just above the threshold the tangent is used: the seam is at |T x R| = kPlaneFrameEpsilon.
  const SketchPlaneFrame above = makeSketchPlaneFrame(f, glm::normalize(Vec3(1, 0, 2e-5)));
  EXPECT_FALSE(above.usedBitangent);
}

TEST(SketchPlane, SeamOnlyWhereTheLightIsOnTheHorizon) {
  // |T x R| >= N.L for unit vectors, so a lit point (N.L > eps) never reaches the seam.
  std::mt19937 rng(3);
  for (int i = 0; i < 20000; ++i) {
    const LocalFrame f = makeLocalFrame(test::randomDirection(rng), test::randomDirection(rng));
    const Vec3 l = test::randomDirection(rng);
    const double nDotL = glm::dot(f.normal, l);
    const Vec3 r = mirrorDirection(f.normal, l);
    EXPECT_GE(glm::length(glm::cross(f.tangent, r)) + 1e-12, std::abs(nDotL));
  }
}

TEST(PlaneCoordinates, ViewOnTheMirrorIsTheCentre) {
  const LocalFrame f = makeLocalFrame({0, 0, 1}, {1, 0, 0});
  const Vec3 l = glm::normalize(Vec3(0.3, -0.2, 1));
  const Vec3 r = mirrorDirection(f.normal, l);
  const PlaneCoords c = planeCoordinates(makeSketchPlaneFrame(f, r), r);
  EXPECT_NEAR(c.radius, 0.0, 1e-12);
  EXPECT_NEAR(c.z, 1.0, 1e-12);
  EXPECT_GE(c.theta, 0.0);
  EXPECT_LT(c.theta, kTwoPi);
}

TEST(PlaneCoordinates, RadiusIsTheSineOfTheAngleOffR) {
  const LocalFrame f = makeLocalFrame({0, 0, 1}, {1, 0, 0});
  const SketchPlaneFrame p = makeSketchPlaneFrame(f, {0, 0, 1});
  const double angle = 0.3;
  const PlaneCoords c = planeCoordinates(p, {std::sin(angle), 0, std::cos(angle)});
  EXPECT_NEAR(c.radius, std::sin(angle), 1e-12);
  EXPECT_NEAR(c.z, std::cos(angle), 1e-12);
}

}  // namespace
}  // namespace glint
