// Which parts of a document an op touches: what per-user undo compares to decide whether a later
// op by someone else overwrote the region of the op being undone (docs/protocol.md, "Undo").
//
// The parts: the curves (every shape op; all configurations share the angles), one layer of one
// configuration tile by tile (kTileSize tiles, as the paint ops' inverses save them), the
// configuration list (adding or removing renumbers configurations, so it overlaps everything
// that names one), each configuration's key, parameterisation and name, the selection, and each
// scene field. Pure: no GL, no sockets.
#pragma once

#include <cstdint>
#include <vector>

#include "glint/core/ops.h"

namespace glint::server {

struct Footprint {
  enum Part : std::uint32_t {
    kCurves = 1u << 0,
    kConfigList = 1u << 1,
    kSelection = 1u << 2,
    kDiffuse = 1u << 3,
    kLights = 1u << 4,
    kMesh = 1u << 5,
    kCamera = 1u << 6,
    kBackground = 1u << 7,
    kTangentRotation = 1u << 8,
  };
  enum ConfigPart : std::uint32_t { kKey = 1u << 0, kParameterisation = 1u << 1, kName = 1u << 2 };

  struct ConfigField {
    int config = 0;
    std::uint32_t parts = 0;
  };
  struct LayerTiles {
    int config = 0;
    LayerKind layer = LayerKind::Color;
    std::vector<std::uint32_t> tiles;  ///< y << 16 | x, sorted
  };

  std::uint32_t parts = 0;
  std::vector<ConfigField> configFields;
  std::vector<LayerTiles> layers;

  /// True when the two footprints share any part.
  bool overlaps(const Footprint& other) const;
};

/// The footprint of an op that was applied with the given inverse (paint ops' inverses name the
/// tiles they saved, which are exactly the tiles the op changed).
Footprint footprintOf(const Op& op, const Op& inverse);

}  // namespace glint::server
