// glint render: a still of a document through the renderer, written by OpenImageIO.
#include <algorithm>
#include <iostream>

#include <glm/geometric.hpp>

#include "args.h"
#include "commands.h"
#include "glint/core/ops.h"
#include "glint/renderer/feature_set.h"
#include "glint/renderer/image.h"
#include "glint/renderer/mesh.h"
#include "glint/renderer/renderer.h"

namespace glint::cli {

namespace {

int fail(const Problem& p) {
  std::cerr << "glint: render" << (p.pointer.empty() ? "" : " " + p.pointer) << ": " << p.message
            << "\n";
  return 2;
}

Result<std::pair<int, int>> parseSize(const std::string& text) {
  const auto x = text.find('x');
  if (x == std::string::npos) return Problem{"--size", "must look like 512x512"};
  auto w = parseNumbers(text.substr(0, x), 1);
  auto h = parseNumbers(text.substr(x + 1), 1);
  if (!w || !h) return Problem{"--size", "must look like 512x512"};
  const double wv = w.value()[0], hv = h.value()[0];
  if (wv != std::floor(wv) || hv != std::floor(hv) || wv < 1 || hv < 1 || wv > 8192 || hv > 8192)
    return Problem{"--size", "width and height must be whole numbers from 1 to 8192"};
  return std::pair{static_cast<int>(wv), static_cast<int>(hv)};
}

}  // namespace

int runRender(const std::vector<std::string>& argv) {
  auto args = Args::parse(
      argv, {"--light", "--camera", "--size", "--view", "-o", "--lut", "--local-light", "--obj"},
      {"--info", "--features"});
  if (!args) return fail(args.problems()[0]);
  if (args->flag("--info") && args->positionals().empty()) {
    auto r = renderer::Renderer::create();
    if (!r) return fail(r.problems()[0]);
    const renderer::GlInfo& info = r.value()->info();
    std::cout << "GL_VENDOR: " << info.vendor << "\nGL_RENDERER: " << info.renderer
              << "\nGL_VERSION: " << info.version << "\nEGL platform: " << info.platform
              << (info.software ? " (software)" : "") << "\n";
    return 0;
  }
  if (args->positionals().size() != 1) return fail({"DOC.json", "one document is required"});
  const bool featuresOnly = args->flag("--features");
  const auto out = args->value("-o");
  std::optional<renderer::ImageFileType> type;
  if (!featuresOnly) {
    if (!out) return fail({"-o", "is required (out.png, out.webp, out.jpg or out.exr)"});
    type = renderer::imageFileTypeFromPath(*out);
    if (!type) return fail({"-o", "must end in .png, .webp, .jpg or .exr"});
  }

  renderer::RenderRequest request;
  if (args->has("--size")) {
    auto size = parseSize(*args->value("--size"));
    if (!size) return fail(size.problems()[0]);
    request.width = size->first;
    request.height = size->second;
  }
  if (args->has("--light")) {
    auto l = args->vec3("--light");
    if (!l) return fail(l.problems()[0]);
    if (const char* problem = directionProblem(l.value())) return fail({"--light", problem});
    request.light = l.value();
  }
  if (args->has("--local-light")) {
    auto l = args->vec3("--local-light");
    if (!l) return fail(l.problems()[0]);
    if (const char* problem = directionProblem(l.value())) return fail({"--local-light", problem});
    request.localLight = l.value();
  }
  if (const auto view = args->value("--view")) {
    if (*view == "model")
      request.view = renderer::ViewCode::Model;
    else if (*view == "plane")
      request.view = renderer::ViewCode::Plane;
    else
      return fail({"--view", "must be model or plane"});
  }
  if (args->has("--lut")) {
    auto k = args->integer("--lut", 4, 65536);
    if (!k) return fail(k.problems()[0]);
    request.curve = renderer::CurveCode::Lut;
    request.lutSize = static_cast<int>(k.value());
  }

  int code = 0;
  auto doc = loadDocumentFile(args->positionals()[0], code);
  if (!doc) return code;
  if (args->has("--camera")) {
    // yaw,pitch,distance[,fovY[,x,y,z]], as REST's camera= (the target: a panned view).
    const std::string text = *args->value("--camera");
    const std::size_t count =
        static_cast<std::size_t>(std::count(text.begin(), text.end(), ',')) + 1;
    auto c = parseNumbers(text, count);
    if (!c) return fail({"--camera", c.problems()[0].message});
    const std::vector<double>& n = c.value();
    if (n.size() != 3 && n.size() != 4 && n.size() != 7)
      return fail(
          {"--camera", "must be yaw,pitch,distance[,fovY[,x,y,z]]: 3, 4 or 7 numbers, got " +
                           std::to_string(n.size())});
    Camera camera = doc->scene.camera;
    camera.yaw = n[0];
    camera.pitch = n[1];
    camera.distance = n[2];
    if (n.size() > 3) camera.fovY = n[3];
    if (n.size() > 4) camera.target = Vec3(n[4], n[5], n[6]);
    // The document's own rule for a camera (what a set-camera op and REST's camera= obey).
    const std::vector<Problem> problems = validateOp(*doc, SetCameraOp{camera});
    if (!problems.empty()) {
      const std::string& pointer = problems[0].pointer;
      const std::string field = pointer.substr(pointer.rfind('/') + 1);
      return fail({"--camera", (field.empty() ? "" : field + " ") + problems[0].message});
    }
    request.camera = camera;
  }

  if (featuresOnly) {
    // The feature set, the program it is compiled as and that program's #defines for this view
    // (and, for the model view, its prepass); needs no GL context.
    renderer::FeatureSet f =
        renderer::featuresOf(*doc, renderer::RenderKnobs{request.view, request.curve});
    if (request.light) f.lightCount = 1;
    f = renderer::canonical(f);
    std::vector<renderer::FeatureSet> sets{f};
    if (request.view == renderer::ViewCode::Model) {
      renderer::FeatureSet pre = f;
      pre.view = renderer::ViewCode::Prepass;
      sets.push_back(renderer::canonical(pre));
    }
    for (const renderer::FeatureSet& s : sets) {
      const renderer::ShaderVariant v = renderer::variantOf(s);
      std::cout << renderer::describe(s) << "\nprogram " << renderer::cacheKey(v) << "\n"
                << renderer::shaderDefines(v) << "\n";
    }
    return 0;
  }

  // Read the mesh before starting the GL context, so a bad file fails fast.
  std::optional<renderer::Mesh> obj;
  if (const auto path = args->value("--obj")) {
    auto mesh = renderer::loadObj(*path);
    if (!mesh) return fail({"--obj", mesh.error()});
    for (const std::string& w : mesh->warnings)
      std::cerr << "glint: " << *path << ": " << w << "\n";
    obj = std::move(mesh.value());
  }

  auto renderer = renderer::Renderer::create();
  if (!renderer) return fail(renderer.problems()[0]);
  auto& r = *renderer.value();
  std::cerr << "glint: rendering on " << r.info().renderer << " (" << r.info().platform << ")\n";
  if (obj) {
    // The imported mesh replaces the document's (the document keeps naming it as before).
    if (auto ok = r.addMesh(doc->scene.mesh, obj.value()); !ok) return fail(ok.problems()[0]);
  }
  if (auto ok = r.setDocument(*doc); !ok) return fail(ok.problems()[0]);

  // EXR keeps linear values (half float channels); the others get 8-bit sRGB.
  request.srgb8 = *type != renderer::ImageFileType::Exr;
  auto frame = r.render(request);
  if (!frame) return fail(frame.problems()[0]);
  Result<std::size_t> written = Problem{"", "not written"};
  if (request.srgb8) {
    renderer::ImageRgba8 image{frame->width, frame->height, std::move(frame->rgba8)};
    written = renderer::writeImage(*out, image);
  } else {
    renderer::ImageRgbaF image{frame->width, frame->height, std::move(frame->rgbaF)};
    written = renderer::writeImage(*out, image);
  }
  if (!written) return fail({"-o", written.error()});
  std::cout << *out << ": " << request.width << "x" << request.height << ", " << written.value()
            << " bytes\n";
  return 0;
}

}  // namespace glint::cli
