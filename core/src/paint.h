// Rasterising paint ops into layers, and saving the tiles they overwrite. Internal to core;
// ops.cpp validates before calling these.
#pragma once

#include <vector>

#include "glint/core/ops.h"

namespace glint::paint {

/// Channels per texel of a layer kind: 3 (colour) or 1 (intensity).
int channels(LayerKind kind);

/// Copies of the given tiles (indices into the tile grid) of a layer.
std::vector<LayerTile> saveTiles(const Configuration& c, LayerKind kind,
                                 const std::vector<std::pair<int, int>>& tiles);
/// Every tile of a layer.
std::vector<LayerTile> saveAllTiles(const Configuration& c, LayerKind kind);
/// Writes tiles back. Tiles must be valid for the layer (checked by validateTiles).
void restoreTiles(Configuration& c, LayerKind kind, const std::vector<LayerTile>& tiles);
/// Problems with tiles for a layer of the given size (pointers relative to the tiles array).
std::vector<Problem> validateTiles(int layerSize, LayerKind kind,
                                   const std::vector<LayerTile>& tiles);

/// A per-texel coverage in [0, 1] and the tiles it touches.
struct Coverage {
  int size = 0;
  std::vector<float> values;
  std::vector<std::pair<int, int>> tiles;
};

/// Converts op points to layer space (identity for PaintSpace::Layer).
std::vector<Vec2> toLayerSpace(const Highlight& h, const Configuration& c, PaintSpace space,
                               const std::vector<Vec2>& points);

Coverage brushCoverage(const Highlight& h, const Configuration& c, const BrushStrokeOp& op);
void applyBrush(Configuration& c, const BrushStrokeOp& op, const Coverage& coverage);
void applyGradient(const Highlight& h, Configuration& c, const GradientOp& op);
void applyFilter(Configuration& c, const FilterOp& op);
void applySetLayer(Configuration& c, int layerSize, const SetLayerOp& op);

}  // namespace glint::paint
