#include "glint/renderer/contact_sheet.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include "glint/core/types.h"

namespace glint::renderer {

namespace {

int degreesOf(int index, int count) {
  return static_cast<int>(std::lround(360.0 * index / count)) % 360;
}

}  // namespace

std::vector<RenderRequest> contactSheetRequests(const Document& doc, const ContactSheetSpec& spec) {
  std::vector<RenderRequest> out;
  const Vec3 light0 = doc.scene.lights.empty() ? Vec3(0, 0, 1) : doc.scene.lights[0].direction;
  for (int row = 0; row < spec.lights; ++row) {
    const double a = 2 * kPi * row / spec.lights, c = std::cos(a), s = std::sin(a);
    const Vec3 light(c * light0.x + s * light0.z, light0.y, -s * light0.x + c * light0.z);
    for (int column = 0; column < spec.views; ++column) {
      RenderRequest r;
      r.width = spec.cellWidth;
      r.height = spec.cellHeight;
      Camera camera = doc.scene.camera;
      camera.yaw = std::fmod(camera.yaw + 360.0 * column / spec.views, 360.0);
      r.camera = camera;
      r.light = light;
      out.push_back(r);
    }
  }
  return out;
}

std::string contactSheetLabel(const ContactSheetSpec& spec, int row, int column) {
  const std::string light = std::to_string(degreesOf(row, spec.lights));
  const std::string view = std::to_string(degreesOf(column, spec.views));
  // Narrow cells get the short form, so that a label never runs into its neighbour's.
  if (spec.cellWidth < 192) return "L " + light + "  V " + view;
  return "light " + light + " deg, view " + view + " deg";
}

Result<ImageRgba8> renderContactSheet(Renderer& renderer, const Document& doc,
                                      const ContactSheetSpec& spec) {
  if (Result<bool> set = renderer.setDocument(doc); !set) return set.problems();
  const int rowHeight = spec.cellHeight + kContactSheetLabelHeight;
  const int width = spec.views * spec.cellWidth, height = spec.lights * rowHeight;
  const std::size_t rowBytes = static_cast<std::size_t>(width) * 4;
  ImageRgba8 out{width, height, std::vector<std::uint8_t>(rowBytes * height)};
  // The label strips' dark grey; the cells cover the rest, a row of texels at a time. The sheet
  // is plain memory that OpenImageIO only wraps to draw the labels' text into.
  const std::uint8_t strip[4] = {20, 20, 23, 255};
  for (int row = 0; row < spec.lights; ++row)
    for (int y = row * rowHeight + spec.cellHeight; y < (row + 1) * rowHeight; ++y)
      for (int x = 0; x < width; ++x)
        std::memcpy(&out.pixels[static_cast<std::size_t>(y) * rowBytes + x * 4], strip, 4);
  OIIO::ImageBuf labels(OIIO::ImageSpec(width, height, 4, OIIO::TypeDesc::UINT8),
                        out.pixels.data());
  const std::vector<RenderRequest> requests = contactSheetRequests(doc, spec);
  const float white[4] = {0.92f, 0.92f, 0.92f, 1.f};
  const int fontSize = std::clamp(spec.cellWidth / 16, 9, 15);
  // A column shares its camera: its mesh is drawn once and each row's light shades it.
  std::vector<Vec3> rowLights;
  for (int row = 0; row < spec.lights; ++row)
    rowLights.push_back(*requests[static_cast<std::size_t>(row * spec.views)].light);
  const std::size_t cellRowBytes = static_cast<std::size_t>(spec.cellWidth) * 4;
  for (int column = 0; column < spec.views; ++column) {
    Result<std::vector<Frame>> cells =
        renderer.renderUnderLights(requests[static_cast<std::size_t>(column)], rowLights);
    if (!cells) return cells.problems();
    for (int row = 0; row < spec.lights; ++row) {
      const Frame& f = cells.value()[static_cast<std::size_t>(row)];
      const int x0 = column * spec.cellWidth, y0 = row * rowHeight;
      for (int y = 0; y < spec.cellHeight; ++y)
        std::memcpy(&out.pixels[static_cast<std::size_t>(y0 + y) * rowBytes + x0 * 4],
                    f.rgba8.data() + static_cast<std::size_t>(y) * cellRowBytes, cellRowBytes);
      if (!OIIO::ImageBufAlgo::render_text(
              labels, x0 + 4, y0 + spec.cellHeight + kContactSheetLabelHeight - 6,
              contactSheetLabel(spec, row, column), fontSize, "DejaVuSans", white))
        return Problem{"", "cannot draw the cell labels (is fonts-dejavu-core installed?): " +
                               labels.geterror()};
    }
  }
  return out;
}

}  // namespace glint::renderer
