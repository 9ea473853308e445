// What leaves the server as files: a document bundle (the document plus its layers as images), a
// standalone GLSL shader with its data for other OpenGL programs (docs/export.md), and the
// reverse, an uploaded image turned into a set-layer op. GL-free.
#pragma once

#include <nlohmann/json_fwd.hpp>

#include "glint/core/document.h"
#include "glint/core/ops.h"
#include "glint/core/result.h"
#include "glint/renderer/image.h"

namespace glint::server {

/// {"document": protocol JSON, "images": {"configs/K/color.png": base64 PNG, ...}}: each
/// configuration's colour layer (sRGB PNG) and intensity layer (grey PNG), with the image's top
/// row at the layer's top (layer-space b = 1), as the studio's colour area shows them.
Result<nlohmann::json> documentBundle(const Document& doc);

/// The program of the document's model-view variant and everything it reads: both stages' GLSL,
/// the storage buffers (curve segments, LUT) and the layer texture array as base64 float32, the
/// document's uniforms with values, and the uniforms the host program must set itself.
Result<nlohmann::json> standaloneShader(const Document& doc);

/// A set-layer op from a decoded image (linear RGBA, row 0 on top): colour takes RGB, intensity
/// the Rec. 709 luminance; rows are flipped so the image's top is the layer's top.
Result<SetLayerOp> layerFromImage(const renderer::ImageRgbaF& image, int config, LayerKind layer);

}  // namespace glint::server
