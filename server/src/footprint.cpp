#include "glint/server/footprint.h"

#include <algorithm>
#include <type_traits>

namespace glint::server {

namespace {

Footprint::LayerTiles tilesOf(const RestoreTilesOp& r) {
  Footprint::LayerTiles out{r.config, r.layer, {}};
  out.tiles.reserve(r.tiles.size());
  for (const LayerTile& t : r.tiles)
    out.tiles.push_back(static_cast<std::uint32_t>(t.y) << 16 | static_cast<std::uint32_t>(t.x));
  std::sort(out.tiles.begin(), out.tiles.end());
  return out;
}

bool sortedIntersect(const std::vector<std::uint32_t>& a, const std::vector<std::uint32_t>& b) {
  auto i = a.begin();
  auto j = b.begin();
  while (i != a.end() && j != b.end()) {
    if (*i == *j) return true;
    if (*i < *j)
      ++i;
    else
      ++j;
  }
  return false;
}

bool namesAConfiguration(const Footprint& f) {
  return (f.parts & (Footprint::kCurves | Footprint::kSelection | Footprint::kConfigList)) ||
         !f.configFields.empty() || !f.layers.empty();
}

}  // namespace

bool Footprint::overlaps(const Footprint& other) const {
  if (parts & other.parts) return true;
  if ((parts & kConfigList) && namesAConfiguration(other)) return true;
  if ((other.parts & kConfigList) && namesAConfiguration(*this)) return true;
  for (const ConfigField& a : configFields)
    for (const ConfigField& b : other.configFields)
      if (a.config == b.config && (a.parts & b.parts)) return true;
  for (const LayerTiles& a : layers)
    for (const LayerTiles& b : other.layers)
      if (a.config == b.config && a.layer == b.layer && sortedIntersect(a.tiles, b.tiles))
        return true;
  return false;
}

Footprint footprintOf(const Op& op, const Op& inverse) {
  Footprint f;
  // A paint op's region is the tiles its inverse saved; a restore's region is its own tiles.
  if (const auto* restore = std::get_if<RestoreTilesOp>(&op)) {
    f.layers.push_back(tilesOf(*restore));
    return f;
  }
  if (const auto* restore = std::get_if<RestoreTilesOp>(&inverse)) {
    f.layers.push_back(tilesOf(*restore));
    return f;
  }
  std::visit(
      [&](const auto& o) {
        using T = std::decay_t<decltype(o)>;
        if constexpr (std::is_same_v<T, SketchFitOp> || std::is_same_v<T, EditControlPointOp> ||
                      std::is_same_v<T, ScaleCurveOp> || std::is_same_v<T, ResampleCurveOp> ||
                      std::is_same_v<T, SetCurvesOp>) {
          f.parts |= Footprint::kCurves;
        } else if constexpr (std::is_same_v<T, AddConfigurationOp> ||
                             std::is_same_v<T, RemoveConfigurationOp>) {
          f.parts |= Footprint::kConfigList;
        } else if constexpr (std::is_same_v<T, SelectConfigurationOp>) {
          f.parts |= Footprint::kSelection;
        } else if constexpr (std::is_same_v<T, SetKeyDirectionOp>) {
          f.configFields.push_back({o.config, Footprint::kKey});
        } else if constexpr (std::is_same_v<T, SetParameterisationOp>) {
          f.configFields.push_back({o.config, Footprint::kParameterisation});
        } else if constexpr (std::is_same_v<T, RenameConfigurationOp>) {
          f.configFields.push_back({o.config, Footprint::kName});
        } else if constexpr (std::is_same_v<T, SetDiffuseOp>) {
          f.parts |= Footprint::kDiffuse;
        } else if constexpr (std::is_same_v<T, SetLightsOp>) {
          f.parts |= Footprint::kLights;
        } else if constexpr (std::is_same_v<T, SetMeshOp>) {
          f.parts |= Footprint::kMesh;
        } else if constexpr (std::is_same_v<T, SetCameraOp>) {
          f.parts |= Footprint::kCamera;
        } else if constexpr (std::is_same_v<T, SetBackgroundOp>) {
          f.parts |= Footprint::kBackground;
        } else if constexpr (std::is_same_v<T, SetTangentRotationOp>) {
          f.parts |= Footprint::kTangentRotation;
        } else if constexpr (std::is_same_v<T, SetDocumentOp>) {
          // Everything: the configuration list overlaps whatever names a configuration (its
          // layers, keys and names included), and every other part is named.
          f.parts |= Footprint::kCurves | Footprint::kConfigList | Footprint::kSelection |
                     Footprint::kDiffuse | Footprint::kLights | Footprint::kMesh |
                     Footprint::kCamera | Footprint::kBackground | Footprint::kTangentRotation;
        } else {
          // Paint ops always have a RestoreTilesOp inverse (handled above); should a new paint op
          // not, claiming the whole configuration list keeps undo safe (it conflicts widely).
          f.parts |= Footprint::kConfigList;
        }
      },
      op);
  return f;
}

}  // namespace glint::server
