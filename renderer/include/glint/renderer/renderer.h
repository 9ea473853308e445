// The renderer: draws a document with the shader variant for its features (feature_set.h), into
// framebuffer objects of a headless EGL context, and reads the pixels back.
//
// A Renderer owns its GL context and must be used from the thread that created it (the server
// runs it on one render thread behind a queue). GL handles stay in the implementation; this
// header holds no GL type.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "glint/core/document.h"
#include "glint/core/layer_storage.h"
#include "glint/core/result.h"
#include "glint/renderer/feature_set.h"
#include "glint/renderer/gl_context.h"
#include "glint/renderer/mesh.h"

namespace glint::renderer {

/// How the model view is drawn.
///
/// Single: one pass, the shader decides per pixel. Masked: two passes; a cheap prepass writes
/// the diffuse term everywhere and marks in the stencil buffer the pixels where the highlight
/// may be non-zero (shaders/highlight.frag, mayHighlight), then the full shader runs only where
/// the mark is and the depth equal, and overwrites those pixels. Both give the same pixels:
/// where the mark is missing, the full shader would have added exactly zero.
///
/// A GPU runs the full shader's early outs per warp, so one pass is cheap there. A software
/// rasteriser (llvmpipe) runs a shader on a block of pixels at once, and under a mask it runs
/// every branch for every pixel, so the early outs save nothing; but it skips a whole block that
/// fails the stencil test before shading. On llvmpipe the masked model view of three
/// configurations at 1280x1024 takes a third less time (docs/performance.md, "Renderer").
/// Auto: Masked on software rasterisers that have GL_ARB_shader_stencil_export, Single
/// elsewhere. Masked without that extension draws Single.
///
/// Between the passes the renderer reads the stencil back and scissors the second pass to the
/// bounding box of the marked pixels: outside it the second pass would change nothing, and
/// llvmpipe rejects a triangle outside the scissor before it bins or rasterises it, which is
/// most of a pass over a 35k-triangle mesh at 512x512 (docs/performance.md, "Renderer").
/// MaskedFullFrame skips that (the benchmark's comparison); the pixels are the same.
enum class HighlightPasses : std::uint8_t { Auto, Single, Masked, MaskedFullFrame };

struct RenderRequest {
  ViewCode view = ViewCode::Model;
  CurveCode curve = CurveCode::Exact;
  int lutSize = 256;  ///< K, for CurveCode::Lut
  int width = 512;
  int height = 512;
  std::optional<Camera> camera;  ///< default: the document's camera
  /// Replaces the document's lights by one light from this world direction (with the colour of
  /// the document's first light), as a client dragging the light does.
  std::optional<Vec3> light;
  /// Plane view: the light in the local frame (T, B, N) that chooses the blend; any direction
  /// (types.h: finite, not zero, of any length), normalised in double before it is uploaded.
  Vec3 localLight{0, 0, 1};
  /// Plane view: the half-width of the square shown, in plane units (1 = the unit disk fills it).
  /// Pixel (i, j) of a W x H frame (row 0 on top) shows the plane point
  /// (x, y) = extent * ((i + 0.5) / W * 2 - 1, 1 - (j + 0.5) / H * 2) (docs/model.md).
  double planeExtent = 1.0;
  /// true: 8-bit sRGB-encoded RGBA (frames); false: linear float RGBA (tests; EXR files store it
  /// as half float channels).
  bool srgb8 = true;
  /// Model view only; the pixels do not depend on it, the time does.
  HighlightPasses passes = HighlightPasses::Auto;
};

struct Frame {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba8;  ///< srgb8: row 0 = top
  std::vector<float> rgbaF;         ///< !srgb8: linear, row 0 = top
};

/// Per-pixel surface data (ViewCode::GBuffer): world normal (as interpolated), tangent, unit view
/// direction, position; alpha 1 where the mesh covers the pixel, 0 elsewhere. Row 0 = top.
struct GBuffer {
  int width = 0;
  int height = 0;
  std::vector<float> normal, tangent, view, position;  // RGBA float each
};

/// What has been sent to the GPU since creation (a test checks only changes are uploaded).
struct UploadCounters {
  int curve = 0;        ///< curve storage-buffer uploads (segments and angles)
  int lut = 0;          ///< LUT uploads
  int layerSlices = 0;  ///< layer texture-array slices uploaded
  int meshes = 0;       ///< vertex buffers built
  /// Bytes of texels the layer texture holds now, as allocated by the last upload: width x
  /// height x slices x bytes per texel of its format (0 while every layer is uniform). What
  /// gpuMemory() reports as layerBytes (a render test checks they agree).
  std::size_t layerTextureBytes = 0;
  int layerParameters = 0;  ///< uploads of the described layers' parameter buffer
  /// Bytes of the described layers' parameters the buffer holds now (gpuMemory()'s
  /// parameterBytes; 0 while nothing is described, a 16-byte placeholder aside).
  std::size_t layerParameterBytes = 0;
};

class Renderer {
 public:
  static Result<std::unique_ptr<Renderer>> create(const GlContextOptions& context = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  const GlInfo& info() const;

  /// Makes `doc` the document drawn from now on, uploading only what differs from the last one.
  Result<bool> setDocument(const Document& doc);
  /// How the layers are stored from now on (layer_storage.h; re-uploads the current document).
  /// The default chooses reduced sides and 8 bits within one 8-bit step; {tolerance, false,
  /// false} keeps the full-size Half layout (the benchmark's reference).
  void setLayerStorage(const StorageOptions& options);
  Result<Frame> render(const RenderRequest& request);
  Result<GBuffer> renderGBuffer(const RenderRequest& request);

  /// The model view of `request` (its camera, size, format, curve code and passes) under each of
  /// `lights` alone, as render() draws it with RenderRequest::light set to that light (the colour
  /// of the document's first light): the same pixels, bit for bit on the same GL. Deferred: the
  /// mesh is drawn once into a G-buffer (the GBuffer view's four float targets, 64 bytes a pixel
  /// beside the frame) and each light shades it in full-screen passes that read the surface at
  /// their pixel, so N lights cost one pass over the geometry instead of N (two on software
  /// rasterisers, HighlightPasses). Contact sheets draw their columns this way, light-orbit
  /// turntables their frames. request.light is ignored; an invalid light is refused, by index
  /// ("/lights/2"), before anything is drawn.
  Result<std::vector<Frame>> renderUnderLights(const RenderRequest& request,
                                               const std::vector<Vec3>& lights);

  /// Registers a mesh under a name (an imported OBJ, or a test's own); a document whose
  /// scene.mesh names it draws it. Replaces a mesh of that name, procedural ones included.
  Result<bool> addMesh(const std::string& name, const Mesh& mesh);

  /// Where a mesh that is neither added nor procedural comes from, asked on the first draw that
  /// names it (on the render thread): a server loads uploaded OBJs this way, only when a document
  /// shows one, instead of parsing every stored file at start.
  using MeshSource = std::function<Result<Mesh>(const std::string& name)>;
  void setMeshSource(MeshSource source);

  /// Compiles (or finds in the cache) the program of a variant; the error names the shader file
  /// and line. Exposed so tests can build every variant.
  Result<bool> prepareProgram(const ShaderVariant& variant);
  std::size_t programCount() const;
  const UploadCounters& uploads() const;

  struct Impl;

 private:
  explicit Renderer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace glint::renderer
