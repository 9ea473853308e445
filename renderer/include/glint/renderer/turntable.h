// Turntables: a highlight seen while the camera, or the light, goes once round the object (the
// review REST route GET /api/docs/{id}/turntable, docs/protocol.md). One document upload and one
// program serve every frame, which is what makes a turntable cheaper than as many stills.
#pragma once

#include <vector>

#include "glint/core/document.h"
#include "glint/core/result.h"
#include "glint/renderer/image.h"
#include "glint/renderer/renderer.h"

namespace glint::renderer {

enum class TurntableOrbit {
  Camera,  ///< frame i: the document's camera with yaw + 360 i / N degrees, its own lights
  Light,   ///< frame i: the document's camera; one light, the first light's direction turned
           ///< by 360 i / N degrees about the world's vertical (y) axis, of its colour
};

struct TurntableSpec {
  TurntableOrbit orbit = TurntableOrbit::Camera;
  int frames = 36;
  int width = 512;
  int height = 512;
};

/// The still of each frame: what GET /render with the same camera or light draws.
std::vector<RenderRequest> turntableRequests(const Document& doc, const TurntableSpec& spec);

/// Draws every frame (8-bit sRGB, row 0 on top) of a turntable of `doc` with `renderer`. A light
/// orbit draws the mesh once and shades it under each light (Renderer::renderUnderLights).
Result<std::vector<ImageRgba8>> renderTurntable(Renderer& renderer, const Document& doc,
                                                const TurntableSpec& spec);

}  // namespace glint::renderer
