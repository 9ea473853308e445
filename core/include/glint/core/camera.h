// The orbit camera's geometry (document.h, Camera): where the eye is and the view and projection
// matrices, in one place for the renderer (every view, the G-buffer the pick reads), the
// reference evaluator's tests and the studio's twin (web/js/app.js, panning).
//
// The eye orbits the look-at point t = Camera::target at distance d, yaw psi about +Y and pitch
// theta up from the horizontal plane:
//
//   eye = t + d (sin psi cos theta, sin theta, cos psi cos theta)
//
// and looks at t with +Y up: the view matrix is glm::lookAt(eye, t, +Y), the right-handed OpenGL
// convention (the camera looks down its -Z; right is +X, up is +Y). With t = 0 this is the orbit
// about the origin the camera always had, to the bit: eye = 0 + d (...) adds exact zeros.
//
// Panning moves t (and the eye with it) in the camera's screen plane; the studio scales a drag of
// p pixels to p * 2 d tan(fovY / 2) / H world units (H the view's height in pixels), the size of
// a pixel at the target's depth d, so the point under the pointer at that depth stays there.
#pragma once

#include <cmath>

#include <glm/ext/matrix_clip_space.hpp>
#include <glm/ext/matrix_transform.hpp>
#include <glm/mat4x4.hpp>

#include "glint/core/document.h"
#include "glint/core/types.h"

namespace glint {

/// The near and far planes of every camera's projection (world units; the unit sphere that holds
/// every mesh is seen from distances 0.1 to 1000 at most: validate.cpp).
inline constexpr double kCameraNear = 0.05;
inline constexpr double kCameraFar = 100;

/// eye - target: the orbit's offset, d (sin psi cos theta, sin theta, cos psi cos theta).
inline Vec3 orbitOffset(const Camera& camera) {
  const double yaw = glm::radians(camera.yaw), pitch = glm::radians(camera.pitch);
  return camera.distance *
         Vec3(std::sin(yaw) * std::cos(pitch), std::sin(pitch), std::cos(yaw) * std::cos(pitch));
}

/// The eye's position in world space: target + orbitOffset.
inline Vec3 cameraEye(const Camera& camera) {
  return camera.target + orbitOffset(camera);
}

/// World to view space: looking from cameraEye at the target, +Y up.
inline glm::dmat4 viewFromWorld(const Camera& camera) {
  return glm::lookAt(cameraEye(camera), camera.target, Vec3(0, 1, 0));
}

/// View to clip space: a perspective of vertical field fovY (degrees) and width / height
/// `aspect`, OpenGL's clip cube (z in [-1, 1]), between kCameraNear and kCameraFar.
inline glm::dmat4 clipFromView(const Camera& camera, double aspect) {
  return glm::perspective(glm::radians(camera.fovY), aspect, kCameraNear, kCameraFar);
}

}  // namespace glint
