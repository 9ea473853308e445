// Property tests: decode(encode(x)) == x for random documents and random ops of every kind,
// through JSON values and through JSON text (so doubles and floats must print exactly); every
// encoded value is one the published schemas (wireSchemas()) accept, and a field the schema
// requires is one the decoder cannot do without.
#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <variant>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "glint/core/examples.h"
#include "glint/core/layer_description.h"
#include "glint/core/ops.h"
#include "glint/core/validate.h"
#include "glint/protocol/codec.h"
#include "json_schema_check.h"
#include "protocol_test_util.h"

namespace glint::protocol {
namespace {

using nlohmann::json;

constexpr int kIterations = 300;

const test::SchemaChecker& schemas() {
  static const test::SchemaChecker checker(wireSchemas());
  return checker;
}

::testing::AssertionResult fitsSchema(const json& value, const std::string& name) {
  const std::vector<std::string> problems = schemas().check(value, name);
  if (problems.empty()) return ::testing::AssertionSuccess();
  auto failure = ::testing::AssertionFailure();
  failure << "not a " << name << " by the published schema:";
  for (std::size_t i = 0; i < problems.size() && i < 5; ++i) failure << "\n  " << problems[i];
  return failure;
}

/// Seeded random values. "any" values are valid at the type level only (what decodeOp checks);
/// the document generator below keeps to what validateDocument accepts.
class Random {
 public:
  explicit Random(unsigned seed) : rng_(seed) {}

  bool coin(double p = 0.5) { return std::bernoulli_distribution(p)(rng_); }
  int integer(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  std::size_t count(std::size_t hi) {
    return std::uniform_int_distribution<std::size_t>(0, hi)(rng_);
  }
  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng_);
  }

  /// A finite double from a wide mix: random bit patterns (every exponent), plain decimals,
  /// integers and the awkward ones (signed zero, subnormals, extremes).
  double anyDouble() {
    switch (integer(0, 3)) {
      case 0:
        for (;;) {
          const double d =
              std::bit_cast<double>(std::uniform_int_distribution<std::uint64_t>()(rng_));
          if (std::isfinite(d)) return d;
        }
      case 1:
        return uniform(-10, 10);
      case 2:
        return integer(-1000, 1000);
      default: {
        constexpr double kSpecial[] = {0.0,
                                       -0.0,
                                       0.1,
                                       1.0 / 3.0,
                                       std::numeric_limits<double>::denorm_min(),
                                       -std::numeric_limits<double>::denorm_min(),
                                       std::numeric_limits<double>::min(),
                                       std::numeric_limits<double>::max(),
                                       std::numeric_limits<double>::lowest(),
                                       9007199254740993.0,
                                       1e-300,
                                       5e-324};
        return kSpecial[count(std::size(kSpecial) - 1)];
      }
    }
  }

  /// A finite float, likewise.
  float anyFloat() {
    switch (integer(0, 2)) {
      case 0:
        for (;;) {
          const float f = std::bit_cast<float>(static_cast<std::uint32_t>(rng_()));
          if (std::isfinite(f)) return f;
        }
      case 1:
        return static_cast<float>(uniform(0, 1));
      default: {
        constexpr float kSpecial[] = {0.0f,
                                      -0.0f,
                                      0.18f,
                                      0.1f,
                                      std::numeric_limits<float>::denorm_min(),
                                      std::numeric_limits<float>::min(),
                                      std::numeric_limits<float>::max(),
                                      std::numeric_limits<float>::lowest(),
                                      16777217.0f};
        return kSpecial[count(std::size(kSpecial) - 1)];
      }
    }
  }

  Vec2 anyVec2() { return {anyDouble(), anyDouble()}; }
  Vec3 anyVec3() { return {anyDouble(), anyDouble(), anyDouble()}; }
  glm::vec3 anyTexel() { return {anyFloat(), anyFloat(), anyFloat()}; }

  /// Valid UTF-8 of up to `maxCodePoints` code points, including characters JSON must escape
  /// and those a JSON pointer must escape.
  std::string text(std::size_t maxCodePoints) {
    std::string out;
    const std::size_t n = count(maxCodePoints);
    for (std::size_t i = 0; i < n; ++i) appendUtf8(out, codePoint());
    return out;
  }

  template <typename E>
  E pick(std::initializer_list<E> values) {
    return values.begin()[count(values.size() - 1)];
  }

  std::mt19937& engine() { return rng_; }

 private:
  char32_t codePoint() {
    switch (integer(0, 6)) {
      case 0:
        return static_cast<char32_t>(integer(0, 0x1f));  // control characters
      case 1:
        return pick<char32_t>({U'"', U'\\', U'/', U'~', U'\u007f'});
      case 2:
        return static_cast<char32_t>(integer(0x80, 0x7ff));
      case 3:
        return static_cast<char32_t>(integer(0x800, 0xd7ff));
      case 4:
        return static_cast<char32_t>(integer(0xe000, 0xffff));
      case 5:
        return static_cast<char32_t>(integer(0x10000, 0x10ffff));
      default:
        return static_cast<char32_t>(integer(0x20, 0x7e));
    }
  }

  static void appendUtf8(std::string& out, char32_t c) {
    const auto put = [&](std::uint32_t byte) { out += static_cast<char>(byte); };
    const auto u = static_cast<std::uint32_t>(c);
    if (u < 0x80) {
      put(u);
    } else if (u < 0x800) {
      put(0xc0 | (u >> 6));
      put(0x80 | (u & 0x3f));
    } else if (u < 0x10000) {
      put(0xe0 | (u >> 12));
      put(0x80 | ((u >> 6) & 0x3f));
      put(0x80 | (u & 0x3f));
    } else {
      put(0xf0 | (u >> 18));
      put(0x80 | ((u >> 12) & 0x3f));
      put(0x80 | ((u >> 6) & 0x3f));
      put(0x80 | (u & 0x3f));
    }
  }

  std::mt19937 rng_;
};

// ---- random values at the type level (ops) --------------------------------------------------

template <typename Texel>
Layer<Texel> anyLayer(Random& r, int width, int height) {
  if (r.coin()) {
    if constexpr (std::is_same_v<Texel, float>) {
      return Layer<Texel>(width, height, r.anyFloat());
    } else {
      return Layer<Texel>(width, height, r.anyTexel());
    }
  }
  Layer<Texel> layer(width, height, Texel{});
  for (Texel& t : layer.texels()) {
    if constexpr (std::is_same_v<Texel, float>) {
      t = r.anyFloat();
    } else {
      t = r.anyTexel();
    }
  }
  return layer;
}

ControlPoint anyPoint(Random& r) {
  return {r.anyDouble(), r.anyDouble(), r.anyDouble()};
}

std::vector<ControlPoint> anyPoints(Random& r, std::size_t max) {
  std::vector<ControlPoint> points(r.count(max));
  for (ControlPoint& p : points) p = anyPoint(r);
  return points;
}

std::vector<Vec2> anyStroke(Random& r) {
  std::vector<Vec2> points(r.count(40));
  for (Vec2& p : points) p = r.anyVec2();
  return points;
}

std::vector<float> anyFloats(Random& r, std::size_t n) {
  std::vector<float> values(n);
  for (float& v : values) v = r.anyFloat();
  return values;
}

Configuration anyConfiguration(Random& r) {
  Configuration c;
  c.name = r.text(10);
  c.key = r.anyVec3();
  c.points = anyPoints(r, 8);
  c.parameterisation = r.pick({Parameterisation::Polar, Parameterisation::Cartesian});
  c.color = anyLayer<ColorTexel>(r, r.integer(1, 4), r.integer(1, 4));
  c.intensity = anyLayer<float>(r, r.integer(1, 4), r.integer(1, 4));
  return c;
}

DirectionalLight anyLight(Random& r) {
  return {r.anyVec3(), r.anyVec3()};
}

int anyConfigIndex(Random& r) {
  return r.integer(0, kMaxConfigurations - 1);
}
LayerKind anyLayerKind(Random& r) {
  return r.pick({LayerKind::Color, LayerKind::Intensity});
}
PaintSpace anySpace(Random& r) {
  return r.pick({PaintSpace::Layer, PaintSpace::Plane});
}

// One overload per op kind; randomOp() below fails to compile if a kind lacks one.

void randomize(Random& r, SketchFitOp& op) {
  op.config = anyConfigIndex(r);
  op.points = anyStroke(r);
  if (r.coin()) op.arc = AngleArc{r.anyDouble(), r.anyDouble()};
  op.closed = r.coin();
}

void randomize(Random& r, EditControlPointOp& op) {
  op.config = anyConfigIndex(r);
  op.index = r.integer(0, kMaxControlPoints - 1);
  if (r.coin()) op.radius = r.anyDouble();
  if (r.coin()) op.tangentLeft = r.anyDouble();
  if (r.coin()) op.tangentRight = r.anyDouble();
}

void randomize(Random& r, ScaleCurveOp& op) {
  op.config = anyConfigIndex(r);
  op.factor = r.anyDouble();
}

void randomize(Random& r, ResampleCurveOp& op) {
  op.count = r.integer(kMinControlPoints, kMaxControlPoints);
}

void randomize(Random& r, SetCurvesOp& op) {
  op.angles.resize(r.count(10));
  for (double& a : op.angles) a = r.anyDouble();
  op.points.resize(r.count(4));
  for (auto& list : op.points) list = anyPoints(r, 6);
}

void randomize(Random& r, BrushStrokeOp& op) {
  op.config = anyConfigIndex(r);
  op.layer = anyLayerKind(r);
  op.space = anySpace(r);
  op.points = anyStroke(r);
  op.radius = r.anyDouble();
  op.hardness = r.anyDouble();
  op.opacity = r.anyDouble();
  op.color = r.anyVec3();
  op.value = r.anyDouble();
  op.eraser = r.coin();
}

void randomize(Random& r, GradientOp& op) {
  op.config = anyConfigIndex(r);
  op.layer = anyLayerKind(r);
  op.space = anySpace(r);
  op.kind = r.pick({GradientKind::Linear, GradientKind::Radial, GradientKind::Angular});
  op.start = r.anyVec2();
  op.end = r.anyVec2();
  op.stops.resize(r.count(kMaxGradientStops));
  for (GradientStop& s : op.stops) s = {r.anyDouble(), r.anyVec3()};
  op.opacity = r.anyDouble();
}

void randomize(Random& r, FilterOp& op) {
  op.config = anyConfigIndex(r);
  op.kind = r.pick({FilterKind::Gain, FilterKind::Gamma, FilterKind::Blur});
  op.amount = r.anyDouble();
}

void randomize(Random& r, SetLayerOp& op) {
  op.config = anyConfigIndex(r);
  op.layer = anyLayerKind(r);
  op.width = r.coin(0.1) ? kMaxImageSide : r.integer(1, 9);
  op.height = op.width == kMaxImageSide ? 1 : r.integer(1, 9);
  op.pixels = anyFloats(
      r, static_cast<std::size_t>(op.width) * op.height * (op.layer == LayerKind::Color ? 3 : 1));
}

void randomize(Random& r, RestoreTilesOp& op) {
  op.config = anyConfigIndex(r);
  op.layer = anyLayerKind(r);
  op.tiles.resize(r.count(5));
  const std::size_t channels = op.layer == LayerKind::Color ? 3 : 1;
  for (LayerTile& t : op.tiles) {
    t.x = r.integer(0, 63);
    t.y = r.integer(0, 63);
    const std::size_t texels = r.coin(0.2) ? kTileSize * kTileSize : 1 + r.count(20);
    t.texels = anyFloats(r, texels * channels);
  }
}

void randomize(Random& r, AddConfigurationOp& op) {
  op.index = r.integer(-1, kMaxConfigurations - 1);
  op.key = r.anyVec3();
  op.name = r.text(12);
  if (r.coin()) op.source = anyConfiguration(r);
  if (r.coin()) op.select = anyConfigIndex(r);
}

void randomize(Random& r, RemoveConfigurationOp& op) {
  op.index = anyConfigIndex(r);
}
void randomize(Random& r, SelectConfigurationOp& op) {
  op.index = anyConfigIndex(r);
}

void randomize(Random& r, SetKeyDirectionOp& op) {
  op.config = anyConfigIndex(r);
  op.key = r.anyVec3();
}

void randomize(Random& r, SetParameterisationOp& op) {
  op.config = anyConfigIndex(r);
  op.parameterisation = r.pick({Parameterisation::Polar, Parameterisation::Cartesian});
}

void randomize(Random& r, RenameConfigurationOp& op) {
  op.config = anyConfigIndex(r);
  op.name = r.text(20);
}

void randomize(Random& r, SetDiffuseOp& op) {
  op.color = r.anyVec3();
}

void randomize(Random& r, SetLightsOp& op) {
  op.lights.resize(r.count(kMaxLights));
  for (DirectionalLight& l : op.lights) l = anyLight(r);
}

void randomize(Random& r, SetMeshOp& op) {
  op.mesh = r.text(16);
}

void randomize(Random& r, SetCameraOp& op) {
  op.camera = {r.anyDouble(), r.anyDouble(), r.anyDouble(), r.anyDouble()};
}

void randomize(Random& r, SetBackgroundOp& op) {
  op.color = r.anyVec3();
}

void randomize(Random& r, SetTangentRotationOp& op) {
  op.degrees = r.anyDouble();
}

Document validDocument(Random& r);

// Its highlight must be a document's (layers at its layerSize) for the decoder to read it back.
void randomize(Random& r, SetDocumentOp& op) {
  Document d = validDocument(r);
  op = SetDocumentOp{std::move(d.description), std::move(d.scene), std::move(d.highlight)};
}

template <std::size_t... I>
Op defaultOp(std::size_t kind, std::index_sequence<I...>) {
  static const Op kDefaults[] = {Op(std::in_place_index<I>)...};
  return kDefaults[kind];
}

Op randomOp(Random& r, std::size_t kind) {
  Op op = defaultOp(kind, std::make_index_sequence<std::variant_size_v<Op>>());
  std::visit([&](auto& alternative) { randomize(r, alternative); }, op);
  return op;
}

std::string excerpt(const json& j) {
  std::string text = j.dump();
  return text.size() > 400 ? text.substr(0, 400) + "..." : text;
}

TEST(RoundTrip, EveryOpKindThroughJsonAndText) {
  Random r(20240611);
  for (std::size_t kind = 0; kind < std::variant_size_v<Op>; ++kind) {
    for (int i = 0; i < kIterations; ++i) {
      const Op op = randomOp(r, kind);
      const json encoded = encodeOp(op);
      ASSERT_EQ(encoded.at("kind"), opKindName(op));
      ASSERT_TRUE(fitsSchema(encoded, "Op")) << opKindName(op) << " #" << i;

      Result<Op> decoded = decodeOp(encoded);
      ASSERT_TRUE(decoded.ok()) << opKindName(op) << " #" << i << test::show(decoded.problems())
                                << "\n"
                                << excerpt(encoded);
      ASSERT_TRUE(decoded.value() == op) << opKindName(op) << " #" << i << "\n" << excerpt(encoded);

      Result<json> reparsed = parseJson(encoded.dump());
      ASSERT_TRUE(reparsed.ok()) << reparsed.error();
      Result<Op> fromText = decodeOp(reparsed.value());
      ASSERT_TRUE(fromText.ok()) << opKindName(op) << " #" << i << test::show(fromText.problems());
      ASSERT_TRUE(fromText.value() == op) << opKindName(op) << " #" << i << " via text\n"
                                          << excerpt(encoded);
      // The encoding is canonical: re-encoding gives the same JSON.
      ASSERT_EQ(encodeOp(fromText.value()), encoded);
    }
  }
}

TEST(RoundTrip, DoublesPrintExactly) {
  // Separately from the ops: random bit patterns (every exponent) through dump and parseJson.
  std::mt19937_64 rng(5);
  for (int i = 0; i < 200'000; ++i) {
    const double d = std::bit_cast<double>(static_cast<std::uint64_t>(rng()));
    if (!std::isfinite(d)) continue;
    const double back = parseJson(json(d).dump()).value().get<double>();
    ASSERT_EQ(std::bit_cast<std::uint64_t>(back), std::bit_cast<std::uint64_t>(d)) << d;
  }
}

// ---- random valid documents -----------------------------------------------------------------

Rgb validColor(Random& r) {
  if (r.coin(0.1)) return {0, 1e4, r.uniform(0, 1e4)};
  return {r.uniform(0, 2), r.uniform(0, 2), r.uniform(0, 2)};
}

float validTexel(Random& r) {
  return r.coin(0.05) ? r.pick({0.0f, 1e4f}) : static_cast<float>(r.uniform(0, 2));
}

template <typename Texel>
Layer<Texel> validLayer(Random& r, int size) {
  const auto texel = [&] {
    if constexpr (std::is_same_v<Texel, float>) {
      return validTexel(r);
    } else {
      return ColorTexel(validTexel(r), validTexel(r), validTexel(r));
    }
  };
  if (r.coin()) return Layer<Texel>(size, size, texel());
  Layer<Texel> layer(size, size, Texel{});
  for (Texel& t : layer.texels()) t = texel();
  return layer;
}

std::vector<double> validAngles(Random& r) {
  const int n = r.integer(kMinControlPoints, 40);
  if (r.coin()) return uniformAngles(n);
  for (;;) {
    std::vector<double> angles(static_cast<std::size_t>(n));
    for (double& a : angles) a = r.uniform(0, kTwoPi);
    std::sort(angles.begin(), angles.end());
    bool spaced = true;
    for (std::size_t i = 1; i < angles.size(); ++i)
      spaced = spaced && angles[i] > angles[i - 1] + 1e-6;
    if (spaced) return angles;
  }
}

Vec3 validKey(Random& r, const std::vector<Configuration>& others) {
  std::normal_distribution<double> normal(0, 1);
  for (;;) {
    Vec3 k(normal(r.engine()), normal(r.engine()), std::abs(normal(r.engine())));
    if (glm::length(k) < 1e-3) continue;
    if (r.coin()) k = glm::normalize(k);  // keys need not be unit length
    bool distinct = true;
    for (const Configuration& c : others)
      distinct = distinct && glm::dot(glm::normalize(k), glm::normalize(c.key)) < 1 - 1e-6;
    if (distinct) return k;
  }
}

std::string validMesh(Random& r) {
  static constexpr std::string_view kChars =
      "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_.";
  std::string mesh(1 + r.count(20), 'x');
  for (char& c : mesh) c = kChars[r.count(kChars.size() - 1)];
  return mesh;
}

Document validDocument(Random& r) {
  Document d;
  d.name = r.text(20);
  d.description = r.coin() ? "" : r.text(200);
  d.scene.diffuse = validColor(r);
  d.scene.background = validColor(r);
  d.scene.tangentRotation = r.coin() ? 0.0 : r.uniform(-360, 360);
  d.scene.lights.resize(1 + r.count(kMaxLights - 1));
  std::normal_distribution<double> normal(0, 1);
  for (DirectionalLight& l : d.scene.lights)
    l = {Vec3(normal(r.engine()), normal(r.engine()), normal(r.engine()) + 1e-3), validColor(r)};
  d.scene.mesh = validMesh(r);
  d.scene.camera = {r.uniform(-1e6, 1e6), r.uniform(-90, 90), r.uniform(0.1, 1000),
                    r.uniform(1, 170)};
  Highlight& h = d.highlight;
  h.angles = validAngles(r);
  h.layerSize = r.integer(1, 6);
  h.configs.resize(1 + r.count(4));
  for (std::size_t k = 0; k < h.configs.size(); ++k) {
    Configuration& c = h.configs[k];
    c.name = r.text(8);
    c.key = validKey(r, std::vector<Configuration>(h.configs.begin(), h.configs.begin() + k));
    c.points.resize(h.angles.size());
    for (ControlPoint& p : c.points)
      p = {r.uniform(kMinCurveRadius, kMaxCurveRadius),
           r.uniform(-kMaxCurveTangent, kMaxCurveTangent),
           r.coin() ? 0.0 : r.uniform(-kMaxCurveTangent, kMaxCurveTangent)};
    c.parameterisation = r.pick({Parameterisation::Polar, Parameterisation::Cartesian});
    c.color = validLayer<ColorTexel>(r, h.layerSize);
    c.intensity = validLayer<float>(r, h.layerSize);
  }
  h.selected = r.integer(0, static_cast<int>(h.configs.size()) - 1);
  d.version = std::uniform_int_distribution<std::uint64_t>(0, (1ULL << 53) - 1)(r.engine());
  return d;
}

void expectRoundTrip(const Document& doc, const std::string& what) {
  ASSERT_TRUE(validateDocument(doc).empty()) << what << test::show(validateDocument(doc));
  const json encoded = encodeDocument(doc);
  ASSERT_TRUE(fitsSchema(encoded, "Document")) << what;
  Result<Document> decoded = decodeDocument(encoded);
  ASSERT_TRUE(decoded.ok()) << what << test::show(decoded.problems()) << "\n" << excerpt(encoded);
  ASSERT_TRUE(decoded.value() == doc) << what;

  Result<json> reparsed = parseJson(encoded.dump(2));
  ASSERT_TRUE(reparsed.ok()) << reparsed.error();
  Result<Document> fromText = decodeDocument(reparsed.value());
  ASSERT_TRUE(fromText.ok()) << what << test::show(fromText.problems());
  ASSERT_TRUE(fromText.value() == doc) << what << " via text";
  ASSERT_EQ(encodeDocument(fromText.value()), encoded) << what;
}

TEST(RoundTrip, RandomValidDocuments) {
  Random r(99);
  for (int i = 0; i < kIterations; ++i)
    expectRoundTrip(validDocument(r), "document #" + std::to_string(i));
}

TEST(RoundTrip, DefaultDocument) {
  expectRoundTrip(makeDefaultDocument(), "makeDefaultDocument()");
}

TEST(RoundTrip, Curves) {
  Random r(3);
  for (int i = 0; i < kIterations; ++i) {
    PolarCurve curve;
    curve.angles.resize(r.count(12));
    for (double& a : curve.angles) a = r.anyDouble();
    curve.points = anyPoints(r, 12);
    ASSERT_TRUE(fitsSchema(encodeCurve(curve), "PolarCurve"));
    Result<PolarCurve> back = decodeCurve(parseJson(encodeCurve(curve).dump()).value());
    ASSERT_TRUE(back.ok()) << back.error();
    ASSERT_TRUE(back.value() == curve);
  }
}

TEST(RoundTrip, Strokes) {
  Random r(4);
  for (int i = 0; i < kIterations; ++i) {
    const std::vector<Vec2> stroke = anyStroke(r);
    json j = json::array();
    for (const Vec2& p : stroke) j.push_back({p.x, p.y});
    ASSERT_TRUE(fitsSchema(j, "Stroke"));
    Result<std::vector<Vec2>> back = decodeStroke(parseJson(j.dump()).value());
    ASSERT_TRUE(back.ok()) << back.error();
    ASSERT_TRUE(back.value() == stroke);
  }
}

// ---- the schemas against the decoder ----------------------------------------------------------

/// Each member of `object` (at `pointer` in `root`) taken out in turn, and a member no schema
/// lists put in: the published schema and the decoder must agree. Without a member the decoder
/// accepts the value, the schema accepts it too; without one the decoder says "is required", the
/// schema refuses it. (The decoder may refuse for another reason: a layer's size no longer
/// matches a layerSize taken away, which a schema cannot see; that is no claim either way.)
template <typename Decode>
void expectSchemaAgreesOnMembers(const json& root, const json::json_pointer& pointer,
                                 const std::string& component, Decode decode,
                                 const std::string& what) {
  const json& object = root.at(pointer);
  for (const auto& [key, member] : object.items()) {
    json without = root;
    without.at(pointer).erase(key);
    const std::string removed = pointer.to_string() + "/" + key;
    const bool schemaAccepts = schemas().check(without, component).empty();
    const std::vector<Problem> problems = decode(without);
    const bool decoderRequires = std::any_of(
        problems.begin(), problems.end(),
        [&](const Problem& p) { return p.pointer == removed && p.message == "is required"; });
    if (problems.empty()) {
      EXPECT_TRUE(schemaAccepts) << what << ": the decoder does without " << removed
                                 << " but the schema requires it";
    }
    if (decoderRequires) {
      EXPECT_FALSE(schemaAccepts) << what << ": the decoder requires " << removed
                                  << " but the schema does without it";
    }
  }
  json extra = root;
  extra.at(pointer)["notAField"] = 1;
  EXPECT_FALSE(schemas().check(extra, component).empty()) << what << ": an unknown member";
  EXPECT_FALSE(decode(extra).empty()) << what << ": an unknown member";
}

TEST(WireSchemas, EveryOpKindIsOneOfOpAndItsFieldsAreTheDecoders) {
  Random r(77);
  const json all = wireSchemas();
  ASSERT_EQ(all.at("Op").at("oneOf").size(), std::variant_size_v<Op>);
  auto decodes = [](const json& j) { return test::problemsOf(decodeOp(j)); };
  for (std::size_t kind = 0; kind < std::variant_size_v<Op>; ++kind) {
    for (int i = 0; i < 8; ++i) {
      const json encoded = encodeOp(randomOp(r, kind));
      const std::string what = encoded.at("kind").get<std::string>() + " #" + std::to_string(i);
      expectSchemaAgreesOnMembers(encoded, json::json_pointer(""), "Op", decodes, what);
      json unknownKind = encoded;
      unknownKind["kind"] = "no-such-op";
      EXPECT_FALSE(schemas().check(unknownKind, "Op").empty()) << what;
      EXPECT_FALSE(decodes(unknownKind).empty()) << what;
    }
  }
}

TEST(WireSchemas, TheDocumentsFieldsAreTheDecoders) {
  Random r(78);
  auto decodes = [](const json& j) { return test::problemsOf(decodeDocument(j)); };
  for (int i = 0; i < 8; ++i) {
    const json encoded = encodeDocument(validDocument(r));
    const std::string what = "document #" + std::to_string(i);
    for (const char* at : {"", "/scene", "/scene/camera", "/highlight", "/highlight/configs/0",
                           "/highlight/configs/0/points/0", "/highlight/configs/0/color",
                           "/highlight/configs/0/intensity"})
      if (encoded.contains(json::json_pointer(at)))
        expectSchemaAgreesOnMembers(encoded, json::json_pointer(at), "Document", decodes,
                                    what + " at " + at);
  }
}

TEST(WireSchemas, AFitReportIsOneTheSchemaDescribes) {
  FitReport report;
  report.rms = 0.01;
  report.droppedPoints = {3, 9};
  report.dropped = 2;
  report.notes = {"dropped 2 stray points far from their neighbours (points 3, 9)"};
  EXPECT_TRUE(fitsSchema(encodeFitReport(report), "FitReport"));
  json missing = encodeFitReport(report);
  missing.erase("rms");
  EXPECT_FALSE(schemas().check(missing, "FitReport").empty());
}

// ---- layers' vector descriptions (layer_description.h) ---------------------------------------

Document exampleDocument(const char* id) {
  return buildRecipe(*exampleRecipe(id)).value();
}

TEST(LayerDescriptionWire, ADescribedLayerRoundTripsWithItsDescription) {
  for (const char* id : {"fig8-dispersion", "fig10-colours", "fig7-trefoil", "default"}) {
    SCOPED_TRACE(id);
    const Document doc = exampleDocument(id);
    const json encoded = encodeDocument(doc);
    ASSERT_TRUE(fitsSchema(encoded, "Document"));
    // The texels stay on the wire; the description sits beside them.
    const json& colour = encoded.at("/highlight/configs/0/color"_json_pointer);
    if (doc.highlight.configs[0].color.description()) {
      ASSERT_TRUE(colour.contains("description"));
      EXPECT_TRUE(colour.contains("data") || colour.contains("fill"));
    }
    // Through JSON text, as the stores keep it: the same document, descriptions included.
    Result<Document> back = decodeDocument(parseJson(encoded.dump()).value());
    ASSERT_TRUE(back.ok()) << back.error();
    EXPECT_TRUE(back.value() == doc);
    for (std::size_t k = 0; k < doc.highlight.configs.size(); ++k) {
      EXPECT_EQ(back->highlight.configs[k].color.description() != nullptr,
                doc.highlight.configs[k].color.description() != nullptr);
      EXPECT_EQ(back->highlight.configs[k].intensity.description() != nullptr,
                doc.highlight.configs[k].intensity.description() != nullptr);
    }
  }
  // fig8: every layer is described on the wire.
  const json fig8 = encodeDocument(exampleDocument("fig8-dispersion"));
  for (const json& c : fig8.at("highlight").at("configs")) {
    EXPECT_EQ(c.at("color").at("description").at("gradients").size(), 1u);
    EXPECT_EQ(c.at("intensity").at("description").at("gradients").size(), 1u);
  }
}

TEST(LayerDescriptionWire, TheTexelsAreAuthoritative) {
  const Document doc = exampleDocument("fig8-dispersion");
  json encoded = encodeDocument(doc);
  // An old document (no description): the same texels, texels only.
  json old = encoded;
  for (json& c : old.at("highlight").at("configs")) {
    c.at("color").erase("description");
    c.at("intensity").erase("description");
  }
  Result<Document> plain = decodeDocument(old);
  ASSERT_TRUE(plain.ok()) << plain.error();
  for (std::size_t k = 0; k < doc.highlight.configs.size(); ++k) {
    EXPECT_EQ(plain->highlight.configs[k].color.description(), nullptr);
    const auto& a = plain->highlight.configs[k].color.texels();
    const auto& b = doc.highlight.configs[k].color.texels();
    EXPECT_TRUE(std::equal(a.begin(), a.end(), b.begin(), b.end()));
  }
  // A description that is not the texels' rasterisation is dropped, the texels kept.
  json other = encoded;
  other["/highlight/configs/1/color/description/gradients/0/stops/0/color"_json_pointer] =
      json::array({0.5, 0.5, 0.5});
  Result<Document> dropped = decodeDocument(other);
  ASSERT_TRUE(dropped.ok()) << dropped.error();
  EXPECT_EQ(dropped->highlight.configs[1].color.description(), nullptr);
  EXPECT_NE(dropped->highlight.configs[1].intensity.description(), nullptr);
  // A bad one is refused, naming the field.
  json bad = encoded;
  bad["/highlight/configs/1/color/description/gradients/0/end"_json_pointer] =
      bad["/highlight/configs/1/color/description/gradients/0/start"_json_pointer];
  EXPECT_TRUE(
      test::hasProblem(test::problemsOf(decodeDocument(bad)),
                       {"/highlight/configs/1/color/description/gradients/0/end",
                        "must differ from start (the gradient needs a direction and a length)"}));
  json tooMany = encoded;
  json& gradients = tooMany["/highlight/configs/0/intensity/description/gradients"_json_pointer];
  while (gradients.size() <= kMaxDescribedGradients) gradients.push_back(gradients[0]);
  const std::vector<Problem> problems = test::problemsOf(decodeDocument(tooMany));
  ASSERT_FALSE(problems.empty());
  EXPECT_EQ(problems[0].pointer, "/highlight/configs/0/intensity/description/gradients");
  EXPECT_FALSE(schemas().check(tooMany, "Document").empty());
}

TEST(LayerDescriptionWire, RestoreTilesCarriesTheDescriptionBothWays) {
  // A gradient's effect and inverse, through the wire, restore the description.
  const Document before = exampleDocument("fig8-dispersion");
  Document after = before;
  GradientOp g;
  g.config = 2;
  g.layer = LayerKind::Intensity;
  g.kind = GradientKind::Angular;
  g.start = {0.5, 0.5};
  g.end = {1, 0.5};
  g.stops = {{0, Rgb(0.2)}, {1, Rgb(0.9)}};
  g.opacity = 0.5;
  Result<AppliedOp> applied = applyOp(after, g);
  ASSERT_TRUE(applied.ok());
  for (const Op& op : {effectOf(after, g, applied->inverse), applied->inverse}) {
    const json encoded = encodeOp(op);
    ASSERT_TRUE(fitsSchema(encoded, "Op"));
    ASSERT_TRUE(encoded.contains("intensityDescription"));
    EXPECT_FALSE(encoded.contains("colorDescription"));
    Result<Op> back = decodeOp(parseJson(encoded.dump()).value());
    ASSERT_TRUE(back.ok()) << back.error();
    EXPECT_TRUE(back.value() == op);
  }
  Document mirror = before;
  ASSERT_TRUE(
      applyOp(mirror, decodeOp(encodeOp(effectOf(after, g, applied->inverse))).value()).ok());
  EXPECT_TRUE(mirror == after);
  EXPECT_EQ(mirror.highlight.configs[2].intensity.description()->gradients.size(), 2u);
}

TEST(WireSchemas, TheDescriptionsFieldsAreTheDecoders) {
  const json encoded = encodeDocument(exampleDocument("fig8-dispersion"));
  auto decodes = [](const json& j) { return test::problemsOf(decodeDocument(j)); };
  for (const char* at : {"/highlight/configs/1/color/description",
                         "/highlight/configs/1/color/description/gradients/0",
                         "/highlight/configs/1/intensity/description/gradients/0"})
    expectSchemaAgreesOnMembers(encoded, json::json_pointer(at), "Document", decodes, at);
  RestoreTilesOp restore{0, LayerKind::Color, {}};
  restore.colorDescription =
      *exampleDocument("fig8-dispersion").highlight.configs[0].color.description();
  auto decodesOp = [](const json& j) { return test::problemsOf(decodeOp(j)); };
  expectSchemaAgreesOnMembers(encodeOp(restore), json::json_pointer(""), "Op", decodesOp,
                              "restore-tiles");
}

}  // namespace
}  // namespace glint::protocol
