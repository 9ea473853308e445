#include "glint/renderer/turntable.h"

#include <cmath>

#include "glint/core/types.h"

namespace glint::renderer {

std::vector<RenderRequest> turntableRequests(const Document& doc, const TurntableSpec& spec) {
  std::vector<RenderRequest> out;
  const Vec3 light0 = doc.scene.lights.empty() ? Vec3(0, 0, 1) : doc.scene.lights[0].direction;
  for (int i = 0; i < spec.frames; ++i) {
    const double degrees = 360.0 * i / spec.frames;
    RenderRequest r;
    r.width = spec.width;
    r.height = spec.height;
    Camera camera = doc.scene.camera;
    if (spec.orbit == TurntableOrbit::Camera) {
      camera.yaw = std::fmod(camera.yaw + degrees, 360.0);
    } else {
      const double a = degrees * kPi / 180.0, c = std::cos(a), s = std::sin(a);
      r.light = Vec3(c * light0.x + s * light0.z, light0.y, -s * light0.x + c * light0.z);
    }
    r.camera = camera;
    out.push_back(r);
  }
  return out;
}

Result<std::vector<ImageRgba8>> renderTurntable(Renderer& renderer, const Document& doc,
                                                const TurntableSpec& spec) {
  if (Result<bool> set = renderer.setDocument(doc); !set) return set.problems();
  const std::vector<RenderRequest> requests = turntableRequests(doc, spec);
  std::vector<ImageRgba8> frames;
  if (spec.orbit == TurntableOrbit::Light && !requests.empty()) {
    // One camera: the mesh is drawn once and every light shades its surfaces.
    std::vector<Vec3> lights;
    for (const RenderRequest& r : requests) lights.push_back(*r.light);
    Result<std::vector<Frame>> drawn = renderer.renderUnderLights(requests.front(), lights);
    if (!drawn) return drawn.problems();
    for (Frame& f : drawn.value())
      frames.push_back(ImageRgba8{f.width, f.height, std::move(f.rgba8)});
    return frames;
  }
  for (const RenderRequest& r : requests) {
    Result<Frame> f = renderer.render(r);
    if (!f) return f.problems();
    frames.push_back(ImageRgba8{f->width, f->height, std::move(f->rgba8)});
  }
  return frames;
}

}  // namespace glint::renderer
