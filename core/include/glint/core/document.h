// The highlight document: scene + highlight + version (its ops are in ops.h; the server keeps the
// log and each author's undo, docs/architecture.md).
//
// A highlight is a set of lighting configurations (paper section 2: "the set of highlight
// features associated with a light key-direction is called a lighting configuration"). All
// configurations share the control-point angles, so their curves blend per control point (the
// paper's 3D-texture layout: one slice per control point, one texel per configuration), and
// share the layer size, so their layers stack into one texture array.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "glint/core/layer.h"
#include "glint/core/polar_curve.h"
#include "glint/core/types.h"

namespace glint {

/// How a configuration's layers are addressed inside the curve (docs/model.md "Texture lookup
/// normalised by the curve").
enum class Parameterisation { Polar, Cartesian };

/// The two multiplicative layers (paper section 4).
enum class LayerKind { Color, Intensity };

struct Configuration {
  std::string name;
  /// Key-direction in the local frame (T, B, N), unit length, z >= 0.
  Vec3 key{0, 0, 1};
  /// One control point per shared angle (Highlight::angles).
  std::vector<ControlPoint> points;
  Parameterisation parameterisation = Parameterisation::Polar;
  ColorLayer color;
  IntensityLayer intensity;

  bool operator==(const Configuration&) const = default;
};

struct Highlight {
  /// Control-point angles, sorted, in [0, 2pi), shared by every configuration.
  std::vector<double> angles;
  /// Width and height of every layer of every configuration.
  int layerSize = kDefaultLayerSize;
  std::vector<Configuration> configs;
  /// The configuration the tools edit by default.
  int selected = 0;

  bool operator==(const Highlight&) const = default;
};

/// A directional light; `direction` points from the surface towards the light (world space).
struct DirectionalLight {
  Vec3 direction{0.3, 0.5, 1.0};
  Rgb color{1, 1, 1};
  bool operator==(const DirectionalLight&) const = default;
};

/// Orbit camera around a look-at point, angles in degrees. The eye sits at
/// target + distance * (sin yaw cos pitch, sin pitch, cos yaw cos pitch) and looks at `target`
/// with +Y up (camera.h has the eye and the matrices).
struct Camera {
  double yaw = 0;
  double pitch = 0;
  double distance = 3;
  double fovY = 40;
  /// The point the camera orbits and looks at (world space); the origin unless the view was
  /// panned. Every mesh is scaled into the unit sphere at the origin (renderer/mesh.h), so a
  /// target further than kMaxCameraTarget from the origin only ever shows the background:
  /// validation refuses it.
  Vec3 target{0, 0, 0};
  bool operator==(const Camera&) const = default;
};

/// The farthest a camera's target may be from the origin: 10 radii of the unit sphere that holds
/// every mesh (Camera::target).
inline constexpr double kMaxCameraTarget = 10;

inline constexpr int kMaxLights = 8;

struct Scene {
  Rgb diffuse{0.18, 0.18, 0.18};
  std::vector<DirectionalLight> lights{DirectionalLight{}};
  /// Procedural mesh name ("sphere", "torus", "vase", "plane") or an imported mesh's id.
  std::string mesh = "sphere";
  Camera camera;
  Rgb background{0.05, 0.05, 0.06};
  /// Degrees by which every mesh tangent is turned about its normal before shading: turns the
  /// highlight's orientation on the surface without editing the mesh.
  double tangentRotation = 0;
  bool operator==(const Scene&) const = default;
};

struct Document {
  std::string name = "untitled";
  std::string description;
  Scene scene;
  Highlight highlight;
  /// Number of ops applied since creation; every applied op increments it by one.
  std::uint64_t version = 0;

  bool operator==(const Document&) const = default;
};

/// A configuration with a circle of `radius` on `angleCount` angles and constant layers.
Configuration makeConfiguration(std::string name, Vec3 key, int angleCount, double radius,
                                int layerSize, Rgb color, double intensity);

}  // namespace glint
