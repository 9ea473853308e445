// wireSchemas(): the JSON Schemas of the wire values, from schema.h's describe() functions
// (json_schema.h says how each C++ type becomes a schema).
#include "json_schema.h"

#include <cctype>
#include <cstddef>
#include <string>
#include <utility>
#include <variant>

#include "glint/protocol/codec.h"
#include "schema.h"

namespace glint::protocol::detail {

// The structs whose schema does not depend on where they sit are shared components, under the
// struct's own name.
#define GLINT_SCHEMA_COMPONENT(Type)                 \
  template <>                                        \
  struct SchemaName<Type> {                          \
    static constexpr std::string_view kName = #Type; \
  };
GLINT_SCHEMA_COMPONENT(ControlPoint)
GLINT_SCHEMA_COMPONENT(Highlight)
GLINT_SCHEMA_COMPONENT(DirectionalLight)
GLINT_SCHEMA_COMPONENT(Camera)
GLINT_SCHEMA_COMPONENT(Scene)
GLINT_SCHEMA_COMPONENT(PolarCurve)
GLINT_SCHEMA_COMPONENT(AngleArc)
GLINT_SCHEMA_COMPONENT(GradientStop)
GLINT_SCHEMA_COMPONENT(Gradient)
GLINT_SCHEMA_COMPONENT(ColorDescription)
GLINT_SCHEMA_COMPONENT(IntensityDescription)
GLINT_SCHEMA_COMPONENT(FitReport)
#undef GLINT_SCHEMA_COMPONENT

// ---- float data and layers (the values read() decodes by hand in schema.cpp) -----------------

nlohmann::json schema(SchemaRegistry&, const std::vector<float>&, const FloatShape& shape) {
  std::string description = "base64 (RFC 4648, with padding) of little-endian float32 values, ";
  description += std::to_string(shape.channels) + " per texel, all finite";
  if (shape.texels)
    description += ", " + std::to_string(*shape.texels) + " texels";
  else
    description += ", 1 to " + std::to_string(shape.maxTexels) + " texels";
  nlohmann::json out = {{"type", "string"}, {"format", "byte"}};
  out["description"] = std::move(description);
  return out;
}

namespace {

/// {"fill": texel} (uniform) or {"width", "height", "encoding", "data"}, either with an optional
/// "description" (the layer's vector description, kept when it rasterises to the texels), as
/// readLayer reads it:
/// inside a document the sides may be left out (they are highlight.layerSize); a layer that
/// stands alone states them.
template <typename Texel>
nlohmann::json layerSchema(SchemaRegistry& registry, const LayerShape& shape) {
  const nlohmann::json side = schema(registry, int{}, kLayerSide);
  const bool sidesRequired = !shape.impliedSide;
  // Built member by member: a temporary json inside a nested initializer list leaks in
  // nlohmann 3.11 (LeakSanitizer found it).
  nlohmann::json fillProperties = nlohmann::json::object();
  fillProperties["fill"] = schema(registry, Texel{});
  fillProperties["width"] = side;
  fillProperties["height"] = side;
  fillProperties["description"] = schema(registry, LayerDescription<Texel>{});
  nlohmann::json fill = nlohmann::json::object();
  fill["type"] = "object";
  fill["description"] = "a uniform layer: every texel is `fill`";
  fill["properties"] = std::move(fillProperties);
  fill["additionalProperties"] = false;
  fill["required"] = nlohmann::json::array({"fill"});
  constexpr std::size_t kChannels = std::is_same_v<Texel, float> ? 1 : 3;
  nlohmann::json dataProperties = nlohmann::json::object();
  dataProperties["width"] = side;
  dataProperties["height"] = side;
  dataProperties["encoding"] = schema(registry, BlobEncoding{});
  dataProperties["description"] = schema(registry, LayerDescription<Texel>{});
  dataProperties["data"] =
      schema(registry, std::vector<float>{},
             FloatShape::upTo(kChannels, static_cast<std::size_t>(kMaxLayerSize) * kMaxLayerSize));
  nlohmann::json data = nlohmann::json::object();
  data["type"] = "object";
  data["description"] = "texels row by row, row 0 at the top";
  data["properties"] = std::move(dataProperties);
  data["additionalProperties"] = false;
  data["required"] = nlohmann::json::array({"encoding", "data"});
  if (sidesRequired) {
    fill["required"] = nlohmann::json::array({"fill", "width", "height"});
    data["required"] = nlohmann::json::array({"width", "height", "encoding", "data"});
  } else {
    data["description"] =
        "texels row by row, row 0 at the top; width and height, when given, "
        "equal highlight.layerSize";
    fill["description"] =
        "a uniform layer: every texel is `fill`; width and height, when given, "
        "equal highlight.layerSize";
  }
  nlohmann::json alternatives = nlohmann::json::array();
  alternatives.push_back(std::move(fill));
  alternatives.push_back(std::move(data));
  nlohmann::json out = nlohmann::json::object();
  out["oneOf"] = std::move(alternatives);
  return out;
}

}  // namespace

nlohmann::json schema(SchemaRegistry& registry, const ColorLayer&, const LayerShape& shape) {
  return layerSchema<ColorTexel>(registry, shape);
}
nlohmann::json schema(SchemaRegistry& registry, const IntensityLayer&, const LayerShape& shape) {
  return layerSchema<float>(registry, shape);
}

namespace {

// ---- ops ------------------------------------------------------------------------------------

constexpr std::size_t kOpKinds = std::variant_size_v<Op>;

/// "sketch-fit" -> "SketchFitOp": an op kind's component name.
std::string componentName(const std::string& kind) {
  std::string out;
  bool upper = true;
  for (const char c : kind) {
    if (c == '-') {
      upper = true;
      continue;
    }
    out += upper ? static_cast<char>(std::toupper(static_cast<unsigned char>(c))) : c;
    upper = false;
  }
  return out + "Op";
}

template <std::size_t I>
void addOpKind(SchemaRegistry& registry, nlohmann::json& oneOf, nlohmann::json& mapping) {
  using Alternative = std::variant_alternative_t<I, Op>;
  const std::string kind = opKindName(Op(std::in_place_index<I>));
  const std::string name = componentName(kind);
  nlohmann::json ref = registry.ref(name, [&] {
    SchemaWriter writer(registry);
    writer.required("kind", nlohmann::json{{"type", "string"}, {"enum", {kind}}});
    const Alternative sample{};
    describe(writer, sample);
    return writer.take();
  });
  mapping[kind] = ref["$ref"];
  oneOf.push_back(std::move(ref));
}

template <std::size_t... I>
void addOpKinds(SchemaRegistry& registry, nlohmann::json& oneOf, nlohmann::json& mapping,
                std::index_sequence<I...>) {
  (addOpKind<I>(registry, oneOf, mapping), ...);
}

}  // namespace

}  // namespace glint::protocol::detail

namespace glint::protocol {

nlohmann::json wireSchemas() {
  using namespace detail;
  SchemaRegistry registry;
  registry.ref("Document", [&] {
    SchemaWriter writer(registry);
    writer.required("v", nlohmann::json{{"type", "integer"},
                                        {"enum", {kProtocolVersion}},
                                        {"description", "the protocol version"}});
    const Document sample{};
    describe(writer, sample);
    return writer.take();
  });
  nlohmann::json oneOf = nlohmann::json::array();
  nlohmann::json mapping = nlohmann::json::object();
  addOpKinds(registry, oneOf, mapping, std::make_index_sequence<kOpKinds>());
  nlohmann::json op = {{"description", "an op: its kind names which"}};
  op["oneOf"] = std::move(oneOf);
  op["discriminator"] = {{"propertyName", "kind"}, {"mapping", mapping}};
  registry.define("Op", std::move(op));
  schema(registry, PolarCurve{});
  schema(registry, FitReport{});
  nlohmann::json stroke = schema(registry, std::vector<Vec2>{}, kMaxStroke);
  stroke["description"] = "a stroke: the sketch's points on the plane, in order";
  registry.define("Stroke", std::move(stroke));
  return registry.take();
}

}  // namespace glint::protocol
