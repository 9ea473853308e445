// What a shader variant is, without GL: the full GLSL text of its two stages and the values of
// the uniforms that carry a document's highlight. The renderer compiles exactly this text and
// sets exactly these uniforms; the server's shader export hands the same to other programs, so
// the two cannot drift.
#pragma once

#include <string>
#include <vector>

#include "glint/core/document.h"
#include "glint/renderer/feature_set.h"
#include "glint/renderer/gpu_data.h"

namespace glint::renderer {

struct ProgramSource {
  std::string vertexPath;    ///< "shaders/mesh.vert" or "shaders/plane.vert"
  std::string vertex;        ///< "#version 430 core", the variant's defines, #line 1 1, the file
  std::string fragmentPath;  ///< "shaders/highlight.frag"
  std::string fragment;
};

/// The sources of a variant; empty texts when a file is not embedded.
ProgramSource programSource(const ShaderVariant& variant);

/// One uniform: GLSL type name ("int", "uint", "float", "vec2", "vec3", "vec4", "ivec2", "ivec3")
/// and its components (ints stored exactly as doubles).
struct UniformValue {
  std::string name;  ///< "uPointCount", "uConstantLayer[2]", ...
  std::string type;
  std::vector<double> values;
};

/// The uniforms that depend on the document (not on the camera, lights or output): curve
/// bounds and counts (the configuration count where the variant leaves it to a uniform), the
/// Cartesian mask of a mixed variant, tangent rotation, constant layers, the blend's data,
/// diffuse, background. `features` is the document's (valid, canonical) feature set.
std::vector<UniformValue> documentUniforms(const GpuHighlight& packed, const FeatureSet& features,
                                           const Scene& scene);

}  // namespace glint::renderer
