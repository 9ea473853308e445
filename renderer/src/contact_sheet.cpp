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
  OIIO::ImageBuf sheet(OIIO::ImageSpec(width, height, 4, OIIO::TypeDesc::UINT8));
  const float strip[4] = {0.08f, 0.08f, 0.09f, 1.f};
  OIIO::ImageBufAlgo::fill(sheet, strip);
  const std::vector<RenderRequest> requests = contactSheetRequests(doc, spec);
  const float white[4] = {0.92f, 0.92f, 0.92f, 1.f};
  const int fontSize = std::clamp(spec.cellWidth / 16, 9, 15);
  for (int row = 0; row < spec.lights; ++row)
    for (int column = 0; column < spec.views; ++column) {
      Result<Frame> f =
          renderer.render(requests[static_cast<std::size_t>(row * spec.views + column)]);
      if (!f) return f.problems();
      const int x0 = column * spec.cellWidth, y0 = row * rowHeight;
      for (int y = 0; y < spec.cellHeight; ++y)
        sheet.set_pixels(OIIO::ROI(x0, x0 + spec.cellWidth, y0 + y, y0 + y + 1, 0, 1, 0, 4),
                         OIIO::TypeDesc::UINT8,
                         f->rgba8.data() + static_cast<std::size_t>(y) * spec.cellWidth * 4);
      if (!OIIO::ImageBufAlgo::render_text(
              sheet, x0 + 4, y0 + spec.cellHeight + kContactSheetLabelHeight - 6,
              contactSheetLabel(spec, row, column), fontSize, "DejaVuSans", white))
        return Problem{"", "cannot draw the cell labels (is fonts-dejavu-core installed?): " +
                               sheet.geterror()};
    }
  ImageRgba8 out{width, height,
                 std::vector<std::uint8_t>(static_cast<std::size_t>(width) * height * 4)};
  if (!sheet.get_pixels(OIIO::ROI(0, width, 0, height, 0, 1, 0, 4), OIIO::TypeDesc::UINT8,
                        out.pixels.data()))
    return Problem{"", "cannot read the sheet back: " + sheet.geterror()};
  return out;
}

}  // namespace glint::renderer
