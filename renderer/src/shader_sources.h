// The GLSL files of shaders/, embedded at build time (cmake/EmbedShaders.cmake).
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace glint::renderer {

struct ShaderFile {
  const char* path;  ///< "shaders/highlight.frag"
  const char* text;
};

extern const std::vector<ShaderFile> kShaderFiles;

/// The embedded text of a shader file by its path; empty when unknown.
inline std::string_view shaderText(std::string_view path) {
  for (const ShaderFile& f : kShaderFiles)
    if (path == f.path) return f.text;
  return {};
}

}  // namespace glint::renderer
