#include "glint/server/exports.h"

#include <nlohmann/json.hpp>

#include "glint/protocol/base64.h"
#include "glint/protocol/codec.h"
#include "glint/renderer/feature_set.h"
#include "glint/renderer/gpu_data.h"
#include "glint/renderer/program_source.h"

namespace glint::server {

namespace {

using nlohmann::json;

std::string floatsBase64(const std::vector<float>& values) {
  return protocol::encodeFloats(values);
}

}  // namespace

Result<json> documentBundle(const Document& doc) {
  json images = json::object();
  const int n = doc.highlight.layerSize;
  for (std::size_t k = 0; k < doc.highlight.configs.size(); ++k) {
    const Configuration& c = doc.highlight.configs[k];
    renderer::ImageRgbaF color{n, n, std::vector<float>(static_cast<std::size_t>(n) * n * 4)};
    renderer::ImageRgbaF intensity = color;
    for (int y = 0; y < n; ++y) {
      for (int x = 0; x < n; ++x) {
        // Image row 0 is the top: layer row n - 1 (b = 1).
        const std::size_t i = (static_cast<std::size_t>(n - 1 - y) * n + x) * 4;
        const glm::vec3 rgb = c.color.at(x, y);
        const float v = c.intensity.at(x, y);
        for (int ch = 0; ch < 3; ++ch) {
          color.pixels[i + ch] = rgb[ch];
          intensity.pixels[i + ch] = v;
        }
        color.pixels[i + 3] = intensity.pixels[i + 3] = 1;
      }
    }
    const std::string base = "configs/" + std::to_string(k) + "/";
    for (const auto& [name, image] :
         {std::pair{"color.png", &color}, {"intensity.png", &intensity}}) {
      Result<std::vector<std::uint8_t>> png =
          renderer::encodeImage(renderer::ImageFileType::Png, *image);
      if (!png) return png.problems();
      images[base + name] = protocol::encodeBase64(png.value());
    }
  }
  return json{{"format", "glint-bundle"},
              {"version", 1},
              {"document", protocol::encodeDocument(doc)},
              {"images", std::move(images)}};
}

Result<json> standaloneShader(const Document& doc) {
  const renderer::FeatureSet features = renderer::featuresOf(
      doc, renderer::RenderKnobs{renderer::ViewCode::Model, renderer::CurveCode::Exact});
  const renderer::ShaderVariant variant = renderer::variantOf(features);
  const renderer::ProgramSource source = renderer::programSource(variant);
  if (source.vertex.empty() || source.fragment.empty())
    return Problem{"", "the shader sources are not embedded in this build"};
  const renderer::GpuHighlight packed = renderer::packHighlight(doc.highlight, 0);
  json uniforms = json::array();
  for (const renderer::UniformValue& u : renderer::documentUniforms(packed, features, doc.scene))
    uniforms.push_back({{"name", u.name}, {"type", u.type}, {"value", u.values}});
  return json{
      {"format", "glint-shader"},
      {"version", 1},
      {"feature_set", renderer::describe(features)},
      {"program", renderer::cacheKey(variant)},
      {"vertex", {{"path", source.vertexPath}, {"source", source.vertex}}},
      {"fragment", {{"path", source.fragmentPath}, {"source", source.fragment}}},
      {"attributes",
       {{{"location", 0}, {"name", "aPosition"}, {"type", "vec3"}},
        {{"location", 1}, {"name", "aNormal"}, {"type", "vec3"}},
        {{"location", 2}, {"name", "aTangent"}, {"type", "vec3"}}}},
      {"storage_buffers",
       {{{"binding", 0},
         {"name", "CurveBuffer"},
         {"layout", "std430 vec4[]: configs x points power-basis segments, then points angles"},
         {"encoding", "f32le-base64"},
         {"data", floatsBase64(packed.curveValues)}}}},
      {"textures",
       {{{"uniforms", {"uLayersPolar", "uLayersCartesian"}},
         {"target", "GL_TEXTURE_2D_ARRAY"},
         {"internal_format", "GL_RGBA16F"},
         {"width", packed.layerSize},
         {"height", packed.layerSize},
         {"layers", packed.configCount},
         {"samplers",
          {{"uLayersPolar", "GL_LINEAR, wrap S GL_REPEAT, wrap T GL_CLAMP_TO_EDGE"},
           {"uLayersCartesian", "GL_LINEAR, wrap S and T GL_CLAMP_TO_EDGE"}}},
         {"texels",
          "RGBA float: colour in RGB, intensity in A, row 0 first, slice per configuration"},
         {"encoding", "f32le-base64"},
         {"data", floatsBase64(packed.layerTexels)}}}},
      {"uniforms", std::move(uniforms)},
      {"host_uniforms",
       {{{"name", "uClipFromWorld"}, {"type", "mat4"}, {"meaning", "projection * view"}},
        {{"name", "uEye"}, {"type", "vec3"}, {"meaning", "camera position, world space"}},
        {{"name", "uLightDirection[i]"},
         {"type", "vec3"},
         {"meaning", "unit direction towards light i, world space"}},
        {{"name", "uLightColor[i]"}, {"type", "vec3"}, {"meaning", "linear RGB"}},
        {{"name", "uLightCount"},
         {"type", "int"},
         {"meaning", "the number of lights, 1 to 8 (declared only when lights > 1)"}},
        {{"name", "uEncodeSrgb"},
         {"type", "bool"},
         {"meaning", "true: write sRGB-encoded colour; false: linear (into an sRGB framebuffer)"}},
        {{"name", "uLocalLight"}, {"type", "vec3"}, {"meaning", "plane view only"}},
        {{"name", "uPlaneExtent"}, {"type", "float"}, {"meaning", "plane view only"}}}},
      {"lights", features.lightCount}};
}

Result<SetLayerOp> layerFromImage(const renderer::ImageRgbaF& image, int config, LayerKind layer) {
  if (image.width < 1 || image.height < 1 ||
      image.pixels.size() != static_cast<std::size_t>(image.width) * image.height * 4)
    return Problem{"", "the image has no pixels"};
  SetLayerOp op;
  op.config = config;
  op.layer = layer;
  op.width = image.width;
  op.height = image.height;
  const int channels = layer == LayerKind::Color ? 3 : 1;
  op.pixels.resize(static_cast<std::size_t>(image.width) * image.height * channels);
  for (int y = 0; y < image.height; ++y) {
    const int row = image.height - 1 - y;  // image top -> layer top
    for (int x = 0; x < image.width; ++x) {
      const float* p = &image.pixels[(static_cast<std::size_t>(y) * image.width + x) * 4];
      float* out = &op.pixels[(static_cast<std::size_t>(row) * image.width + x) * channels];
      if (channels == 3) {
        out[0] = p[0];
        out[1] = p[1];
        out[2] = p[2];
      } else {
        out[0] = 0.2126f * p[0] + 0.7152f * p[1] + 0.0722f * p[2];
      }
    }
  }
  return op;
}

}  // namespace glint::server
