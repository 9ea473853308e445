// Contact sheets: a grid of a highlight under several lights (rows) from several views (columns),
// each cell labelled with its light and view, as one image (the review REST route
// GET /api/docs/{id}/contact-sheet, docs/protocol.md). One document upload and one program serve
// every cell, as for turntables (turntable.h), and each column draws its mesh once: its cells
// share the camera, so its lights shade one G-buffer (Renderer::renderUnderLights).
#pragma once

#include <string>
#include <vector>

#include "glint/core/document.h"
#include "glint/core/result.h"
#include "glint/renderer/image.h"
#include "glint/renderer/renderer.h"

namespace glint::renderer {

struct ContactSheetSpec {
  int lights = 5;  ///< rows: row j has one light, the first light turned 360 j / lights degrees
                   ///< about the world's vertical (y) axis, of its colour
  int views = 5;   ///< columns: column i has the document's camera with its yaw + 360 i / views
  int cellWidth = 256;
  int cellHeight = 256;
};

/// Height of the label strip under each cell, in pixels.
inline constexpr int kContactSheetLabelHeight = 22;

/// The still of each cell, row by row: what GET /render with the same camera and light draws.
std::vector<RenderRequest> contactSheetRequests(const Document& doc, const ContactSheetSpec& spec);

/// The label of cell (row, column): "light 72 deg, view 144 deg", or "L 72  V 144" in cells
/// narrower than 192 pixels.
std::string contactSheetLabel(const ContactSheetSpec& spec, int row, int column);

/// The sheet: views x cellWidth wide, lights x (cellHeight + kContactSheetLabelHeight) high; cell
/// (row, column) at (column cellWidth, row (cellHeight + label)), its label in the strip below.
/// The labels are drawn by OpenImageIO with the DejaVu Sans font (Debian's fonts-dejavu-core).
Result<ImageRgba8> renderContactSheet(Renderer& renderer, const Document& doc,
                                      const ContactSheetSpec& spec);

}  // namespace glint::renderer
