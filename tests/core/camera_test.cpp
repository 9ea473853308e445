// The orbit camera (camera.h): a target moves the look-at point, the target projects to the
// frame's centre, and without one the matrices are those of the orbit about the origin.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "glint/core/camera.h"
#include "glint/core/ops.h"
#include "glint/core/validate.h"

namespace glint {
namespace {

/// Where `world` lands in normalised device coordinates (x right, y up, in [-1, 1]).
Vec2 ndcOf(const Camera& camera, double aspect, Vec3 world) {
  const glm::dvec4 clip =
      clipFromView(camera, aspect) * viewFromWorld(camera) * glm::dvec4(world, 1);
  return Vec2(clip.x, clip.y) / clip.w;
}

TEST(Camera, WithoutATargetTheViewIsTheOrbitAboutTheOrigin) {
  for (const Camera base : {Camera{}, Camera{37, -20, 4.5, 30}, Camera{-200, 89, 0.1, 170}}) {
    // The orbit as the renderer computed it before cameras had a target.
    const double yaw = glm::radians(base.yaw), pitch = glm::radians(base.pitch);
    const Vec3 eye = base.distance * Vec3(std::sin(yaw) * std::cos(pitch), std::sin(pitch),
                                          std::cos(yaw) * std::cos(pitch));
    EXPECT_EQ(cameraEye(base), eye);
    EXPECT_EQ(viewFromWorld(base), glm::lookAt(eye, Vec3(0), Vec3(0, 1, 0)));
  }
}

TEST(Camera, TheTargetProjectsToTheFramesCentre) {
  Camera camera{30, 15, 2.5, 40, Vec3(0.4, -0.3, 0.2)};
  const Vec2 centre = ndcOf(camera, 1.6, camera.target);
  EXPECT_NEAR(centre.x, 0, 1e-12);
  EXPECT_NEAR(centre.y, 0, 1e-12);
  // The eye keeps its orbit offset from the target: panning moves both alike.
  EXPECT_NEAR(glm::length(cameraEye(camera) - camera.target), camera.distance, 1e-12);
  Camera unpanned = camera;
  unpanned.target = Vec3(0);
  const Vec3 moved = cameraEye(camera) - cameraEye(unpanned);
  EXPECT_NEAR(glm::length(moved - camera.target), 0, 1e-12);
}

TEST(Camera, APanInTheScreenPlaneMovesTheOriginByThePixelsAtTheTargetsDepth) {
  // The studio's pan: p pixels of an H-pixel-high view move the target by p 2 d tan(fovY / 2) / H
  // along the camera's right (camera.h); the origin, at the target's depth, then moves p pixels
  // the other way.
  Camera camera{0, 0, 3, 40};
  const double height = 512, pixels = 40;
  const double perPixel = 2 * camera.distance * std::tan(glm::radians(camera.fovY) / 2) / height;
  camera.target = Vec3(pixels * perPixel, 0, 0);
  const Vec2 origin = ndcOf(camera, 1, Vec3(0));
  EXPECT_NEAR(origin.x * height / 2, -pixels, 1e-9);
  EXPECT_NEAR(origin.y, 0, 1e-12);
}

TEST(Camera, TheTargetIsValidated) {
  auto problemsOf = [](Vec3 target) {
    Camera camera;
    camera.target = target;
    return validateOp(Document{}, SetCameraOp{camera});
  };
  EXPECT_TRUE(problemsOf(Vec3(0.5, -2, 9)).empty());
  EXPECT_TRUE(problemsOf(Vec3(0, 0, kMaxCameraTarget)).empty());
  for (Vec3 bad : {Vec3(0, 0, 10.001), Vec3(8, 8, 0), Vec3(NAN, 0, 0),
                   Vec3(0, std::numeric_limits<double>::infinity(), 0), Vec3(1e308, 1e308, 0)}) {
    const auto problems = problemsOf(bad);
    ASSERT_EQ(problems.size(), 1u) << bad.x << " " << bad.y << " " << bad.z;
    EXPECT_EQ(problems[0].pointer, "/camera/target");
  }
  Document doc;
  doc.scene.camera.target = Vec3(11, 0, 0);
  const auto problems = validateDocument(doc);
  ASSERT_FALSE(problems.empty());
  EXPECT_EQ(problems[0].pointer, "/scene/camera/target");
  EXPECT_NE(problems[0].message.find("at most 10"), std::string::npos) << problems[0].message;
}

}  // namespace
}  // namespace glint
