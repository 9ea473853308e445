#include "glint/renderer/renderer.h"

#include "glint/renderer/program_source.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <map>
#include <string>

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <glm/mat4x4.hpp>

#include "glint/core/blend.h"
#include "glint/core/camera.h"
#include "glint/renderer/gpu_data.h"
#include "glint/renderer/image.h"
#include "glint/renderer/mesh.h"
#include "shader_sources.h"

namespace glint::renderer {

namespace {

constexpr int kMaxFrameSide = 8192;

struct GpuMesh {
  GLuint vao = 0, vbo = 0, ibo = 0;
  GLsizei indexCount = 0;
};

struct Target {
  int width = 0, height = 0;
  bool srgb8 = true;
  int colorAttachments = 1;
  GLuint fbo = 0, depth = 0;
  GLuint color[4] = {0, 0, 0, 0};
};

std::string shaderLog(GLuint shader) {
  GLint length = 0;
  glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
  std::string log(static_cast<std::size_t>(std::max(length, 1)), '\0');
  glGetShaderInfoLog(shader, length, nullptr, log.data());
  return log;
}

// Compiles one stage of programSource (program_source.h): its #line makes compiler messages name
// the file's own line numbers (source-string 1).
Result<GLuint> compile(GLenum stage, const std::string& path, const std::string& source) {
  if (source.empty()) return Problem{"", "shader not embedded: " + path};
  GLuint shader = glCreateShader(stage);
  const char* src = source.c_str();
  glShaderSource(shader, 1, &src, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    std::string log = shaderLog(shader);
    glDeleteShader(shader);
    return Problem{"", path + " (source 1 = this file): " + log};
  }
  return shader;
}

void uniform1i(GLuint p, const char* name, int v) {
  glUniform1i(glGetUniformLocation(p, name), v);
}
void uniform1f(GLuint p, const char* name, double v) {
  glUniform1f(glGetUniformLocation(p, name), static_cast<float>(v));
}
void uniform3f(GLuint p, const char* name, Vec3 v) {
  glUniform3f(glGetUniformLocation(p, name), static_cast<float>(v.x), static_cast<float>(v.y),
              static_cast<float>(v.z));
}

/// The document's features as the renderer draws them: described layers from their parameters
/// unless the storage options turn that off.
RenderKnobs modelKnobs(const StorageOptions& options) {
  RenderKnobs knobs;
  knobs.describedLayers = options.describe;
  return knobs;
}

/// Sets one entry of documentUniforms (a missing uniform, optimised out, is ignored by GL).
void setUniform(GLuint p, const UniformValue& u) {
  const GLint at = glGetUniformLocation(p, u.name.c_str());
  const auto& v = u.values;
  auto f = [&](std::size_t i) { return static_cast<float>(v[i]); };
  auto i = [&](std::size_t k) { return static_cast<GLint>(v[k]); };
  if (u.type == "int")
    glUniform1i(at, i(0));
  else if (u.type == "uint")
    glUniform1ui(at, static_cast<GLuint>(v[0]));
  else if (u.type == "float")
    glUniform1f(at, f(0));
  else if (u.type == "vec2")
    glUniform2f(at, f(0), f(1));
  else if (u.type == "vec3")
    glUniform3f(at, f(0), f(1), f(2));
  else if (u.type == "vec4")
    glUniform4f(at, f(0), f(1), f(2), f(3));
  else if (u.type == "ivec2")
    glUniform2i(at, i(0), i(1));
  else if (u.type == "ivec3")
    glUniform3i(at, i(0), i(1), i(2));
  else if (u.type == "ivec4")
    glUniform4i(at, i(0), i(1), i(2), i(3));
}

}  // namespace

struct Renderer::Impl {
  std::unique_ptr<GlContext> context;
  std::map<std::string, GLuint> programs;
  std::map<std::string, GpuMesh> meshes;
  MeshSource meshSource;
  UploadCounters uploads;
  Document doc;
  bool haveDocument = false;
  GpuHighlight packed;       // what the GPU holds now
  FeatureSet modelFeatures;  // of the current document, for the model view
  int packedLut = 0;
  bool firstUpload = true;        // nothing uploaded yet: every buffer and the texture are made
  StorageOptions storageOptions;  // how layers are stored (layer_storage.h)
  GLuint curveBuffer = 0, lutBuffer = 0, layerParameterBuffer = 0, layerTexture = 0;
  GLuint polarSampler = 0, cartesianSampler = 0;
  GLuint emptyVao = 0;
  Target frameTarget;                        // what render() reads back
  std::vector<std::uint8_t> stencilScratch;  // scissorToMarked's read-back
  Target surfaceTarget;                      // the G-buffer renderUnderLights shades from

  ~Impl() {
    if (!context) return;
    context->makeCurrent();
    for (auto& [key, p] : programs) glDeleteProgram(p);
    for (auto& [name, m] : meshes) {
      glDeleteVertexArrays(1, &m.vao);
      glDeleteBuffers(1, &m.vbo);
      glDeleteBuffers(1, &m.ibo);
    }
    GLuint buffers[] = {curveBuffer, lutBuffer, layerParameterBuffer};
    glDeleteBuffers(2, buffers);
    glDeleteTextures(1, &layerTexture);
    GLuint samplers[] = {polarSampler, cartesianSampler};
    glDeleteSamplers(2, samplers);
    glDeleteVertexArrays(1, &emptyVao);
    releaseTarget(frameTarget);
    releaseTarget(surfaceTarget);
  }

  static void releaseTarget(Target& target) {
    if (target.fbo) glDeleteFramebuffers(1, &target.fbo);
    if (target.depth) glDeleteRenderbuffers(1, &target.depth);
    glDeleteTextures(4, target.color);
    target = Target{};
  }

  // A framebuffer, re-created when the size or format changes.
  static Result<bool> ensureTarget(Target& target, int width, int height, bool srgb8,
                                   int attachments) {
    if (target.fbo && target.width == width && target.height == height && target.srgb8 == srgb8 &&
        target.colorAttachments == attachments)
      return true;
    releaseTarget(target);
    target.width = width;
    target.height = height;
    target.srgb8 = srgb8;
    target.colorAttachments = attachments;
    glGenFramebuffers(1, &target.fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, target.fbo);
    glGenTextures(attachments, target.color);
    GLenum buffers[4];
    for (int i = 0; i < attachments; ++i) {
      glBindTexture(GL_TEXTURE_2D, target.color[i]);
      glTexImage2D(GL_TEXTURE_2D, 0, srgb8 ? GL_RGBA8 : GL_RGBA32F, width, height, 0, GL_RGBA,
                   srgb8 ? GL_UNSIGNED_BYTE : GL_FLOAT, nullptr);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
      glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + i, GL_TEXTURE_2D,
                             target.color[i], 0);
      buffers[i] = GL_COLOR_ATTACHMENT0 + i;
    }
    glDrawBuffers(attachments, buffers);
    glGenRenderbuffers(1, &target.depth);
    glBindRenderbuffer(GL_RENDERBUFFER, target.depth);
    // Stencil for the masked model view (HighlightPasses).
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH24_STENCIL8, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER,
                              target.depth);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      return Problem{"", "framebuffer incomplete"};
    return true;
  }

  Result<GLuint> program(const FeatureSet& features) {
    if (!isValid(features)) return Problem{"", "invalid feature set " + describe(features)};
    return program(variantOf(features));
  }

  Result<GLuint> program(const ShaderVariant& variant) {
    const std::string key = cacheKey(variant);
    if (auto it = programs.find(key); it != programs.end()) return it->second;
    const ProgramSource source = programSource(variant);
    auto vs = compile(GL_VERTEX_SHADER, source.vertexPath, source.vertex);
    if (!vs) return vs.problems();
    auto fs = compile(GL_FRAGMENT_SHADER, source.fragmentPath, source.fragment);
    if (!fs) {
      glDeleteShader(vs.value());
      return fs.problems();
    }
    GLuint p = glCreateProgram();
    glAttachShader(p, vs.value());
    glAttachShader(p, fs.value());
    glLinkProgram(p);
    glDeleteShader(vs.value());
    glDeleteShader(fs.value());
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
      GLint length = 0;
      glGetProgramiv(p, GL_INFO_LOG_LENGTH, &length);
      std::string log(static_cast<std::size_t>(std::max(length, 1)), '\0');
      glGetProgramInfoLog(p, length, nullptr, log.data());
      glDeleteProgram(p);
      return Problem{"", "linking " + key + ": " + log};
    }
    programs[key] = p;
    return p;
  }

  Result<const GpuMesh*> mesh(const std::string& name) {
    if (auto it = meshes.find(name); it != meshes.end()) return &it->second;
    std::optional<Mesh> m = makeProceduralMesh(name);
    if (!m && meshSource) {
      Result<Mesh> loaded = meshSource(name);
      if (!loaded) return prefixed(loaded.problems(), "/scene/mesh");
      m = std::move(loaded.value());
    }
    if (!m) return Problem{"/scene/mesh", "unknown mesh '" + name + "'"};
    return uploadMesh(name, *m);
  }

  Result<const GpuMesh*> uploadMesh(const std::string& name, const Mesh& m) {
    if (m.normals.size() != m.positions.size() || m.tangents.size() != m.positions.size())
      return Problem{"/mesh", "positions, normals and tangents must have the same count"};
    for (std::uint32_t i : m.indices)
      if (i >= m.positions.size()) return Problem{"/mesh/indices", "index out of range"};
    if (auto it = meshes.find(name); it != meshes.end()) {
      glDeleteVertexArrays(1, &it->second.vao);
      glDeleteBuffers(1, &it->second.vbo);
      glDeleteBuffers(1, &it->second.ibo);
      meshes.erase(it);
    }
    // Interleaved position, normal, tangent.
    std::vector<float> vertices;
    vertices.reserve(m.positions.size() * 9);
    for (std::size_t i = 0; i < m.positions.size(); ++i) {
      for (const glm::vec3& v : {m.positions[i], m.normals[i], m.tangents[i]})
        vertices.insert(vertices.end(), {v.x, v.y, v.z});
    }
    GpuMesh g;
    glGenVertexArrays(1, &g.vao);
    glBindVertexArray(g.vao);
    glGenBuffers(1, &g.vbo);
    glBindBuffer(GL_ARRAY_BUFFER, g.vbo);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(float)),
                 vertices.data(), GL_STATIC_DRAW);
    glGenBuffers(1, &g.ibo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ibo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER,
                 static_cast<GLsizeiptr>(m.indices.size() * sizeof(std::uint32_t)),
                 m.indices.data(), GL_STATIC_DRAW);
    for (GLuint a = 0; a < 3; ++a) {
      glEnableVertexAttribArray(a);
      glVertexAttribPointer(
          a, 3, GL_FLOAT, GL_FALSE, 9 * sizeof(float),
          reinterpret_cast<const void*>(static_cast<std::uintptr_t>(a * 3 * sizeof(float))));
    }
    g.indexCount = static_cast<GLsizei>(m.indices.size());
    glBindVertexArray(0);
    ++uploads.meshes;
    return &(meshes[name] = g);
  }

  // Uploads what differs from what the GPU holds: the curve buffer, the LUT, layer slices.
  void upload(const GpuHighlight& next, int lutSize) {
    const bool curveChanged = next.curveValues != packed.curveValues ||
                              next.pointCount != packed.pointCount ||
                              next.configCount != packed.configCount;
    if (curveChanged) {
      glBindBuffer(GL_SHADER_STORAGE_BUFFER, curveBuffer);
      glBufferData(GL_SHADER_STORAGE_BUFFER,
                   static_cast<GLsizeiptr>(next.curveValues.size() * sizeof(float)),
                   next.curveValues.data(), GL_DYNAMIC_DRAW);
      ++uploads.curve;
    }
    if (lutSize > 0 &&
        (curveChanged || lutSize != packedLut || next.lutValues != packed.lutValues)) {
      glBindBuffer(GL_SHADER_STORAGE_BUFFER, lutBuffer);
      glBufferData(GL_SHADER_STORAGE_BUFFER,
                   static_cast<GLsizeiptr>(next.lutValues.size() * sizeof(float)),
                   next.lutValues.data(), GL_DYNAMIC_DRAW);
      ++uploads.lut;
      packedLut = lutSize;
    }
    // The described layers' gradients (encodeLayerParameters), exactly; never empty on the GPU
    // (a buffer of one zero vec4 while nothing is described keeps the binding valid).
    if (firstUpload || next.layerParameters != packed.layerParameters) {
      static const float kZero[4] = {0, 0, 0, 0};
      glBindBuffer(GL_SHADER_STORAGE_BUFFER, layerParameterBuffer);
      if (next.layerParameters.empty())
        glBufferData(GL_SHADER_STORAGE_BUFFER, sizeof kZero, kZero, GL_DYNAMIC_DRAW);
      else
        glBufferData(GL_SHADER_STORAGE_BUFFER,
                     static_cast<GLsizeiptr>(next.layerParameters.size() * sizeof(float)),
                     next.layerParameters.data(), GL_DYNAMIC_DRAW);
      uploads.layerParameterBytes = next.layerParameters.size() * sizeof(float);
      ++uploads.layerParameters;
    }
    // The layers as chooseLayerStorage() stores them (layer_storage.h): one slice per
    // configuration that has one, in the chosen size and format; nothing while no layer is
    // textured.
    const LayerStorage& storage = next.layerStorage;
    const std::size_t slice = storage.sliceBytes();
    const int slices = storage.sliceCount();
    const bool reshaped =
        firstUpload || storage != packed.layerStorage || next.configCount != packed.configCount;
    firstUpload = false;
    glBindTexture(GL_TEXTURE_2D_ARRAY, layerTexture);
    const bool half = storage.precision == TexelPrecision::Half;
    const bool single = storage.channels == LayerChannels::Intensity;
    const GLenum format = single ? GL_RED : GL_RGBA;
    const GLenum type = half ? GL_HALF_FLOAT : GL_UNSIGNED_BYTE;
    if (reshaped) {
      if (storage.channels == LayerChannels::None) {
        // A 1x1 placeholder: the shaders fetch nothing, but the samplers stay complete.
        const float zero[4] = {0, 0, 0, 0};
        glTexImage3D(GL_TEXTURE_2D_ARRAY, 0, GL_RGBA16F, 1, 1, 1, 0, GL_RGBA, GL_FLOAT, zero);
        uploads.layerTextureBytes = 0;
      } else {
        const GLint internal =
            single ? (half ? GL_R16F : GL_R8) : (half ? GL_RGBA16F : GL_SRGB8_ALPHA8);
        glTexImage3D(GL_TEXTURE_2D_ARRAY, 0, internal, storage.width, storage.height, slices, 0,
                     format, type, nullptr);
        uploads.layerTextureBytes = slice * static_cast<std::size_t>(slices);
      }
      // One channel is read as alpha (the intensity) by the shaders' `fetched.a`.
      glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_SWIZZLE_A, single ? GL_RED : GL_ALPHA);
    }
    if (storage.channels != LayerChannels::None)
      for (int k = 0; k < slices; ++k) {
        const std::uint8_t* now = next.storedLayers.data() + slice * static_cast<std::size_t>(k);
        const bool same = !reshaped && std::equal(now, now + slice,
                                                  packed.storedLayers.data() +
                                                      slice * static_cast<std::size_t>(k));
        if (same) continue;
        glTexSubImage3D(GL_TEXTURE_2D_ARRAY, 0, 0, 0, k, storage.width, storage.height, 1, format,
                        type, now);
        ++uploads.layerSlices;
      }
    const std::vector<float> keepLut = packed.lutValues;
    packed = next;
    if (lutSize == 0) packed.lutValues = keepLut;
  }

  void setUniforms(GLuint p, const FeatureSet& f, const RenderRequest& r, const Camera& camera,
                   const std::vector<DirectionalLight>& lights, const glm::mat4& clipFromWorld) {
    glUseProgram(p);
    glUniformMatrix4fv(glGetUniformLocation(p, "uClipFromWorld"), 1, GL_FALSE,
                       glm::value_ptr(clipFromWorld));
    uniform3f(p, "uEye", cameraEye(camera));
    uniform1i(p, "uLightCount", f.lightCount);
    for (int i = 0; i < f.lightCount; ++i) {
      const std::string idx = "[" + std::to_string(i) + "]";
      uniform3f(p, ("uLightDirection" + idx).c_str(),
                safeNormalize(lights[static_cast<std::size_t>(i)].direction, Vec3(0, 0, 1)));
      uniform3f(p, ("uLightColor" + idx).c_str(), lights[static_cast<std::size_t>(i)].color);
    }
    uniform1i(p, "uEncodeSrgb", r.srgb8 ? 1 : 0);
    uniform1f(p, "uPlaneExtent", r.planeExtent);
    // Normalised here in double (types.h): float32 cannot hold 1e20^2, nor 1e300 at all.
    uniform3f(p, "uLocalLight", safeNormalize(r.localLight, Vec3(0, 0, 1)));
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, curveBuffer);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, lutBuffer);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, layerParameterBuffer);
    glActiveTexture(GL_TEXTURE2);
    glBindTexture(GL_TEXTURE_2D_ARRAY, layerTexture);
    glBindSampler(2, polarSampler);
    uniform1i(p, "uLayersPolar", 2);
    glActiveTexture(GL_TEXTURE3);
    glBindTexture(GL_TEXTURE_2D_ARRAY, layerTexture);
    glBindSampler(3, cartesianSampler);
    uniform1i(p, "uLayersCartesian", 3);
    // The document's own uniforms come from the GL-free table the shader export also uses.
    for (const UniformValue& u : documentUniforms(packed, f, doc.scene)) setUniform(p, u);
  }

  bool maskedPasses(HighlightPasses passes) const {
    if (!context->info().stencilExport) return false;
    if (passes == HighlightPasses::Auto) return context->info().software;
    return passes == HighlightPasses::Masked || passes == HighlightPasses::MaskedFullFrame;
  }

  // Scissors what follows to the bounding box of the pixels the prepass marked in the bound
  // target's stencil (none marked: an empty box), unless `passes` asks for the full frame. The
  // pass after it draws only where the mark is, so the box changes no pixel; it spares llvmpipe
  // the binning and rasterising of every triangle outside it. Costs one stencil read-back.
  void scissorToMarked(HighlightPasses passes, int width, int height) {
    if (passes == HighlightPasses::MaskedFullFrame) return;
    stencilScratch.resize(static_cast<std::size_t>(width) * height);
    glReadPixels(0, 0, width, height, GL_STENCIL_INDEX, GL_UNSIGNED_BYTE, stencilScratch.data());
    int left = width, right = -1, bottom = height, top = -1;
    for (int y = 0; y < height; ++y) {
      const std::uint8_t* row = stencilScratch.data() + static_cast<std::size_t>(y) * width;
      const std::uint8_t* end = row + width;
      const std::uint8_t* first = std::find_if(row, end, [](std::uint8_t v) { return v != 0; });
      if (first == end) continue;
      const std::uint8_t* last =
          std::find_if(std::make_reverse_iterator(end), std::make_reverse_iterator(first),
                       [](std::uint8_t v) { return v != 0; })
              .base();
      left = std::min(left, static_cast<int>(first - row));
      right = std::max(right, static_cast<int>(last - row) - 1);
      bottom = std::min(bottom, y);
      top = y;
    }
    glEnable(GL_SCISSOR_TEST);
    if (right < 0)
      glScissor(0, 0, 0, 0);
    else
      glScissor(left, bottom, right - left + 1, top - bottom + 1);
  }

  // Checks what a request asks for before anything is drawn, and uploads the LUT it names.
  Result<bool> prepare(const RenderRequest& r) {
    if (!haveDocument) return Problem{"", "no document set"};
    if (r.width < 1 || r.height < 1 || r.width > kMaxFrameSide || r.height > kMaxFrameSide)
      return Problem{"/size", "must be between 1x1 and 8192x8192"};
    if (r.light)
      if (const char* problem = directionProblem(*r.light)) return Problem{"/light", problem};
    if (const char* problem = directionProblem(r.localLight))
      return Problem{"/localLight", problem};
    if (r.curve == CurveCode::Lut && (r.lutSize < 4 || r.lutSize > 65536))
      return Problem{"/lut", "must be between 4 and 65536 samples"};
    const int lutSize = r.curve == CurveCode::Lut ? r.lutSize : 0;
    if (lutSize > 0 && lutSize != packed.lutSize)
      upload(packHighlight(doc.highlight, lutSize, storageOptions, &packed), lutSize);
    return true;
  }

  // The lights a request draws with: the document's, or its one light of the first one's colour.
  std::vector<DirectionalLight> lightsOf(const RenderRequest& r) const {
    if (!r.light) return doc.scene.lights;
    return {
        DirectionalLight{*r.light, doc.scene.lights.empty() ? Rgb(1) : doc.scene.lights[0].color}};
  }

  // The program of a view for the current document. The document's features were computed once
  // by setDocument; a per-request light changes only the light count. canonical() then drops
  // what the view does not use.
  FeatureSet featuresFor(ViewCode view, const RenderRequest& r, int lightCount,
                         bool fromSurfaces) const {
    FeatureSet f = modelFeatures;
    f.view = view;
    f.curve = r.curve;
    f.lightCount = lightCount;
    f.fromSurfaces = fromSurfaces;
    return canonical(f);
  }

  // Binds `into` (made to the request's size) and clears it to the view's background.
  Result<bool> bindCleared(const RenderRequest& r, Target& into, int attachments) {
    auto ok = ensureTarget(into, r.width, r.height, r.srgb8 && attachments == 1, attachments);
    if (!ok) return ok.problems();
    glBindFramebuffer(GL_FRAMEBUFFER, into.fbo);
    glViewport(0, 0, r.width, r.height);
    const Rgb bg = r.view == ViewCode::GBuffer ? Rgb(0) : doc.scene.background;
    // The clear colour is written as the shader writes pixels: sRGB-encoded for 8-bit frames.
    auto encode = [&](double c) {
      const float linear = static_cast<float>(std::clamp(c, 0.0, 1.0));
      return r.srgb8 ? linearToSrgb(linear) : linear;
    };
    glClearColor(encode(bg.r), encode(bg.g), encode(bg.b), r.view == ViewCode::GBuffer ? 0.f : 1.f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
    return true;
  }

  // Clip from world for the request's camera: core's matrices (camera.h), which the CPU side
  // shares, with Y flipped so that glReadPixels' first row is the image's top row; that mirrors
  // the winding, so the front faces are clockwise in window space.
  glm::mat4 clipFromWorldOf(const RenderRequest& r) const {
    const Camera camera = r.camera.value_or(doc.scene.camera);
    const double aspect = static_cast<double>(r.width) / r.height;
    glm::mat4 projection(clipFromView(camera, aspect));
    projection = glm::scale(glm::mat4(1), glm::vec3(1, -1, 1)) * projection;
    return projection * glm::mat4(viewFromWorld(camera));
  }

  // Draws one view into `into`.
  Result<bool> draw(const RenderRequest& r, Target& into, int attachments) {
    if (auto ok = prepare(r); !ok) return ok.problems();
    const std::vector<DirectionalLight> lights = lightsOf(r);
    const FeatureSet f = featuresFor(r.view, r, static_cast<int>(lights.size()), false);
    auto p = program(f);
    if (!p) return p.problems();
    if (auto ok = bindCleared(r, into, attachments); !ok) return ok.problems();
    const Camera camera = r.camera.value_or(doc.scene.camera);
    const glm::mat4 clipFromWorld = clipFromWorldOf(r);
    setUniforms(p.value(), f, r, camera, lights, clipFromWorld);

    if (r.view == ViewCode::Plane) {
      glDisable(GL_DEPTH_TEST);
      glDisable(GL_CULL_FACE);
      glBindVertexArray(emptyVao);
      glDrawArrays(GL_TRIANGLES, 0, 3);
    } else {
      auto m = mesh(doc.scene.mesh);
      if (!m) return m.problems();
      glEnable(GL_DEPTH_TEST);
      glEnable(GL_CULL_FACE);
      glCullFace(GL_BACK);
      glFrontFace(GL_CW);
      glBindVertexArray(m.value()->vao);
      const GLsizei indices = m.value()->indexCount;
      if (r.view == ViewCode::Model && maskedPasses(r.passes)) {
        // The prepass: diffuse everywhere, stencil 1 where the highlight may be non-zero.
        const FeatureSet pre = featuresFor(ViewCode::Prepass, r, f.lightCount, false);
        auto prepass = program(pre);
        if (!prepass) return prepass.problems();
        setUniforms(prepass.value(), pre, r, camera, lights, clipFromWorld);
        glEnable(GL_STENCIL_TEST);
        glStencilMask(0xff);
        glStencilFunc(GL_ALWAYS, 0, 0xff);
        glStencilOp(GL_KEEP, GL_KEEP, GL_REPLACE);  // the reference comes from the shader
        glDrawElements(GL_TRIANGLES, indices, GL_UNSIGNED_INT, nullptr);
        // The full shader where marked and front-most; it overwrites what the prepass wrote.
        glUseProgram(p.value());
        glStencilFunc(GL_EQUAL, 1, 0xff);
        glStencilOp(GL_KEEP, GL_KEEP, GL_KEEP);
        glDepthFunc(GL_EQUAL);
        glDepthMask(GL_FALSE);
        scissorToMarked(r.passes, r.width, r.height);
        glDrawElements(GL_TRIANGLES, indices, GL_UNSIGNED_INT, nullptr);
        glDisable(GL_SCISSOR_TEST);
        glDepthMask(GL_TRUE);
        glDepthFunc(GL_LESS);
        glDisable(GL_STENCIL_TEST);
      } else {
        glDrawElements(GL_TRIANGLES, indices, GL_UNSIGNED_INT, nullptr);
      }
    }
    glBindVertexArray(0);
    if (GLenum e = glGetError(); e != GL_NO_ERROR)
      return Problem{"", "OpenGL error " + std::to_string(e) + " while drawing"};
    return true;
  }

  // The model view of `r` under `light` alone, shaded full-screen from the surfaces in
  // surfaceTarget (drawn by renderUnderLights for the same camera and size), into frameTarget:
  // the same passes as draw()'s model view, with the mesh's attributes read from the G-buffer.
  Result<bool> shadeSurfaces(const RenderRequest& r, Vec3 light) {
    RenderRequest lit = r;
    lit.light = light;
    const std::vector<DirectionalLight> lights = lightsOf(lit);
    const FeatureSet f = featuresFor(ViewCode::Model, lit, 1, true);
    auto p = program(f);
    if (!p) return p.problems();
    if (auto ok = bindCleared(lit, frameTarget, 1); !ok) return ok.problems();
    const Camera camera = r.camera.value_or(doc.scene.camera);
    const glm::mat4 clipFromWorld = clipFromWorldOf(r);
    auto use = [&](GLuint program, const FeatureSet& features) {
      setUniforms(program, features, lit, camera, lights, clipFromWorld);
      // G-buffer attachments 0 normal, 1 tangent, 3 position (draw()'s ViewCode::GBuffer).
      const std::pair<const char*, int> surfaces[] = {
          {"uSurfaceNormal", 0}, {"uSurfaceTangent", 1}, {"uSurfacePosition", 3}};
      for (int unit = 0; unit < 3; ++unit) {
        glActiveTexture(GL_TEXTURE4 + static_cast<GLenum>(unit));
        glBindTexture(GL_TEXTURE_2D, surfaceTarget.color[surfaces[unit].second]);
        glBindSampler(static_cast<GLuint>(4 + unit), 0);
        uniform1i(program, surfaces[unit].first, 4 + unit);
      }
    };
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glBindVertexArray(emptyVao);
    if (maskedPasses(r.passes)) {
      const FeatureSet pre = featuresFor(ViewCode::Prepass, lit, 1, true);
      auto prepass = program(pre);
      if (!prepass) return prepass.problems();
      use(prepass.value(), pre);
      glEnable(GL_STENCIL_TEST);
      glStencilMask(0xff);
      glStencilFunc(GL_ALWAYS, 0, 0xff);
      glStencilOp(GL_KEEP, GL_KEEP, GL_REPLACE);
      glDrawArrays(GL_TRIANGLES, 0, 3);
      use(p.value(), f);
      glStencilFunc(GL_EQUAL, 1, 0xff);
      glStencilOp(GL_KEEP, GL_KEEP, GL_KEEP);
      scissorToMarked(r.passes, r.width, r.height);
      glDrawArrays(GL_TRIANGLES, 0, 3);
      glDisable(GL_SCISSOR_TEST);
      glDisable(GL_STENCIL_TEST);
    } else {
      use(p.value(), f);
      glDrawArrays(GL_TRIANGLES, 0, 3);
    }
    glBindVertexArray(0);
    if (GLenum e = glGetError(); e != GL_NO_ERROR)
      return Problem{"", "OpenGL error " + std::to_string(e) + " while shading surfaces"};
    return true;
  }

  // Reads frameTarget back as the request asks (8-bit sRGB or linear float, row 0 on top).
  Frame readFrame(const RenderRequest& r) const {
    Frame f;
    f.width = r.width;
    f.height = r.height;
    glBindFramebuffer(GL_READ_FRAMEBUFFER, frameTarget.fbo);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    if (r.srgb8) {
      f.rgba8.resize(static_cast<std::size_t>(f.width) * f.height * 4);
      glReadPixels(0, 0, f.width, f.height, GL_RGBA, GL_UNSIGNED_BYTE, f.rgba8.data());
    } else {
      f.rgbaF.resize(static_cast<std::size_t>(f.width) * f.height * 4);
      glReadPixels(0, 0, f.width, f.height, GL_RGBA, GL_FLOAT, f.rgbaF.data());
    }
    return f;
  }
};

Renderer::Renderer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Renderer::~Renderer() = default;

Result<std::unique_ptr<Renderer>> Renderer::create(const GlContextOptions& contextOptions) {
  auto context = GlContext::create(contextOptions);
  if (!context) return context.problems();
  auto impl = std::make_unique<Impl>();
  impl->context = std::move(context.value());
  glGenBuffers(1, &impl->curveBuffer);
  glGenBuffers(1, &impl->lutBuffer);
  glGenBuffers(1, &impl->layerParameterBuffer);
  // Storage buffers must exist with some size before a draw binds them.
  const float zero[4] = {0, 0, 0, 0};
  for (GLuint b : {impl->curveBuffer, impl->lutBuffer, impl->layerParameterBuffer}) {
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, b);
    glBufferData(GL_SHADER_STORAGE_BUFFER, sizeof zero, zero, GL_DYNAMIC_DRAW);
  }
  glGenTextures(1, &impl->layerTexture);
  glBindTexture(GL_TEXTURE_2D_ARRAY, impl->layerTexture);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  // One texture, two addressing modes (layer.h): polar slices wrap their angle, Cartesian clamp.
  glGenSamplers(1, &impl->polarSampler);
  glGenSamplers(1, &impl->cartesianSampler);
  for (GLuint s : {impl->polarSampler, impl->cartesianSampler}) {
    glSamplerParameteri(s, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glSamplerParameteri(s, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glSamplerParameteri(s, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  }
  glSamplerParameteri(impl->polarSampler, GL_TEXTURE_WRAP_S, GL_REPEAT);
  glSamplerParameteri(impl->cartesianSampler, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glGenVertexArrays(1, &impl->emptyVao);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  return std::unique_ptr<Renderer>(new Renderer(std::move(impl)));
}

const GlInfo& Renderer::info() const {
  return impl_->context->info();
}
std::size_t Renderer::programCount() const {
  return impl_->programs.size();
}
const UploadCounters& Renderer::uploads() const {
  return impl_->uploads;
}

Result<bool> Renderer::setDocument(const Document& doc) {
  // Unchanged layers (a light, camera or curve edit) keep their stored layout without choosing
  // it again: the document held shares their texels until one is painted (layer.h).
  const bool sameLayers = impl_->haveDocument && layersShared(impl_->doc.highlight, doc.highlight);
  impl_->doc = doc;
  impl_->haveDocument = true;
  impl_->modelFeatures = featuresOf(doc, modelKnobs(impl_->storageOptions));
  impl_->upload(packHighlight(doc.highlight, impl_->packedLut, impl_->storageOptions,
                              sameLayers ? &impl_->packed : nullptr),
                impl_->packedLut);
  return true;
}

void Renderer::setLayerStorage(const StorageOptions& options) {
  impl_->storageOptions = options;
  if (impl_->haveDocument) {
    impl_->modelFeatures = featuresOf(impl_->doc, modelKnobs(options));
    impl_->upload(packHighlight(impl_->doc.highlight, impl_->packedLut, options), impl_->packedLut);
  }
}

void Renderer::setMeshSource(MeshSource source) {
  impl_->meshSource = std::move(source);
}

Result<bool> Renderer::addMesh(const std::string& name, const Mesh& mesh) {
  auto uploaded = impl_->uploadMesh(name, mesh);
  if (!uploaded) return uploaded.problems();
  return true;
}

Result<bool> Renderer::prepareProgram(const ShaderVariant& variant) {
  auto p = impl_->program(variant);
  if (!p) return p.problems();
  return true;
}

Result<Frame> Renderer::render(const RenderRequest& request) {
  if (request.view == ViewCode::GBuffer) return Problem{"/view", "use renderGBuffer"};
  auto drawn = impl_->draw(request, impl_->frameTarget, 1);
  if (!drawn) return drawn.problems();
  return impl_->readFrame(request);
}

Result<std::vector<Frame>> Renderer::renderUnderLights(const RenderRequest& request,
                                                       const std::vector<Vec3>& lights) {
  if (request.view != ViewCode::Model)
    return Problem{"/view", "only the model view is drawn under several lights"};
  for (std::size_t i = 0; i < lights.size(); ++i)
    if (const char* problem = directionProblem(lights[i]))
      return Problem{"/lights/" + std::to_string(i), problem};
  if (auto ok = impl_->prepare(request); !ok) return ok.problems();
  std::vector<Frame> frames;
  if (lights.empty()) return frames;
  RenderRequest surfaces = request;
  surfaces.view = ViewCode::GBuffer;
  surfaces.srgb8 = false;
  surfaces.light.reset();
  auto drawn = impl_->draw(surfaces, impl_->surfaceTarget, 4);
  if (!drawn) return drawn.problems();
  frames.reserve(lights.size());
  for (const Vec3& light : lights) {
    auto shaded = impl_->shadeSurfaces(request, light);
    if (!shaded) return shaded.problems();
    frames.push_back(impl_->readFrame(request));
  }
  return frames;
}

Result<GBuffer> Renderer::renderGBuffer(const RenderRequest& request) {
  RenderRequest r = request;
  r.view = ViewCode::GBuffer;
  r.srgb8 = false;
  auto drawn = impl_->draw(r, impl_->frameTarget, 4);
  if (!drawn) return drawn.problems();
  GBuffer g;
  g.width = r.width;
  g.height = r.height;
  std::vector<float>* outs[] = {&g.normal, &g.tangent, &g.view, &g.position};
  for (int i = 0; i < 4; ++i) {
    outs[i]->resize(static_cast<std::size_t>(g.width) * g.height * 4);
    glReadBuffer(GL_COLOR_ATTACHMENT0 + i);
    glReadPixels(0, 0, g.width, g.height, GL_RGBA, GL_FLOAT, outs[i]->data());
  }
  return g;
}

}  // namespace glint::renderer
