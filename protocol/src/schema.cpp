#include "schema.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "glint/protocol/base64.h"

namespace glint::protocol::detail {

// ---- float data -----------------------------------------------------------------------------

bool read(const Value& v, std::vector<float>& out, const FloatShape& shape) {
  if (!v.json().is_string()) {
    v.fail("must be a string (base64 of little-endian float32 values)");
    return false;
  }
  Result<std::vector<float>> values = decodeFloats(v.json().get_ref<const std::string&>());
  if (!values) {
    v.fail(values.problems().front().message);
    return false;
  }
  const std::vector<float>& decoded = values.value();
  const std::size_t count = decoded.size();
  const std::size_t channels = shape.channels;
  if (shape.texels) {
    if (count != *shape.texels * channels) {
      v.fail("must hold " + std::to_string(*shape.texels * channels) + " float32 values (" +
             std::to_string(*shape.texels) + " texels x " + std::to_string(channels) + "), not " +
             std::to_string(count));
      return false;
    }
  } else if (count % channels != 0) {
    v.fail("must hold whole texels of " + std::to_string(channels) + " float32 values, not " +
           std::to_string(count) + " values");
    return false;
  } else if (count == 0 || count / channels > shape.maxTexels) {
    v.fail("must hold between 1 and " + std::to_string(shape.maxTexels) + " texels, not " +
           std::to_string(count / channels));
    return false;
  }
  for (std::size_t i = 0; i < count; ++i) {
    if (!std::isfinite(decoded[i])) {
      // One problem per blob: a corrupt blob is usually corrupt throughout.
      v.fail("value " + std::to_string(i) + " (texel " + std::to_string(i / channels) +
             ") is not a finite number");
      return false;
    }
  }
  out = std::move(values.value());
  return true;
}

nlohmann::json encode(const std::vector<float>& values, const FloatShape&) {
  return encodeFloats(values);
}

// ---- layers ---------------------------------------------------------------------------------

namespace {

constexpr std::size_t texelChannels(float) {
  return 1;
}
constexpr std::size_t texelChannels(const ColorTexel&) {
  return 3;
}

std::vector<float> flatten(const IntensityLayer& layer) {
  const auto texels = layer.texels();
  return {texels.begin(), texels.end()};
}

std::vector<float> flatten(const ColorLayer& layer) {
  std::vector<float> out;
  out.reserve(layer.size() * 3);
  for (const ColorTexel& t : layer.texels()) {
    out.push_back(t.r);
    out.push_back(t.g);
    out.push_back(t.b);
  }
  return out;
}

void unflatten(const std::vector<float>& values, IntensityLayer& layer) {
  std::copy(values.begin(), values.end(), layer.texels().begin());
}

void unflatten(const std::vector<float>& values, ColorLayer& layer) {
  const auto texels = layer.texels();
  for (std::size_t i = 0; i < texels.size(); ++i)
    texels[i] = ColorTexel(values[3 * i], values[3 * i + 1], values[3 * i + 2]);
}

/// Reads width or height: stated (and, in a document, equal to the layerSize) or implied.
bool readSide(ObjectReader& o, std::string_view key, int& side, const LayerShape& shape) {
  if (!shape.impliedSide) return o.required(key, side, kLayerSide);
  side = *shape.impliedSide;
  const std::optional<Value> member = o.optionalMember(key);
  if (!member) return true;
  if (!read(*member, side, kLayerSide)) return false;
  if (shape.compareSide && side != *shape.impliedSide) {
    member->fail("must equal highlight.layerSize (" + std::to_string(*shape.impliedSide) + ")");
    return false;
  }
  return true;
}

template <typename Texel>
bool readLayer(const Value& v, Layer<Texel>& out, const LayerShape& shape) {
  const std::size_t before = v.problems().count();
  {
    ObjectReader o(v);
    if (!o.isObject()) return false;
    int width = 0;
    int height = 0;
    // Both sides are read (no short circuit) so that both are judged.
    const bool widthOk = readSide(o, "width", width, shape);
    const bool heightOk = readSide(o, "height", height, shape);
    const bool sizeOk = widthOk && heightOk && shape.compareSide;
    const bool hasFill = v.json().contains("fill");
    const bool hasData = v.json().contains("data");
    if (hasFill && hasData) {
      v.fail("must hold either \"fill\" or \"data\", not both");
      o.skipRest();
    } else if (hasFill) {
      Texel fill{};
      if (o.required("fill", fill) && sizeOk) out = Layer<Texel>(width, height, fill);
      if (const std::optional<Value> encoding = o.optionalMember("encoding"))
        encoding->fail("is only allowed with \"data\"");
    } else if (hasData) {
      std::vector<float> values;
      constexpr std::size_t kChannels = texelChannels(Texel{});
      describeFloatData(
          o, values,
          sizeOk ? FloatShape::exactly(kChannels, static_cast<std::size_t>(width) * height)
                 : FloatShape::upTo(kChannels,
                                    static_cast<std::size_t>(kMaxLayerSize) * kMaxLayerSize));
      if (sizeOk && v.problems().count() == before) {
        out = Layer<Texel>(width, height, Texel{});
        unflatten(values, out);
      }
    } else {
      v.fail("must hold \"fill\" (a uniform layer) or \"data\"");
      o.skipRest();
    }
    // The vector description, beside the texels: judged as a value (its fields named), then
    // kept only when the texels are exactly its rasterisation (layer_description.h).
    if (const std::optional<Value> member = o.optionalMember("description")) {
      LayerDescription<Texel> description;
      const std::size_t at = v.problems().count();
      if (read(*member, description) && v.problems().count() == at) {
        for (const Problem& p : validateDescription(description))
          v.problems().add(member->pointer() + p.pointer, p.message);
        if (v.problems().count() == before && !out.empty()) describeIfExact(out, description);
      }
    }
  }
  return v.problems().count() == before;
}

template <typename Texel>
nlohmann::json encodeLayer(const Layer<Texel>& layer, const LayerShape& shape) {
  nlohmann::json out = nlohmann::json::object();
  const bool sizeImplied = shape.impliedSide && layer.width() == *shape.impliedSide &&
                           layer.height() == *shape.impliedSide;
  if (!layer.empty() && layer.isUniform()) {
    out["fill"] = encode(layer.texels().front());
    if (!sizeImplied) {
      out["width"] = layer.width();
      out["height"] = layer.height();
    }
  } else {
    // Data layers always state their size: the blob alone does not tell width from height.
    out["width"] = layer.width();
    out["height"] = layer.height();
    out["encoding"] = encode(BlobEncoding::F32LeBase64);
    out["data"] = encodeFloats(flatten(layer));
  }
  if (const LayerDescription<Texel>* d = layer.description()) {
    out["description"] = encode(*d);
  }
  return out;
}

}  // namespace

bool read(const Value& v, ColorLayer& out, const LayerShape& shape) {
  return readLayer(v, out, shape);
}
bool read(const Value& v, IntensityLayer& out, const LayerShape& shape) {
  return readLayer(v, out, shape);
}
nlohmann::json encode(const ColorLayer& layer, const LayerShape& shape) {
  return encodeLayer(layer, shape);
}
nlohmann::json encode(const IntensityLayer& layer, const LayerShape& shape) {
  return encodeLayer(layer, shape);
}

}  // namespace glint::protocol::detail
