// The renderer on llvmpipe (or a GPU): every variant compiles, the GPU matches the reference
// evaluator pixel by pixel, hard cases stay finite, and only changes are uploaded.
#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "glint/core/camera.h"
#include "glint/core/evaluator.h"
#include "glint/core/examples.h"
#include "glint/core/layer_storage.h"
#include "glint/core/memory.h"
#include "glint/core/validate.h"
#include "glint/renderer/feature_set.h"
#include "glint/renderer/renderer.h"

namespace glint::renderer {
namespace {

Document example(const std::string& id) {
  return buildRecipe(*exampleRecipe(id)).value();
}

class RenderTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto r = Renderer::create();
    ASSERT_TRUE(r.ok()) << r.error();
    renderer_ = std::move(r.value());
    std::printf("GL: %s | %s | %s | %s\n", renderer_->info().vendor.c_str(),
                renderer_->info().renderer.c_str(), renderer_->info().version.c_str(),
                renderer_->info().platform.c_str());
  }
  static void TearDownTestSuite() { renderer_.reset(); }
  static std::unique_ptr<Renderer> renderer_;
};
std::unique_ptr<Renderer> RenderTest::renderer_;

// The EGL device path a GPU machine takes (EGL_EXT_platform_device: enumerate, skip software,
// initialise), walked here on Mesa's software device: it must render what the surfaceless
// platform renders. Each renderer on a thread of its own, so that the shared one stays current.
TEST(EglDevice, TheDevicePathRendersWhatSurfacelessRenders) {
  auto renderOn = [](const GlContextOptions& options, GlInfo& info, std::string& error) {
    std::vector<std::uint8_t> pixels;
    std::thread([&] {
      auto created = Renderer::create(options);
      if (!created) {
        error = created.error();
        return;
      }
      Renderer& renderer = *created.value();
      info = renderer.info();
      if (!renderer.setDocument(example("fig7-trefoil")).ok()) return;
      RenderRequest r;
      r.width = r.height = 96;
      auto frame = renderer.render(r);
      if (frame) pixels = frame->rgba8;
    }).join();
    return pixels;
  };
  GlInfo surfacelessInfo, deviceInfo, hardwareInfo;
  std::string surfacelessError, deviceError, hardwareError;
  const auto surfaceless =
      renderOn({EglPlatform::Surfaceless, false}, surfacelessInfo, surfacelessError);
  ASSERT_FALSE(surfaceless.empty()) << surfacelessError;
  EXPECT_EQ(surfacelessInfo.platform, "surfaceless");
  const auto device = renderOn({EglPlatform::Device, true}, deviceInfo, deviceError);
  ASSERT_FALSE(device.empty()) << deviceError;
  EXPECT_EQ(deviceInfo.platform, "device");
  EXPECT_FALSE(deviceInfo.device.empty());
  if (deviceInfo.device.find("EGL_MESA_device_software") != std::string::npos) {
    // The same llvmpipe behind both platforms: the same pixels.
    ASSERT_EQ(device.size(), surfaceless.size());
    int largest = 0;
    for (std::size_t i = 0; i < device.size(); ++i)
      largest = std::max(largest, std::abs(int(device[i]) - int(surfaceless[i])));
    EXPECT_LE(largest, 1);
    // Without the software device allowed, a machine without a GPU says so plainly.
    const auto hardware = renderOn({EglPlatform::Device, false}, hardwareInfo, hardwareError);
    EXPECT_TRUE(hardware.empty());
    EXPECT_NE(hardwareError.find("no hardware EGL device"), std::string::npos) << hardwareError;
  }
}

TEST_F(RenderTest, ReportsTheGlRenderer) {
  EXPECT_FALSE(renderer_->info().renderer.empty());
  EXPECT_FALSE(renderer_->info().version.empty());
}

TEST_F(RenderTest, EveryValidVariantCompilesOncePerKey) {
  // Every program any valid feature set can need (feature_set_test proves the enumeration
  // covers them all): each compiles and links on this GL.
  const std::vector<ShaderVariant> all = enumerateShaderVariants();
  for (const ShaderVariant& v : all) {
    const std::size_t before = renderer_->programCount();
    auto ok = renderer_->prepareProgram(v);
    ASSERT_TRUE(ok.ok()) << cacheKey(v) << ": " << ok.error();
    EXPECT_EQ(renderer_->programCount(), before + 1) << cacheKey(v);  // a new key compiles
    ASSERT_TRUE(renderer_->prepareProgram(v).ok());
    EXPECT_EQ(renderer_->programCount(), before + 1) << cacheKey(v);  // the same key does not
  }
  EXPECT_GT(all.size(), 100u);
}

// Renders `doc` with the G-buffer and in linear float, evaluates the reference at every covered
// pixel, and returns the share of covered pixels that differ by more than the tolerance.
struct Comparison {
  int covered = 0;
  int outliers = 0;
  int lit = 0;          ///< covered pixels where the reference highlight is visible (> 0.01)
  double maxError = 0;  // over pixels that are not on the curve's outline
};

Comparison compareOnce(Renderer& renderer, const Document& doc, const RenderRequest& r,
                       EvaluatorOptions options, const StorageOptions& storage = {},
                       double tolerance = 2e-3) {
  Comparison c;
  EXPECT_TRUE(renderer.setDocument(doc).ok());
  auto g = renderer.renderGBuffer(r);
  EXPECT_TRUE(g.ok()) << g.error();
  RenderRequest linear = r;
  linear.srgb8 = false;
  auto frame = renderer.render(linear);
  EXPECT_TRUE(frame.ok()) << frame.error();
  if (!g.ok() || !frame.ok()) return c;
  Scene scene = doc.scene;
  if (r.light) scene.lights = {DirectionalLight{*r.light, doc.scene.lights[0].color}};
  // The GPU's twin: the layers as the renderer stores them (layer_storage.h).
  const HighlightEvaluator evaluator(doc.highlight, options,
                                     chooseLayerStorage(doc.highlight, storage));
  for (std::size_t i = 0; i < g->normal.size(); i += 4) {
    if (g->normal[i + 3] == 0) continue;  // background
    ++c.covered;
    ShadingInputs in;
    in.normal = {g->normal[i], g->normal[i + 1], g->normal[i + 2]};
    in.tangent = {g->tangent[i], g->tangent[i + 1], g->tangent[i + 2]};
    in.view = {g->view[i], g->view[i + 1], g->view[i + 2]};
    const Rgb cpu = shade(scene, evaluator, in);
    for (const DirectionalLight& l : scene.lights) {
      in.light = l.direction;
      const Rgb h = evaluator.highlight(in);
      if (std::max({h.r, h.g, h.b}) > 0.01) {
        ++c.lit;
        break;
      }
    }
    const Rgb gpu(frame->rgbaF[i], frame->rgbaF[i + 1], frame->rgbaF[i + 2]);
    const double error =
        std::max({std::abs(cpu.r - gpu.r), std::abs(cpu.g - gpu.g), std::abs(cpu.b - gpu.b)});
    // Tolerance, per channel of a linear value (highlights are <= 1 here):
    //  * layers travel as RGBA16F: each texel rounded to 11 significant bits, <= 4.9e-4
    //    relative, so <= 5e-4 for values <= 1;
    //  * the GPU's bilinear filter quantises its weights (8 bits of sub-texel precision on
    //    common hardware): <= 1/512 of a neighbour difference, < 2e-4 for these layers;
    //  * float32 frame and curve math against double: ~1e-6.
    // Sum, with margin for two lights: 2e-3. Pixels where float and double disagree about
    // being inside the curve (s within 1e-3 of 1) or straddle a layer edge differ by the whole
    // highlight; they are few and counted separately.
    if (error > tolerance) {
      ++c.outliers;
    }
    c.maxError = std::max(c.maxError, error > tolerance ? 0.0 : error);
  }
  return c;
}

// Both ways of drawing the model view (renderer.h, HighlightPasses) against the reference: the
// worse of the two.
Comparison compareWithReference(Renderer& renderer, const Document& doc, const RenderRequest& r,
                                EvaluatorOptions options, const StorageOptions& storage = {},
                                double tolerance = 2e-3) {
  Comparison worst;
  for (HighlightPasses passes : {HighlightPasses::Single, HighlightPasses::Masked}) {
    RenderRequest q = r;
    q.passes = passes;
    const Comparison c = compareOnce(renderer, doc, q, options, storage, tolerance);
    worst.covered = c.covered;
    worst.lit = c.lit;
    worst.outliers = std::max(worst.outliers, c.outliers);
    worst.maxError = std::max(worst.maxError, c.maxError);
  }
  return worst;
}

TEST_F(RenderTest, GpuMatchesTheReferenceEvaluatorForEveryExample) {
  for (const std::string& id : exampleIds()) {
    SCOPED_TRACE(id);
    const Document doc = example(id);
    for (Vec3 light : {Vec3(0.35, 0.55, 1.0), Vec3(-0.6, 0.2, 0.5)}) {
      RenderRequest r;
      r.width = r.height = 128;
      r.light = glm::normalize(light);
      const Comparison c = compareWithReference(*renderer_, doc, r, {});
      std::printf(
          "%s light (%.2f %.2f %.2f): %d covered, %d with a highlight, %d outliers, "
          "max error %.2e\n",
          id.c_str(), r.light->x, r.light->y, r.light->z, c.covered, c.lit, c.outliers, c.maxError);
      EXPECT_GT(c.covered, 3000);  // the mesh fills a good part of the 128x128 frame
      EXPECT_GT(c.lit, 30);        // and the comparison covers real highlight pixels
      // At most 1% of the covered pixels may sit on an outline or edge (see the tolerance).
      EXPECT_LE(c.outliers, c.covered / 100) << c.outliers << " of " << c.covered;
    }
  }
}

TEST_F(RenderTest, LutVariantMatchesItsCpuTwin) {
  const Document doc = example("fig7-trefoil");
  for (int k : {64, 256, 1024}) {
    RenderRequest r;
    r.width = r.height = 128;
    r.curve = CurveCode::Lut;
    r.lutSize = k;
    r.light = glm::normalize(Vec3(0.1, 0.5, 1.0));
    const Comparison c = compareWithReference(*renderer_, doc, r, EvaluatorOptions{k});
    EXPECT_LE(c.outliers, c.covered / 100) << "K = " << k;
  }
}

TEST_F(RenderTest, GeneralBlendMatchesTheReference) {
  Document doc = example("fig7-trefoil");
  doc.highlight.configs[1].key = glm::normalize(Vec3(0.8, 0.1, 0.6));
  doc.highlight.configs[2].key = glm::normalize(Vec3(-0.3, 0.8, 0.5));
  RenderRequest r;
  r.width = r.height = 128;
  r.light = glm::normalize(Vec3(0.4, 0.3, 1.0));
  const Comparison c = compareWithReference(*renderer_, doc, r, {});
  EXPECT_LE(c.outliers, c.covered / 100);
}

TEST_F(RenderTest, MixedParameterisationsAndNonUniformAnglesMatchTheReference) {
  Document doc = example("fig7-trefoil");
  doc.highlight.configs[1].parameterisation = Parameterisation::Cartesian;
  // Move the control points off the uniform grid (binary-search segment lookup in the shader).
  const int n = static_cast<int>(doc.highlight.angles.size());
  std::vector<double> angles;
  angles.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i)
    angles.push_back(i == 0 ? 0.0 : kTwoPi * (i + 0.3 * std::sin(1.7 * i)) / n);
  for (Configuration& c : doc.highlight.configs)
    c.points = resampleCurve(doc.highlight.angles, c.points, angles);
  doc.highlight.angles = angles;
  ASSERT_FALSE(anglesAreUniform(doc.highlight.angles));
  for (Vec3 light : {Vec3(0.2, 0.9, 0.6), Vec3(0.9, 0.1, 0.5)}) {
    RenderRequest r;
    r.width = r.height = 128;
    r.light = glm::normalize(light);
    const Comparison c = compareWithReference(*renderer_, doc, r, {});
    EXPECT_GT(c.lit, 30);
    EXPECT_LE(c.outliers, c.covered / 100);
  }
}

TEST_F(RenderTest, SeveralLightsAndNoDiffuseMatchTheReference) {
  Document doc = example("fig10-colours");
  doc.scene.diffuse = {0, 0, 0};  // the variant without the diffuse term
  doc.scene.lights = {{glm::normalize(Vec3(0.3, 0.4, 1)), {1, 0.9, 0.8}},
                      {glm::normalize(Vec3(-0.7, 0.1, 0.7)), {0.3, 0.4, 1.0}},
                      {glm::normalize(Vec3(0.1, -0.8, 0.6)), {0.5, 0.5, 0.5}}};
  RenderRequest r;  // no override: the document's three lights
  r.width = r.height = 128;
  const Comparison c = compareWithReference(*renderer_, doc, r, {});
  EXPECT_GT(c.lit, 30);
  EXPECT_LE(c.outliers, c.covered / 100);
}

TEST_F(RenderTest, TangentRotationMatchesTheReferenceAndMovesTheHighlight) {
  Document doc = example("fig7-trefoil");
  RenderRequest r;
  r.width = r.height = 128;
  r.light = glm::normalize(Vec3(0.2, 0.6, 0.8));
  r.srgb8 = false;
  ASSERT_TRUE(renderer_->setDocument(doc).ok());
  auto unturned = renderer_->render(r);
  doc.scene.tangentRotation = 50;
  const Comparison c = compareWithReference(*renderer_, doc, r, {});
  EXPECT_GT(c.lit, 30);
  EXPECT_LE(c.outliers, c.covered / 100);
  auto turned = renderer_->render(r);
  ASSERT_TRUE(unturned.ok() && turned.ok());
  double change = 0;
  for (std::size_t i = 0; i < turned->rgbaF.size(); ++i)
    change = std::max(change, static_cast<double>(std::abs(turned->rgbaF[i] - unturned->rgbaF[i])));
  EXPECT_GT(change, 0.05);  // the trefoil turned on the surface
}

TEST_F(RenderTest, HardCasesRenderFinitePixels) {
  Document doc = example("fig10-colours");
  ASSERT_TRUE(renderer_->setDocument(doc).ok());
  const Vec3 lights[] = {{1, 0, 0}, {0, 0, -1}, {0.3, -1, 0.01}, {0, 1, 0}, {0, 0, 1}};
  for (Vec3 light : lights) {
    RenderRequest r;
    r.width = r.height = 64;
    r.srgb8 = false;
    r.light = light;
    auto f = renderer_->render(r);
    ASSERT_TRUE(f.ok()) << f.error();
    for (float v : f->rgbaF) ASSERT_TRUE(std::isfinite(v));
  }
  // A degenerate tangent everywhere: a sphere whose tangents lie along its normals (the
  // shader's Gram-Schmidt falls back to Duff et al.'s basis) and one with zero tangents.
  for (bool zero : {false, true}) {
    Mesh degenerate = makeSphere(48, 48);
    for (std::size_t i = 0; i < degenerate.tangents.size(); ++i)
      degenerate.tangents[i] = zero ? glm::vec3(0) : degenerate.normals[i];
    ASSERT_TRUE(renderer_->addMesh("degenerate", degenerate).ok());
    doc.scene.mesh = "degenerate";
    ASSERT_TRUE(renderer_->setDocument(doc).ok());
    RenderRequest q;
    q.width = q.height = 64;
    q.srgb8 = false;
    auto g = renderer_->render(q);
    ASSERT_TRUE(g.ok()) << g.error();
    for (float v : g->rgbaF) ASSERT_TRUE(std::isfinite(v));
  }
  // And the plane, seen face on: the view along R for a light straight above.
  doc.scene.mesh = "plane";
  ASSERT_TRUE(renderer_->setDocument(doc).ok());
  RenderRequest r;
  r.width = r.height = 64;
  r.srgb8 = false;
  auto f = renderer_->render(r);
  ASSERT_TRUE(f.ok()) << f.error();
  for (float v : f->rgbaF) ASSERT_TRUE(std::isfinite(v));
}

// The masked model view (a prepass marks where the highlight may be non-zero, the full shader
// runs only there) gives the single pass's pixels: on every example, every procedural mesh, and
// lights from overhead to grazing and below the horizon, in 8-bit frames and in linear float.
// Where the mark is missing the full shader adds exactly zero, and where it is present the same
// program computes the same value, so the frames are equal; the test allows no difference. The
// second pass is scissored to the marked pixels' bounding box (and, as MaskedFullFrame, not):
// a box one pixel too small fails here.
TEST_F(RenderTest, MaskedModelViewEqualsTheSinglePass) {
  if (!renderer_->info().stencilExport)
    GTEST_SKIP() << "no GL_ARB_shader_stencil_export: the masked view draws one pass";
  const Vec3 lights[] = {{0.35, 0.55, 1.0}, {-0.6, 0.2, 0.5}, {1, 0, 0.02}, {0, 0, -1}};
  int marked = 0;
  for (const std::string& id : exampleIds()) {
    Document doc = example(id);
    for (const char* mesh : {"sphere", "torus", "vase", "plane"}) {
      doc.scene.mesh = mesh;
      ASSERT_TRUE(renderer_->setDocument(doc).ok());
      for (Vec3 light : lights)
        for (bool srgb8 : {true, false}) {
          SCOPED_TRACE(id + " " + mesh + (srgb8 ? " 8-bit" : " float"));
          RenderRequest r;
          r.width = r.height = 96;
          r.light = glm::normalize(light);
          r.srgb8 = srgb8;
          r.passes = HighlightPasses::Single;
          auto single = renderer_->render(r);
          // The second pass scissored to the marked pixels' box, and over the whole frame.
          for (HighlightPasses passes :
               {HighlightPasses::Masked, HighlightPasses::MaskedFullFrame}) {
            r.passes = passes;
            auto masked = renderer_->render(r);
            ASSERT_TRUE(single.ok() && masked.ok());
            if (srgb8) {
              ASSERT_EQ(single->rgba8.size(), masked->rgba8.size());
              std::size_t differ = 0;
              for (std::size_t i = 0; i < single->rgba8.size(); ++i)
                differ += single->rgba8[i] != masked->rgba8[i];
              EXPECT_EQ(differ, 0u);
            } else {
              ASSERT_EQ(single->rgbaF.size(), masked->rgbaF.size());
              std::size_t differ = 0;
              for (std::size_t i = 0; i < single->rgbaF.size(); ++i)
                differ += single->rgbaF[i] != masked->rgbaF[i];
              EXPECT_EQ(differ, 0u);
              for (float v : masked->rgbaF) ASSERT_TRUE(std::isfinite(v));
            }
          }
          ++marked;
        }
    }
  }
  EXPECT_GT(marked, 100);
}

// The prepass is a program of its own, compiled once: the masked view really draws in two.
TEST_F(RenderTest, MaskedModelViewCompilesItsPrepassOnce) {
  if (!renderer_->info().stencilExport)
    GTEST_SKIP() << "no GL_ARB_shader_stencil_export: the masked view draws one pass";
  // A renderer of its own (the shared one may hold every program already), on a thread of its
  // own so that the shared renderer's context stays current on this one.
  std::thread([] {
    auto created = Renderer::create();
    ASSERT_TRUE(created.ok()) << created.error();
    Renderer& renderer = *created.value();
    Document doc = example("fig7-trefoil");
    doc.scene.lights.push_back(DirectionalLight{Vec3(0, 1, 1), Rgb(0.5)});
    ASSERT_TRUE(renderer.setDocument(doc).ok());
    RenderRequest r;
    r.width = r.height = 32;
    r.passes = HighlightPasses::Single;
    ASSERT_TRUE(renderer.render(r).ok());
    const std::size_t single = renderer.programCount();
    r.passes = HighlightPasses::Masked;
    ASSERT_TRUE(renderer.render(r).ok());
    EXPECT_EQ(renderer.programCount(), single + 1);
    ASSERT_TRUE(renderer.render(r).ok());
    EXPECT_EQ(renderer.programCount(), single + 1);
  }).join();
}

// The plane view, pixel by pixel against sampleOnPlane, away from the curve's outline; returns
// the largest difference of the green channel.
double planeViewError(Renderer& renderer, const Document& doc, Vec3 localLight, int* checked,
                      int side = 64) {
  EXPECT_TRUE(renderer.setDocument(doc).ok());
  RenderRequest r;
  r.view = ViewCode::Plane;
  r.width = r.height = side;
  r.srgb8 = false;
  r.localLight = localLight;
  auto f = renderer.render(r);
  EXPECT_TRUE(f.ok()) << f.error();
  if (!f.ok()) return INFINITY;
  const HighlightEvaluator evaluator(doc.highlight, {}, chooseLayerStorage(doc.highlight));
  double worst = 0;
  *checked = 0;
  for (int y = 0; y < r.height; ++y)
    for (int x = 0; x < r.width; ++x) {
      // Pixel centre in plane units; row 0 is the top, so y grows downwards on screen.
      const Vec2 p((x + 0.5) / r.width * 2 - 1, 1 - (y + 0.5) / r.height * 2);
      if (glm::length(p) > 0.98) continue;
      const HighlightSample s = evaluator.sampleOnPlane(localLight, p);
      if (std::abs(s.s - 1) < 0.03) continue;  // the outline
      const std::size_t i = (static_cast<std::size_t>(y) * r.width + x) * 4;
      for (int c = 0; c < 3; ++c)
        worst = std::max(worst, std::abs(f->rgbaF[i + c] - s.highlight[c]));
      ++*checked;
    }
  return worst;
}

// Where the unit sphere (radius 1 at the origin) covers the frame, ray-cast on the CPU through
// core's camera (camera.h) at every pixel centre: the twin of the sphere mesh's coverage.
struct Coverage {
  int covered = 0;
  double meanX = 0, meanY = 0;  ///< the covered pixels' centroid (pixel units, row 0 on top)
};

Coverage sphereCoverageOnTheCpu(const Camera& camera, int width, int height,
                                std::vector<bool>& mask) {
  const glm::dmat4 worldFromClip = glm::inverse(
      clipFromView(camera, static_cast<double>(width) / height) * viewFromWorld(camera));
  const Vec3 eye = cameraEye(camera);
  Coverage c;
  mask.assign(static_cast<std::size_t>(width) * height, false);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      // Row 0 is the top row (the renderer flips y for its readback).
      const glm::dvec4 far =
          worldFromClip * glm::dvec4((x + 0.5) / width * 2 - 1, 1 - (y + 0.5) / height * 2, 1, 1);
      const Vec3 d = glm::normalize(Vec3(far) / far.w - eye);
      // |eye + t d| = 1 has a real root when (eye . d)^2 - (|eye|^2 - 1) >= 0.
      const double b = glm::dot(eye, d);
      if (b * b - (glm::dot(eye, eye) - 1) < 0) continue;
      mask[static_cast<std::size_t>(y) * width + x] = true;
      ++c.covered;
      c.meanX += x;
      c.meanY += y;
    }
  }
  if (c.covered) c.meanX /= c.covered, c.meanY /= c.covered;
  return c;
}

// Issue 13's pan: a camera with a target looks at it. The sphere's picture moves by the pixels
// core's projection says, its coverage is the CPU ray-cast's (the mesh is a tessellation of the
// unit sphere, so they differ only along the outline), the G-buffer's view directions come from
// the panned eye, and the shading still matches the reference evaluator.
TEST_F(RenderTest, APannedCameraMovesThePictureWhereTheCpuTwinPutsIt) {
  const Document doc = example("fig7-trefoil");
  ASSERT_EQ(doc.scene.mesh, "sphere");
  ASSERT_TRUE(renderer_->setDocument(doc).ok());
  constexpr int kSide = 128;
  // Far enough that the panned sphere stays inside the frame (its outline is 36 pixels round).
  const Camera unpanned{0, 0, 5, 40};
  Camera panned = unpanned;
  panned.target = Vec3(0.3, 0.2, 0);
  Coverage gpu[2];
  for (int k = 0; k < 2; ++k) {
    const Camera& camera = k == 0 ? unpanned : panned;
    SCOPED_TRACE(k == 0 ? "unpanned" : "panned");
    RenderRequest r;
    r.width = r.height = kSide;
    r.camera = camera;
    r.light = glm::normalize(Vec3(0.35, 0.55, 1.0));
    auto g = renderer_->renderGBuffer(r);
    ASSERT_TRUE(g.ok()) << g.error();
    std::vector<bool> cpuMask;
    const Coverage cpu = sphereCoverageOnTheCpu(camera, kSide, kSide, cpuMask);
    int differ = 0;
    double worstView = 0;
    const Vec3 eye = cameraEye(camera);
    for (int i = 0; i < kSide * kSide; ++i) {
      const std::size_t j = static_cast<std::size_t>(i) * 4;
      const bool covered = g->normal[j + 3] != 0;
      if (covered != cpuMask[static_cast<std::size_t>(i)]) ++differ;
      if (!covered) continue;
      ++gpu[k].covered;
      gpu[k].meanX += i % kSide;
      gpu[k].meanY += i / kSide;
      const Vec3 position(g->position[j], g->position[j + 1], g->position[j + 2]);
      const Vec3 view(g->view[j], g->view[j + 1], g->view[j + 2]);
      worstView = std::max(worstView, glm::length(view - glm::normalize(eye - position)));
    }
    gpu[k].meanX /= gpu[k].covered;
    gpu[k].meanY /= gpu[k].covered;
    std::printf(
        "%s: %d covered (CPU %d), %d differ, centroid (%.2f, %.2f) (CPU %.2f, %.2f), "
        "view error %.1e\n",
        k == 0 ? "unpanned" : "panned", gpu[k].covered, cpu.covered, differ, gpu[k].meanX,
        gpu[k].meanY, cpu.meanX, cpu.meanY, worstView);
    // The outline: about 2 pi r pixels for a disc of radius r = sqrt(covered / pi); the mesh's
    // facets sit inside the sphere by at most 1 - cos(pi / segments), under a pixel here.
    const double outline = 2 * std::sqrt(kPi * cpu.covered);
    EXPECT_LT(differ, outline);
    EXPECT_NEAR(gpu[k].meanX, cpu.meanX, 0.25);
    EXPECT_NEAR(gpu[k].meanY, cpu.meanY, 0.25);
    // float32 positions and directions against double: 1e-5 is hundreds of float ulps.
    EXPECT_LT(worstView, 1e-5);
    const Comparison shading = compareWithReference(*renderer_, doc, r, {});
    EXPECT_GT(shading.lit, 30);
    EXPECT_LE(shading.outliers, shading.covered / 100);
  }
  // The origin (the sphere's centre) is at the target's depth: it moves by the target's offset
  // over the size of a pixel there, 2 d tan(fovY / 2) / side, left and down for a target right
  // and up of it: 0.3 / (2 * 5 * tan 20 deg / 128) = 10.6 pixels and 7.0. The picture of the
  // sphere moves further, as perspective says (its outline spans tan(a - b) to tan(a + b) for
  // its centre at angle a off the axis and its half-angle b = asin(1 / 5)): 4% here, which the
  // CPU ray-cast above has too; checked against it.
  const double pixel = 2 * unpanned.distance * std::tan(glm::radians(unpanned.fovY) / 2) / kSide;
  std::vector<bool> mask;
  const Coverage cpuUnpanned = sphereCoverageOnTheCpu(unpanned, kSide, kSide, mask);
  const Coverage cpuPanned = sphereCoverageOnTheCpu(panned, kSide, kSide, mask);
  const double cpuShiftX = cpuPanned.meanX - cpuUnpanned.meanX;
  const double cpuShiftY = cpuPanned.meanY - cpuUnpanned.meanY;
  std::printf(
      "the picture moved (%.2f, %.2f) pixels, the CPU's (%.2f, %.2f); the origin's %.2f, "
      "%.2f\n",
      gpu[1].meanX - gpu[0].meanX, gpu[1].meanY - gpu[0].meanY, cpuShiftX, cpuShiftY,
      -panned.target.x / pixel, panned.target.y / pixel);
  EXPECT_NEAR(gpu[1].meanX - gpu[0].meanX, cpuShiftX, 0.25);
  EXPECT_NEAR(gpu[1].meanY - gpu[0].meanY, cpuShiftY, 0.25);
  // Left and down, by 1 to 1.2 times the origin's move.
  EXPECT_LT(cpuShiftX, -panned.target.x / pixel);
  EXPECT_GT(cpuShiftX, -panned.target.x / pixel * 1.2);
  EXPECT_GT(cpuShiftY, panned.target.y / pixel);
  EXPECT_LT(cpuShiftY, panned.target.y / pixel * 1.2);
}

TEST_F(RenderTest, PlaneViewShowsTheHighlightOnThePlane) {
  int checked = 0;
  EXPECT_LE(planeViewError(*renderer_, example("fig7-trefoil"), {0, 0, 1}, &checked, 96), 2e-3);
  EXPECT_GT(checked, 5000);
}

TEST_F(RenderTest, OnlyChangesAreUploaded) {
  // fig8's layers are stored at full size (layer_storage.h), so one more brush dab keeps the
  // layout and changes one slice (fig7's 1x128 layout changes shape: see the next test).
  Document doc = example("fig8-dispersion");
  ASSERT_TRUE(renderer_->setDocument(doc).ok());
  const UploadCounters before = renderer_->uploads();
  ASSERT_TRUE(renderer_->setDocument(doc).ok());
  EXPECT_EQ(renderer_->uploads().curve, before.curve);
  EXPECT_EQ(renderer_->uploads().layerSlices, before.layerSlices);
  // Paint one configuration: one slice goes up, the curves stay.
  BrushStrokeOp brush;
  brush.config = 2;
  brush.points = {{0.3, 0.3}};
  ASSERT_TRUE(applyOp(doc, brush).ok());
  ASSERT_TRUE(renderer_->setDocument(doc).ok());
  EXPECT_EQ(renderer_->uploads().layerSlices, before.layerSlices + 1);
  EXPECT_EQ(renderer_->uploads().curve, before.curve);
  // Move a control point: the curve texture goes up, no layer.
  ASSERT_TRUE(applyOp(doc, EditControlPointOp{0, 3, 0.2, {}, {}}).ok());
  ASSERT_TRUE(renderer_->setDocument(doc).ok());
  EXPECT_EQ(renderer_->uploads().curve, before.curve + 1);
  EXPECT_EQ(renderer_->uploads().layerSlices, before.layerSlices + 1);
  // A light or camera change uploads nothing.
  doc.scene.lights[0].direction = {1, 1, 1};
  ASSERT_TRUE(renderer_->setDocument(doc).ok());
  EXPECT_EQ(renderer_->uploads().curve, before.curve + 1);
}

// Issue 18: the renderer uploads what gpuMemory() reports, for every example and after a paint
// op that changes the layout (a dab on fig7's one-column layers makes them two-dimensional: every
// slice goes up again, at the new size).
TEST_F(RenderTest, LayerTextureHoldsWhatGpuMemoryReports) {
  for (const std::string& id : exampleIds()) {
    SCOPED_TRACE(id);
    const Document doc = example(id);
    ASSERT_TRUE(renderer_->setDocument(doc).ok());
    EXPECT_EQ(renderer_->uploads().layerTextureBytes, gpuMemory(doc.highlight).layerBytes);
  }
  // fig7's layers are linear gradients over fills: described, no texture at all. A dab on one
  // colour layer makes that layer texels: one slice (its configuration's) goes up.
  Document doc = example("fig7-trefoil");
  ASSERT_TRUE(renderer_->setDocument(doc).ok());
  const LayerStorage before = chooseLayerStorage(doc.highlight);
  EXPECT_EQ(before.channels, LayerChannels::None);
  EXPECT_TRUE(before.anyDescribed());
  EXPECT_EQ(renderer_->uploads().layerTextureBytes, 0u);
  EXPECT_EQ(renderer_->uploads().layerParameterBytes, gpuMemory(doc.highlight).parameterBytes);
  const int slices = renderer_->uploads().layerSlices;
  BrushStrokeOp brush;
  brush.config = 2;
  brush.layer = LayerKind::Color;
  brush.points = {{0.3, 0.3}};
  ASSERT_TRUE(applyOp(doc, brush).ok());
  ASSERT_TRUE(renderer_->setDocument(doc).ok());
  const LayerStorage after = chooseLayerStorage(doc.highlight);
  EXPECT_GT(after.width, 1);
  EXPECT_EQ(after.sliceCount(), 1);
  EXPECT_EQ(renderer_->uploads().layerSlices, slices + 1);
  EXPECT_EQ(renderer_->uploads().layerTextureBytes, gpuMemory(doc.highlight).layerBytes);
  EXPECT_EQ(renderer_->uploads().layerTextureBytes, after.sliceBytes());
  EXPECT_EQ(renderer_->uploads().layerParameterBytes, gpuMemory(doc.highlight).parameterBytes);
  // And the GPU still draws what its twin computes from the new layout.
  RenderRequest r;
  r.width = r.height = 128;
  r.light = glm::normalize(Vec3(0.35, 0.55, 1.0));
  const Comparison c = compareWithReference(*renderer_, doc, r, {});
  EXPECT_LE(c.outliers, c.covered / 100);
}

// The 8-bit layouts (SRGB8_ALPHA8 with linear alpha, R8 read as alpha through the swizzle) and
// the reduced ones, against the twin that decodes the same bytes. A bound of 16 steps makes
// every example 8-bit (fig7 at 1 x 64, fig9 at 128 x 128 in one channel). Tolerance: the
// examples' 2e-3 (layer_storage.h's rounding is the twin's too, so only the GPU's filter
// weights and float math differ), plus 1/510: a GPU may return the filtered value of an 8-bit
// UNORM texture at 8-bit precision (llvmpipe does for R8), half a code of the intensity, times
// a colour and a light <= 1. SRGB8_ALPHA8's colour is decoded to float before filtering.
TEST_F(RenderTest, EightBitAndReducedLayersMatchTheirTwin) {
  StorageOptions loose;
  loose.tolerance = 16.0 / 255;
  loose.describe = false;  // the texture path for every layer (described ones have no texels)
  renderer_->setLayerStorage(loose);
  for (const std::string& id : exampleIds()) {
    SCOPED_TRACE(id);
    const Document doc = example(id);
    const LayerStorage s = chooseLayerStorage(doc.highlight, loose);
    EXPECT_EQ(s.precision, TexelPrecision::Unorm8);
    ASSERT_TRUE(renderer_->setDocument(doc).ok());
    EXPECT_EQ(renderer_->uploads().layerTextureBytes, gpuMemory(doc.highlight, s).layerBytes);
    RenderRequest r;
    r.width = r.height = 128;
    r.light = glm::normalize(Vec3(0.35, 0.55, 1.0));
    const Comparison c = compareWithReference(*renderer_, doc, r, {}, loose, 2e-3 + 1.0 / 510);
    std::printf("%s, %s %dx%d: %d covered, %d lit, %d outliers, max error %.2e\n", id.c_str(),
                s.channels == LayerChannels::Intensity ? "R8" : "SRGB8_ALPHA8", s.width, s.height,
                c.covered, c.lit, c.outliers, c.maxError);
    EXPECT_GT(c.lit, 30);
    EXPECT_LE(c.outliers, c.covered / 100) << c.outliers << " of " << c.covered;
  }
  renderer_->setLayerStorage({});
}

// Issue 18: described layers are evaluated in the shader from their parameters (no texel), as
// the CPU twin evaluates them (evaluateDescription). Tolerance: the examples' 2e-3 holds with room
// to spare: nothing is rounded to half floats or filtered; what remains is float32 against
// double in t(p) (relative ~1e-7 of a parameter of order 1, times a stop slope of at most a
// few units per unit t), in the stops' interpolation and the blend (~1e-7 each), and the frame
// math as before (~1e-6). Pixels where float and double disagree about being inside the curve,
// on which side of a stop of two colours at one position, or about an angular gradient's seam
// (t jumps from 1 to 0 there) differ by a step: they are the outliers, at most 1% as elsewhere.
// fig8 and fig10 on the vase (their mesh) and the sphere, and random descriptions of every kind
// on polar and Cartesian configurations.
TEST_F(RenderTest, DescribedLayersMatchTheirTwin) {
  std::vector<std::pair<std::string, Document>> docs;
  for (const char* id : {"fig8-dispersion", "fig10-colours"}) {
    Document doc = example(id);
    docs.emplace_back(std::string(id) + " on its mesh", doc);
    doc.scene.mesh = "sphere";
    docs.emplace_back(std::string(id) + " on the sphere", doc);
  }
  std::mt19937 rng(1818);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 4; ++trial) {
    Document doc = example("fig7-trefoil");  // three configurations, canonical keys
    for (int k = 0; k < 3; ++k) {
      Configuration& c = doc.highlight.configs[static_cast<std::size_t>(k)];
      c.parameterisation = (trial + k) % 2 ? Parameterisation::Cartesian : Parameterisation::Polar;
      const Configuration fresh = makeConfiguration(
          c.name, c.key, static_cast<int>(c.points.size()), 0.3, doc.highlight.layerSize,
          Rgb(u(rng), u(rng), u(rng)), 0.5 + 0.5 * u(rng));
      c.color = fresh.color;
      c.intensity = fresh.intensity;
      for (int g = 0; g < 1 + (trial + k) % 4; ++g)
        for (LayerKind layer : {LayerKind::Color, LayerKind::Intensity}) {
          GradientOp op;
          op.config = k;
          op.layer = layer;
          op.kind = static_cast<GradientKind>((trial + g) % 3);
          op.start = {0.2 + 0.6 * u(rng), 0.2 + 0.6 * u(rng)};
          op.end = op.start + Vec2(0.3 + 0.5 * u(rng), 0.6 * u(rng) - 0.3);
          op.stops = {{0, Rgb(u(rng), u(rng), u(rng))},
                      {0.3 + 0.4 * u(rng), Rgb(u(rng), u(rng), u(rng))},
                      {1, Rgb(u(rng), u(rng), u(rng))}};
          op.opacity = 0.3 + 0.7 * u(rng);
          ASSERT_TRUE(applyOp(doc, op).ok());
        }
      ASSERT_NE(c.color.description(), nullptr);
      ASSERT_NE(c.intensity.description(), nullptr);
    }
    docs.emplace_back("random #" + std::to_string(trial), doc);
  }
  for (const auto& [what, doc] : docs) {
    SCOPED_TRACE(what);
    const LayerStorage s = chooseLayerStorage(doc.highlight);
    EXPECT_TRUE(s.anyDescribed());
    ASSERT_TRUE(renderer_->setDocument(doc).ok());
    EXPECT_EQ(renderer_->uploads().layerTextureBytes, gpuMemory(doc.highlight).layerBytes);
    EXPECT_EQ(renderer_->uploads().layerParameterBytes, gpuMemory(doc.highlight).parameterBytes);
    for (Vec3 light : {Vec3(0.35, 0.55, 1.0), Vec3(-0.6, 0.2, 0.5), Vec3(0.9, 0.1, 0.3)}) {
      RenderRequest r;
      r.width = r.height = 128;
      r.light = glm::normalize(light);
      const Comparison c = compareWithReference(*renderer_, doc, r, {});
      std::printf("%s light (%.2f %.2f %.2f): %d covered, %d lit, %d outliers, max error %.2e\n",
                  what.c_str(), r.light->x, r.light->y, r.light->z, c.covered, c.lit, c.outliers,
                  c.maxError);
      EXPECT_LE(c.outliers, c.covered / 100) << c.outliers << " of " << c.covered;
    }
  }
  // fig8 needs no texture; the paper's budget.
  const Document fig8 = example("fig8-dispersion");
  EXPECT_EQ(gpuMemory(fig8.highlight).layerBytes, 0u);
  EXPECT_LE(gpuMemory(fig8.highlight).totalBytes(), 40960u);
}

// Issue 11: a local light of 1e20,0,1e20 (or 1e300, 1e-30) drew no highlight, because the shader
// normalised it in float32.
TEST_F(RenderTest, PlaneViewTakesLocalLightsOfAnyLength) {
  const Document doc = example("fig7-trefoil");
  for (double scale : {1.0, 1e20, 1e300, 1e-30, 5e-324}) {
    int checked = 0;
    const double error = planeViewError(*renderer_, doc, Vec3(scale, 0, scale), &checked);
    std::printf("plane view, local light %g,0,%g: max error %.2e over %d pixels\n", scale, scale,
                error, checked);
    EXPECT_GT(checked, 1500);
    EXPECT_LE(error, 2e-3) << scale;
  }
  RenderRequest zero;
  zero.view = ViewCode::Plane;
  zero.localLight = Vec3(0);
  ASSERT_TRUE(renderer_->setDocument(doc).ok());
  auto f = renderer_->render(zero);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.problems()[0].pointer, "/localLight");
}

// Issue 11: keys as close as validation allows made the blend ill-conditioned; at the tie between
// them GPU and reference differed by 0.47 in linear colour. Near-coincident keys now blend as
// one (blend.h, kKeyMergeAngle), so both agree within the usual tolerance, on the plane and on
// the model.
TEST_F(RenderTest, KeysAtTheMinimumSeparationMatchTheReference) {
  Document doc = example("fig10-colours");
  ASSERT_GE(doc.highlight.configs.size(), 3u);
  const double half = kMinKeySeparation * 1.01 / 2;
  doc.highlight.configs[0].key = Vec3(std::sin(half), 0, std::cos(half));
  doc.highlight.configs[1].key = Vec3(-std::sin(half), 0, std::cos(half));
  ASSERT_TRUE(validateDocument(doc).empty()) << validateDocument(doc)[0].toString();
  for (Vec3 light : {Vec3(0, 0, 1), Vec3(1e-7, 0, 1), Vec3(0.3, 0.2, 1)}) {
    int checked = 0;
    const double error = planeViewError(*renderer_, doc, light, &checked);
    std::printf("close keys, plane view, light %g %g %g: max error %.2e\n", light.x, light.y,
                light.z, error);
    EXPECT_GT(checked, 500);
    EXPECT_LE(error, 2e-3);
  }
  RenderRequest r;
  r.width = r.height = 128;
  r.light = glm::normalize(Vec3(0.05, 0.02, 1.0));
  const Comparison c = compareWithReference(*renderer_, doc, r, {});
  std::printf("close keys, model view: %d covered, %d lit, %d outliers, max error %.2e\n",
              c.covered, c.lit, c.outliers, c.maxError);
  EXPECT_GT(c.lit, 30);
  EXPECT_LE(c.outliers, c.covered / 100);
}

// Every feature axis, combined at random (seeded): configuration counts 1 to 16 with random
// keys (canonical for some 3s), random Cartesian masks, diffuse on and off, textured or uniform
// colour and intensity, uniform or not angles, 1 to kMaxLights lights, exact or LUT curves. Each
// document is checked to compile the feature set it was built for, then rendered and compared
// with the reference pixel by pixel.
TEST_F(RenderTest, SeededFeatureCombinationsMatchTheReference) {
  std::mt19937 rng(1108);
  auto uniform = [&](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  for (int trial = 0; trial < 24; ++trial) {
    Document doc = example("default");
    const int configs = trial < 16 ? trial + 1 : 1 + static_cast<int>(rng() % 16);
    const bool canonicalKeys = configs == 3 && (trial == 2 || rng() % 2 == 0);
    const bool uniformAngles = rng() % 2 == 0;
    const int n = 12;
    std::vector<double> angles;
    for (int i = 0; i < n; ++i)
      angles.push_back(uniformAngles || i == 0 ? kTwoPi * i / n
                                               : kTwoPi * (i + 0.3 * std::sin(1.7 * i)) / n);
    const int size = 16;
    Highlight& h = doc.highlight;
    h.angles = angles;
    h.layerSize = size;
    h.configs.clear();
    h.selected = 0;
    std::uint32_t mask = 0;
    bool colorTextured = false, intensityTextured = false;
    for (int k = 0; k < configs; ++k) {
      Vec3 key;
      if (canonicalKeys) {
        key = Vec3(k == 1, k == 2, k == 0);
      } else {
        // Spread over the upper hemisphere; retried until it is clear of the others.
        for (bool clear = false; !clear;) {
          key = glm::normalize(Vec3(uniform(-1, 1), uniform(-1, 1), uniform(0.05, 1)));
          clear = true;
          for (const Configuration& c : h.configs) clear = clear && angleBetween(c.key, key) > 0.05;
        }
      }
      Configuration c = makeConfiguration("c" + std::to_string(k), key, n, uniform(0.25, 0.6), size,
                                          Rgb(uniform(0.2, 1), uniform(0.2, 1), uniform(0.2, 1)),
                                          uniform(0.3, 1));
      for (ControlPoint& p : c.points) p.radius = uniform(0.25, 0.6);
      if (rng() % 2) {
        c.parameterisation = Parameterisation::Cartesian;
        mask |= 1u << k;
      }
      if (rng() % 3 == 0) {
        colorTextured = true;
        for (int y = 0; y < size; ++y)
          for (int x = 0; x < size; ++x)
            c.color.at(x, y) = glm::vec3(0.2f + 0.8f * x / size, 0.5f, 0.2f + 0.8f * y / size);
      }
      if (rng() % 3 == 0) {
        intensityTextured = true;
        for (int y = 0; y < size; ++y)
          for (int x = 0; x < size; ++x) c.intensity.at(x, y) = 0.3f + 0.7f * ((x + y) % 5) / 4.f;
      }
      h.configs.push_back(std::move(c));
    }
    const bool diffuse = rng() % 2 == 0;
    doc.scene.diffuse = diffuse ? Rgb(0.3, 0.25, 0.2) : Rgb(0);
    const int lights = 1 + static_cast<int>(rng() % kMaxLights);
    doc.scene.lights.clear();
    for (int i = 0; i < lights; ++i)
      doc.scene.lights.push_back(
          {glm::normalize(Vec3(uniform(-0.6, 0.6), uniform(-0.6, 0.6), 1)), Rgb(1.0 / lights)});
    const bool lut = rng() % 4 == 0;
    ASSERT_TRUE(validateDocument(doc).empty()) << validateDocument(doc)[0].toString();

    const FeatureSet f =
        featuresOf(doc, {ViewCode::Model, lut ? CurveCode::Lut : CurveCode::Exact});
    SCOPED_TRACE(describe(f));
    EXPECT_EQ(f.configCount, configs == 1 ? 1 : configs);
    EXPECT_EQ(f.blend, configs == 1    ? BlendCode::Single
                       : canonicalKeys ? BlendCode::Canonical
                                       : BlendCode::General);
    EXPECT_EQ(f.cartesianMask, configs == 1 ? (mask & 1u) : mask);
    EXPECT_EQ(f.diffuse, diffuse);
    EXPECT_EQ(f.colorTextured, colorTextured);
    EXPECT_EQ(f.intensityTextured, intensityTextured);
    EXPECT_EQ(f.lightCount, lights);
    EXPECT_EQ(f.uniformAngles, uniformAngles);

    RenderRequest r;  // the document's own lights
    r.width = r.height = 64;
    if (lut) {
      r.curve = CurveCode::Lut;
      r.lutSize = 256;
    }
    const Comparison c = compareWithReference(*renderer_, doc, r, EvaluatorOptions{lut ? 256 : 0});
    std::printf("%s: %d covered, %d lit, %d outliers, max error %.2e\n", describe(f).c_str(),
                c.covered, c.lit, c.outliers, c.maxError);
    EXPECT_GT(c.covered, 500);
    EXPECT_LE(c.outliers, c.covered / 50) << c.outliers << " of " << c.covered;
  }
}

// renderUnderLights shades a G-buffer drawn once instead of drawing the mesh per light. The
// G-buffer holds the interpolated normal, tangent and position as float32, so each full-screen
// pass starts from exactly the values the mesh pass's inputs hold at that pixel and runs the
// same shader code on them: the frames must equal render()'s for the same light, with no
// difference allowed, for every example on several meshes, lights from overhead to grazing and
// below the horizon, one pass and two, exact and LUT curves, 8-bit and float frames.
TEST_F(RenderTest, FramesUnderLightsAreTheStillsOfEachLight) {
  const std::vector<Vec3> lights = {glm::normalize(Vec3(0.35, 0.55, 1.0)),
                                    glm::normalize(Vec3(-0.6, 0.2, 0.5)),
                                    glm::normalize(Vec3(1, 0, 0.02)), Vec3(0, 0, -1)};
  int lit = 0;
  for (const std::string& id : exampleIds()) {
    Document doc = example(id);
    for (const char* mesh : {"sphere", "torus", "plane"}) {
      doc.scene.mesh = mesh;
      ASSERT_TRUE(renderer_->setDocument(doc).ok());
      for (HighlightPasses passes :
           {HighlightPasses::Single, HighlightPasses::Masked, HighlightPasses::MaskedFullFrame})
        for (CurveCode curve : {CurveCode::Exact, CurveCode::Lut})
          for (bool srgb8 : {true, false}) {
            SCOPED_TRACE(
                id + " " + mesh + (passes == HighlightPasses::Single ? " one pass" : " two") +
                (curve == CurveCode::Lut ? " lut" : " exact") + (srgb8 ? " 8-bit" : " float"));
            RenderRequest r;
            r.width = 80;
            r.height = 64;
            r.camera = doc.scene.camera;
            r.camera->yaw += 30;
            r.passes = passes;
            r.curve = curve;
            r.srgb8 = srgb8;
            auto frames = renderer_->renderUnderLights(r, lights);
            ASSERT_TRUE(frames.ok()) << frames.error();
            ASSERT_EQ(frames->size(), lights.size());
            for (std::size_t i = 0; i < lights.size(); ++i) {
              r.light = lights[i];
              auto still = renderer_->render(r);
              ASSERT_TRUE(still.ok()) << still.error();
              const Frame& got = frames.value()[i];
              EXPECT_EQ(got.width, 80);
              EXPECT_EQ(got.height, 64);
              if (srgb8) {
                EXPECT_TRUE(got.rgba8 == still->rgba8) << "light " << i;
              } else {
                ASSERT_EQ(got.rgbaF.size(), still->rgbaF.size());
                std::size_t differ = 0;
                for (std::size_t k = 0; k < got.rgbaF.size(); ++k)
                  differ += std::memcmp(&got.rgbaF[k], &still->rgbaF[k], sizeof(float)) != 0;
                EXPECT_EQ(differ, 0u) << "light " << i;
                for (std::size_t k = 0; k < got.rgbaF.size(); k += 4) lit += got.rgbaF[k] > 0.5f;
              }
            }
            r.light.reset();
          }
    }
  }
  EXPECT_GT(lit, 1000);  // the frames show highlights, not only background
}

TEST_F(RenderTest, FramesUnderLightsRefuseWhatTheyCannotDraw) {
  ASSERT_TRUE(renderer_->setDocument(example("fig7-trefoil")).ok());
  RenderRequest r;
  r.width = r.height = 32;
  auto bad = renderer_->renderUnderLights(r, {Vec3(0, 0, 1), Vec3(0, 0, 0)});
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.problems()[0].pointer, "/lights/1");
  auto infinite = renderer_->renderUnderLights(r, {Vec3(0, 0, INFINITY)});
  ASSERT_FALSE(infinite.ok());
  EXPECT_EQ(infinite.problems()[0].pointer, "/lights/0");
  r.view = ViewCode::Plane;
  auto plane = renderer_->renderUnderLights(r, {Vec3(0, 0, 1)});
  ASSERT_FALSE(plane.ok());
  EXPECT_EQ(plane.problems()[0].pointer, "/view");
  r.view = ViewCode::Model;
  r.width = 0;
  auto empty = renderer_->renderUnderLights(r, {Vec3(0, 0, 1)});
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.problems()[0].pointer, "/size");
  r.width = 32;
  auto none = renderer_->renderUnderLights(r, {});
  ASSERT_TRUE(none.ok()) << none.error();
  EXPECT_TRUE(none->empty());
}

TEST_F(RenderTest, BadRequestsAreErrors) {
  ASSERT_TRUE(renderer_->setDocument(example("default")).ok());
  RenderRequest r;
  r.width = 0;
  EXPECT_FALSE(renderer_->render(r).ok());
  Document doc = example("default");
  doc.scene.mesh = "teapot-that-does-not-exist";
  ASSERT_TRUE(renderer_->setDocument(doc).ok());
  auto f = renderer_->render(RenderRequest{});
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.problems()[0].pointer, "/scene/mesh");
}

}  // namespace
}  // namespace glint::renderer
