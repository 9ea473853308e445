// Decoding errors (exact pointers and messages) and the encoders' output shape.
#include "glint/protocol/codec.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "glint/core/validate.h"
#include "glint/protocol/base64.h"
#include "glint/protocol/messages.h"
#include "protocol_test_util.h"

namespace glint::protocol {
namespace {

using nlohmann::json;
using test::hasProblem;
using test::problemsOf;
using test::sameProblems;

json::json_pointer at(const std::string& pointer) {
  return json::json_pointer(pointer);
}

/// The small test document as JSON, edited by `edit`.
template <typename Edit>
std::vector<Problem> documentProblems(Edit edit) {
  json doc = encodeDocument(test::smallDocument());
  edit(doc);
  return problemsOf(decodeDocument(doc));
}

std::vector<Problem> opProblems(const std::string& text) {
  Result<json> parsed = parseJson(text);
  EXPECT_TRUE(parsed.ok()) << parsed.error();
  return problemsOf(decodeOp(parsed.value()));
}

// ---- documents ------------------------------------------------------------------------------

TEST(DecodeDocument, DecodesWhatEncodeDocumentWrites) {
  const Document doc = test::smallDocument();
  ASSERT_TRUE(validateDocument(doc).empty()) << test::show(validateDocument(doc));
  Result<Document> back = decodeDocument(encodeDocument(doc));
  ASSERT_TRUE(back.ok()) << test::show(back.problems());
  EXPECT_EQ(back.value(), doc);
}

TEST(DecodeDocument, ReportsEveryWrongTypeAtOnce) {
  EXPECT_TRUE(sameProblems(documentProblems([](json& d) {
                             d[at("/name")] = 5;
                             d[at("/scene/camera/fovY")] = true;
                             d[at("/scene/lights")] = "sun";
                             d[at("/highlight/configs/0/points/3/radius")] = "big";
                             d[at("/highlight/configs/0/key")] = {0, 0};
                             d[at("/highlight/angles/1")] = json::array();
                             d[at("/scene/diffuse/2")] = "red";
                           }),
                           {{"/name", "must be a string"},
                            {"/scene/camera/fovY", "must be a number"},
                            {"/scene/lights", "must be an array"},
                            {"/highlight/configs/0/points/3/radius", "must be a number"},
                            {"/highlight/configs/0/key", "must be an array of 3 numbers"},
                            {"/highlight/angles/1", "must be a number"},
                            {"/scene/diffuse/2", "must be a number"}}));
}

TEST(DecodeDocument, NullAndNonFiniteNumbersAreNotFinite) {
  // JSON.stringify writes NaN and Infinity as null; a json built in C++ can hold them as such.
  EXPECT_TRUE(sameProblems(documentProblems([](json& d) {
                             d[at("/scene/camera/yaw")] = nullptr;
                             d[at("/scene/camera/pitch")] = std::nan("");
                             d[at("/scene/camera/distance")] =
                                 std::numeric_limits<double>::infinity();
                           }),
                           {{"/scene/camera/yaw", "must be a finite number"},
                            {"/scene/camera/pitch", "must be a finite number"},
                            {"/scene/camera/distance", "must be a finite number"}}));
}

TEST(DecodeDocument, ReportsMissingRequiredFields) {
  EXPECT_TRUE(sameProblems(documentProblems([](json& d) { d.erase("highlight"); }),
                           {{"/highlight", "is required"}}));
  EXPECT_TRUE(sameProblems(documentProblems([](json& d) {
                             d[at("/highlight")].erase("angles");
                             d[at("/highlight/configs/0")].erase("key");
                             d[at("/highlight/configs/0/points/1")].erase("radius");
                             d[at("/highlight/configs/0")].erase("intensity");
                           }),
                           {{"/highlight/angles", "is required"},
                            {"/highlight/configs/0/key", "is required"},
                            {"/highlight/configs/0/points/1/radius", "is required"},
                            {"/highlight/configs/0/intensity", "is required"}}));
}

TEST(DecodeDocument, ReportsUnknownFieldsAtEveryDepth) {
  EXPECT_TRUE(sameProblems(documentProblems([](json& d) {
                             d["colour"] = 1;
                             d[at("/scene/camera/zoom")] = 2;
                             d[at("/highlight/configs/0/points/2/tangent")] = 0;
                             d[at("/highlight/configs/0/intensity/format")] = "png";
                             d[at("/scene/lights/0/intensity")] = 1;
                           }),
                           {{"/colour", "unknown field"},
                            {"/scene/camera/zoom", "unknown field"},
                            {"/highlight/configs/0/points/2/tangent", "unknown field"},
                            {"/highlight/configs/0/intensity/format", "unknown field"},
                            {"/scene/lights/0/intensity", "unknown field"}}));
}

TEST(DecodeDocument, EscapesPointerTokens) {
  EXPECT_TRUE(sameProblems(documentProblems([](json& d) { d["a/b~c"] = 1; }),
                           {{"/a~1b~0c", "unknown field"}}));
}

TEST(DecodeDocument, ReportsBadEnums) {
  EXPECT_TRUE(sameProblems(
      documentProblems(
          [](json& d) { d[at("/highlight/configs/0/parameterisation")] = "spherical"; }),
      {{"/highlight/configs/0/parameterisation", "must be one of: polar, cartesian"}}));
  EXPECT_TRUE(sameProblems(
      documentProblems([](json& d) { d[at("/highlight/configs/0/parameterisation")] = 0; }),
      {{"/highlight/configs/0/parameterisation", "must be one of: polar, cartesian"}}));
}

TEST(DecodeDocument, ChecksIntegerRanges) {
  EXPECT_TRUE(sameProblems(documentProblems([](json& d) {
                             d[at("/highlight/layerSize")] =
                                 parseJson("123456789012345678901234567890").value();
                             d[at("/highlight/selected")] = 0.5;
                             d["version"] = -1;
                           }),
                           {{"/highlight/layerSize", "must be an integer between 1 and 1024"},
                            {"/highlight/selected", "must be an integer between 0 and 15"},
                            {"/version", "must be an integer between 0 and 9007199254740991"}}));
  EXPECT_TRUE(sameProblems(
      documentProblems([](json& d) { d["version"] = std::numeric_limits<std::uint64_t>::max(); }),
      {{"/version", "must be an integer between 0 and 9007199254740991"}}));
  // An integral float is an integer.
  EXPECT_TRUE(documentProblems([](json& d) { d[at("/highlight/layerSize")] = 4.0; }).empty());
}

TEST(DecodeDocument, ChecksTheProtocolVersionFirst) {
  // Another version's fields are not judged: only the version is reported.
  EXPECT_TRUE(sameProblems(documentProblems([](json& d) {
                             d["v"] = 2;
                             d["shiny"] = true;
                             d.erase("highlight");
                           }),
                           {{"/v", "unsupported protocol version 2; this server speaks 1"}}));
  EXPECT_TRUE(sameProblems(documentProblems([](json& d) { d["v"] = "1"; }),
                           {{"/v", "unsupported protocol version \"1\"; this server speaks 1"}}));
  EXPECT_TRUE(
      sameProblems(documentProblems([](json& d) { d.erase("v"); }), {{"/v", "is required"}}));
  EXPECT_TRUE(documentProblems([](json& d) { d["v"] = 1.0; }).empty());
}

TEST(DecodeDocument, RootMustBeAnObject) {
  EXPECT_TRUE(sameProblems(problemsOf(decodeDocument(json::array())), {{"", "must be an object"}}));
}

TEST(DecodeDocument, OptionalFieldsTakeTheirDefaults) {
  const json minimal = parseJson(R"({
    "v": 1,
    "highlight": {
      "angles": [0, 2.0943951023931953, 4.1887902047863905],
      "configs": [{
        "name": "normal",
        "key": [0, 0, 1],
        "points": [{"radius": 0.2}, {"radius": 0.2}, {"radius": 0.2}],
        "color": {"fill": [1, 1, 1]},
        "intensity": {"fill": 1}
      }]
    }
  })")
                           .value();
  Result<Document> doc = decodeDocument(minimal);
  ASSERT_TRUE(doc.ok()) << test::show(doc.problems());
  const Document defaults;
  EXPECT_EQ(doc->name, defaults.name);
  EXPECT_EQ(doc->description, "");
  EXPECT_EQ(doc->scene, Scene{});
  EXPECT_EQ(doc->version, 0u);
  EXPECT_EQ(doc->highlight.layerSize, kDefaultLayerSize);
  EXPECT_EQ(doc->highlight.selected, 0);
  const Configuration& c = doc->highlight.configs.at(0);
  EXPECT_EQ(c.parameterisation, Parameterisation::Polar);
  EXPECT_EQ(c.points.at(1), (ControlPoint{0.2, 0, 0}));
  EXPECT_EQ(c.color, ColorLayer(kDefaultLayerSize, kDefaultLayerSize, ColorTexel(1, 1, 1)));
  EXPECT_EQ(c.intensity, IntensityLayer(kDefaultLayerSize, kDefaultLayerSize, 1.0f));
}

TEST(DecodeDocument, ChecksLayerData) {
  const std::string data = "/highlight/configs/0/intensity/data";
  EXPECT_TRUE(sameProblems(documentProblems([&](json& d) { d[at(data)] = "!AAA"; }),
                           {{data, "invalid base64: unexpected '!' at offset 0"}}));
  EXPECT_TRUE(sameProblems(documentProblems([&](json& d) { d[at(data)] = 7; }),
                           {{data, "must be a string (base64 of little-endian float32 values)"}}));
  const float three[] = {1, 2, 3};
  EXPECT_TRUE(sameProblems(documentProblems([&](json& d) { d[at(data)] = encodeFloats(three); }),
                           {{data, "must hold 16 float32 values (16 texels x 1), not 3"}}));
  std::vector<float> withNan(16, 0.5f);
  withNan[5] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(sameProblems(documentProblems([&](json& d) { d[at(data)] = encodeFloats(withNan); }),
                           {{data, "value 5 (texel 5) is not a finite number"}}));
  EXPECT_TRUE(
      sameProblems(documentProblems([&](json& d) { d[at(data)] = "AAAA"; }),
                   {{data, "holds 3 bytes, which is not a whole number of float32 values"}}));
}

TEST(DecodeDocument, ChecksLayerSizesAndForms) {
  const std::string layer = "/highlight/configs/0/intensity";
  EXPECT_TRUE(sameProblems(documentProblems([&](json& d) { d[at(layer + "/width")] = 8; }),
                           {{layer + "/width", "must equal highlight.layerSize (4)"}}));
  EXPECT_TRUE(sameProblems(documentProblems([&](json& d) { d[at(layer + "/height")] = 0; }),
                           {{layer + "/height", "must be an integer between 1 and 1024"}}));
  // Width and height may be left out in a document: the layerSize implies them.
  EXPECT_TRUE(documentProblems([&](json& d) {
                d[at(layer)].erase("width");
                d[at(layer)].erase("height");
              }).empty());
  EXPECT_TRUE(sameProblems(documentProblems([&](json& d) { d[at(layer + "/fill")] = 1; }),
                           {{layer, "must hold either \"fill\" or \"data\", not both"}}));
  EXPECT_TRUE(sameProblems(documentProblems([&](json& d) { d[at(layer)] = json::object(); }),
                           {{layer, "must hold \"fill\" (a uniform layer) or \"data\""}}));
  EXPECT_TRUE(sameProblems(documentProblems([&](json& d) {
                             d[at(layer)] = {{"fill", 1}, {"encoding", "f32le-base64"}};
                           }),
                           {{layer + "/encoding", "is only allowed with \"data\""}}));
  // Data in an unknown encoding is not judged further.
  EXPECT_TRUE(sameProblems(documentProblems([&](json& d) {
                             d[at(layer + "/encoding")] = "png";
                             d[at(layer + "/data")] = "not base64 at all";
                           }),
                           {{layer + "/encoding", "must be one of: f32le-base64"}}));
  const std::string color = "/highlight/configs/0/color/fill";
  EXPECT_TRUE(sameProblems(documentProblems([&](json& d) { d[at(color)] = 1; }),
                           {{color, "must be an array of 3 numbers"}}));
  EXPECT_TRUE(sameProblems(documentProblems([&](json& d) { d[at(color + "/1")] = 1e39; }),
                           {{color + "/1",
                             "must be a finite number within float32 range "
                             "(about 3.4e38)"}}));
}

TEST(DecodeDocument, ABadLayerSizeIsReportedOnce) {
  // The layers cannot be compared with an unreadable layerSize; only it is reported.
  EXPECT_TRUE(sameProblems(documentProblems([](json& d) { d[at("/highlight/layerSize")] = "4"; }),
                           {{"/highlight/layerSize", "must be an integer between 1 and 1024"}}));
}

TEST(DecodeDocument, AppendsCoreValidationOnceTypesAreRight) {
  EXPECT_TRUE(sameProblems(documentProblems([](json& d) {
                             d[at("/highlight/configs/0/points/0/radius")] = 5;
                             d[at("/scene/camera/pitch")] = 100;
                           }),
                           {{"/highlight/configs/0/points/0/radius", "must be between 0.001 and 2"},
                            {"/scene/camera/pitch", "must be between -90 and 90"}}));
  // With a type problem, validation does not run (it would judge defaults, not the input).
  EXPECT_TRUE(sameProblems(documentProblems([](json& d) {
                             d[at("/highlight/configs/0/points/0/radius")] = 5;
                             d[at("/scene/camera/yaw")] = "left";
                           }),
                           {{"/scene/camera/yaw", "must be a number"}}));
}

TEST(DecodeDocument, LimitsArraySizes) {
  EXPECT_TRUE(sameProblems(documentProblems([](json& d) {
                             d[at("/scene/lights")] = json::array();
                             for (int i = 0; i < 9; ++i)
                               d[at("/scene/lights")].push_back({{"direction", {0, 0, 1}}});
                           }),
                           {{"/scene/lights", "must hold at most 8 items, not 9"}}));
}

// ---- ops ------------------------------------------------------------------------------------

TEST(DecodeOp, NeedsAKnownKind) {
  EXPECT_TRUE(
      sameProblems(opProblems(R"({"config": 0, "factor": 2})"), {{"/kind", "is required"}}));
  const std::string kinds =
      "must be one of: sketch-fit, edit-control-point, scale-curve, resample-curve, set-curves, "
      "brush-stroke, gradient, filter, set-layer, restore-tiles, add-configuration, "
      "remove-configuration, select-configuration, set-key-direction, set-parameterisation, "
      "rename-configuration, set-diffuse, set-lights, set-mesh, set-camera, set-background, "
      "set-tangent-rotation, set-document";
  // The fields of an unknown kind are not judged.
  EXPECT_TRUE(sameProblems(opProblems(R"({"kind": "scale", "config": "x", "what": 1})"),
                           {{"/kind", kinds}}));
  EXPECT_TRUE(sameProblems(opProblems(R"({"kind": 3})"), {{"/kind", kinds}}));
  EXPECT_TRUE(sameProblems(opProblems(R"([1])"), {{"", "must be an object"}}));
}

TEST(DecodeOp, ReportsMissingUnknownAndWrongFields) {
  EXPECT_TRUE(sameProblems(opProblems(R"({"kind": "scale-curve", "config": 0, "fator": 3})"),
                           {{"/factor", "is required"}, {"/fator", "unknown field"}}));
  EXPECT_TRUE(sameProblems(
      opProblems(R"({"kind": "brush-stroke", "config": 16, "layer": "colour", "eraser": "yes",
                     "points": [[0, 0], [0.1, 0.1], [0.2, 0.2], [0.3, 0.3], [0.4, 0.4],
                                [0.5, "x"]]})"),
      {{"/config", "must be an integer between 0 and 15"},
       {"/layer", "must be one of: color, intensity"},
       {"/eraser", "must be true or false"},
       {"/points/5/1", "must be a number"}}));
  EXPECT_TRUE(sameProblems(
      opProblems(R"({"kind": "edit-control-point", "config": 0, "index": 256, "radius": null})"),
      {{"/index", "must be an integer between 0 and 255"},
       {"/radius", "must be a finite number"}}));
  EXPECT_TRUE(sameProblems(
      opProblems(R"({"kind": "sketch-fit", "config": 0, "points": {}, "arc": {"begin": 1}})"),
      {{"/points", "must be an array"}, {"/arc/end", "is required"}}));
}

TEST(DecodeOp, ReportsNestedProblems) {
  EXPECT_TRUE(sameProblems(opProblems(R"({"kind": "set-curves", "angles": [0, 2, 4],
                     "points": [[{"radius": 1}, {"radius": 1}, {"radius": 1}],
                                [{"radius": 1}, {"radius": 1}, {"radius": "x", "tl": 0}],
                                7]})"),
                           {{"/points/1/2/radius", "must be a number"},
                            {"/points/1/2/tl", "unknown field"},
                            {"/points/2", "must be an array"}}));
}

TEST(DecodeOp, GradientAndFilterKindsHaveTheirOwnFieldNames) {
  // "kind" names the op, so GradientOp::kind travels as "gradient" and FilterOp::kind as
  // "filter".
  EXPECT_TRUE(sameProblems(
      opProblems(R"({"kind": "gradient", "config": 0, "layer": "color", "gradient": "conic",
                     "start": [0, 0], "end": [1], "stops": [{"color": [1, 1, 1]}]})"),
      {{"/gradient", "must be one of: linear, radial, angular"},
       {"/end", "must be an array of 2 numbers"},
       {"/stops/0/position", "is required"}}));
  EXPECT_TRUE(sameProblems(opProblems(R"({"kind": "filter", "config": 0, "amount": 2})"),
                           {{"/filter", "is required"}}));
  Result<Op> filter = decodeOp(parseJson(R"({"kind": "filter", "config": 2, "filter": "blur",
                                             "amount": 1.5})")
                                   .value());
  ASSERT_TRUE(filter.ok()) << filter.error();
  EXPECT_EQ(std::get<FilterOp>(filter.value()), (FilterOp{2, FilterKind::Blur, 1.5}));
}

TEST(DecodeOp, LimitsGradientStops) {
  json stops = json::array();
  for (int i = 0; i < 65; ++i) stops.push_back({{"position", 0}, {"color", {1, 1, 1}}});
  json op = {{"kind", "gradient"}, {"config", 0},   {"layer", "color"}, {"gradient", "linear"},
             {"start", {0, 0}},    {"end", {0, 1}}, {"stops", stops}};
  EXPECT_TRUE(
      sameProblems(problemsOf(decodeOp(op)), {{"/stops", "must hold at most 64 items, not 65"}}));
}

TEST(DecodeOp, ChecksPixelAndTileData) {
  const float fourValues[] = {0, 0, 0, 0};
  json setLayer = {{"kind", "set-layer"},
                   {"config", 0},
                   {"layer", "color"},
                   {"width", 2},
                   {"height", 2},
                   {"encoding", "f32le-base64"},
                   {"data", encodeFloats(fourValues)}};
  EXPECT_TRUE(sameProblems(problemsOf(decodeOp(setLayer)),
                           {{"/data", "must hold 12 float32 values (4 texels x 3), not 4"}}));
  // Without a width the count is unknown, but 4 values still cannot be colour pixels.
  setLayer["width"] = 0;
  EXPECT_TRUE(
      sameProblems(problemsOf(decodeOp(setLayer)),
                   {{"/width", "must be an integer between 1 and 8192"},
                    {"/data", "must hold whole texels of 3 float32 values, not 4 values"}}));
  setLayer.erase("encoding");
  EXPECT_TRUE(sameProblems(
      problemsOf(decodeOp(setLayer)),
      {{"/width", "must be an integer between 1 and 8192"}, {"/encoding", "is required"}}));

  const std::vector<float> tooMany(257, 0.5f);
  const auto tile = [](int x, int y, const std::string& data) {
    return json{{"x", x}, {"y", y}, {"encoding", "f32le-base64"}, {"data", data}};
  };
  json restore = {
      {"kind", "restore-tiles"},
      {"config", 0},
      {"layer", "intensity"},
      {"tiles", {tile(0, 0, encodeFloats(tooMany)), tile(64, 0, "AAAAAA=="), tile(1, 1, "")}}};
  EXPECT_TRUE(sameProblems(problemsOf(decodeOp(restore)),
                           {{"/tiles/0/data", "must hold between 1 and 256 texels, not 257"},
                            {"/tiles/1/x", "must be an integer between 0 and 63"},
                            {"/tiles/2/data", "must hold between 1 and 256 texels, not 0"}}));
  const float four[] = {0, 0, 0, 0};
  restore["layer"] = "color";
  // json::array: a braced list of one json is an array for GCC but a copy of that one value
  // for clang (CWG 2137), and the sanitizer build is a clang build.
  restore["tiles"] = json::array({tile(0, 0, encodeFloats(four))});
  EXPECT_TRUE(sameProblems(problemsOf(decodeOp(restore)),
                           {{"/tiles/0/data",
                             "must hold whole texels of 3 float32 values, not "
                             "4 values"}}));
}

TEST(DecodeOp, AddConfigurationSourceStatesItsLayerSizes) {
  // A configuration inside an op has no document around it to imply its layer size.
  EXPECT_TRUE(sameProblems(opProblems(R"({"kind": "add-configuration", "select": 16, "source": {
          "name": "t", "key": [1, 0, 0], "points": [{"radius": 0.1}],
          "color": {"fill": [1, 1, 1]}, "intensity": {"fill": 1, "width": 4, "height": 4}}})"),
                           {{"/select", "must be an integer between 0 and 15"},
                            {"/source/color/width", "is required"},
                            {"/source/color/height", "is required"}}));
}

// A set-document holds a document's fields but its name and version; its layers are at its own
// highlight's layerSize, as a document's are.
TEST(DecodeOp, SetDocumentReadsTheDocumentsFieldsAndNoOthers) {
  const Document small = test::smallDocument();
  json op = {{"kind", "set-document"},
             {"description", "approved"},
             {"scene", encodeDocument(small)["scene"]},
             {"highlight", encodeDocument(small)["highlight"]}};
  Result<Op> decoded = decodeOp(op);
  ASSERT_TRUE(decoded.ok()) << test::show(decoded.problems());
  const SetDocumentOp& set = std::get<SetDocumentOp>(decoded.value());
  EXPECT_EQ(set.description, "approved");
  EXPECT_TRUE(set.highlight == small.highlight);
  EXPECT_EQ(encodeOp(decoded.value()), op);
  op["name"] = "x";
  op["highlight"]["layerSize"] = 8;
  op.erase("scene");
  EXPECT_TRUE(hasProblem(opProblems(op.dump()), {"/name", "unknown field"}));
  EXPECT_TRUE(hasProblem(opProblems(op.dump()), {"/scene", "is required"}));
  const std::vector<Problem> sized = opProblems(op.dump());
  EXPECT_TRUE(std::any_of(sized.begin(), sized.end(), [](const Problem& p) {
    return p.pointer.rfind("/highlight/configs/0/intensity", 0) == 0;
  })) << test::show(sized);
}

TEST(DecodeOp, LimitsStrokeLength) {
  json op = {{"kind", "sketch-fit"}, {"config", 0}};
  json points = json::array();
  for (std::size_t i = 0; i <= kMaxStrokePoints; ++i) points.push_back({0.1, 0.2});
  op["points"] = std::move(points);
  EXPECT_TRUE(sameProblems(problemsOf(decodeOp(op)),
                           {{"/points", "must hold at most 1000000 items, not 1000001"}}));
}

TEST(DecodeOp, AMillionPointStrokeDecodesInLinearTime) {
  std::string text = R"({"kind": "brush-stroke", "config": 0, "layer": "intensity", "points": [)";
  for (std::size_t i = 0; i < kMaxStrokePoints; ++i) {
    if (i > 0) text += ',';
    text += "[0.25,0.5]";
  }
  text += "]}";
  const auto start = std::chrono::steady_clock::now();
  Result<json> parsed = parseJson(text);
  ASSERT_TRUE(parsed.ok());
  Result<Op> op = decodeOp(parsed.value());
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(op.ok()) << op.error();
  EXPECT_EQ(std::get<BrushStrokeOp>(op.value()).points.size(), kMaxStrokePoints);
  // About 0.3 s here; a quadratic decode would take hours. Generous for sanitizer builds.
  EXPECT_LT(seconds, 20.0);
}

// ---- strokes --------------------------------------------------------------------------------

TEST(DecodeStroke, ReadsPairs) {
  Result<std::vector<Vec2>> s = decodeStroke(parseJson("[[0, 1], [2.5, -3], [1e-3, 4]]").value());
  ASSERT_TRUE(s.ok()) << s.error();
  EXPECT_EQ(s.value(), (std::vector<Vec2>{{0, 1}, {2.5, -3}, {1e-3, 4}}));
}

TEST(DecodeStroke, ReportsBadPoints) {
  EXPECT_TRUE(sameProblems(problemsOf(decodeStroke(json::object())),
                           {{"", "must be an array of [x, y] pairs"}}));
  EXPECT_TRUE(sameProblems(
      problemsOf(decodeStroke(parseJson("[[0,0],[1,1],[2,2],[3,3],[4,4],[5,null]]").value())),
      {{"/5/1", "must be a finite number"}}));
  EXPECT_TRUE(sameProblems(
      problemsOf(decodeStroke(parseJson("[[0,0,0], 4]").value())),
      {{"/0", "must be an array of 2 numbers"}, {"/1", "must be an array of 2 numbers"}}));
}

TEST(DecodeStroke, CapsTheNumberOfProblems) {
  json stroke = json::array();
  for (int i = 0; i < 1000; ++i) stroke.push_back({i, nullptr});
  const std::vector<Problem> problems = problemsOf(decodeStroke(stroke));
  ASSERT_EQ(problems.size(), kMaxProblems + 1);
  EXPECT_EQ(problems[0], (Problem{"/0/1", "must be a finite number"}));
  EXPECT_EQ(problems[kMaxProblems - 1], (Problem{"/99/1", "must be a finite number"}));
  EXPECT_EQ(problems.back(), (Problem{"", "and 900 more problems, not listed"}));
}

// ---- encoders -------------------------------------------------------------------------------

TEST(EncodeDocument, WritesVersionFillsAndData) {
  const json doc = encodeDocument(test::smallDocument());
  EXPECT_EQ(doc.at("v"), 1);
  const json& config = doc.at("highlight").at("configs").at(0);
  EXPECT_EQ(config.at("color"), json::parse(R"({"fill": [1.0, 0.5, 0.25]})"));
  const json& intensity = config.at("intensity");
  EXPECT_EQ(intensity.at("width"), 4);
  EXPECT_EQ(intensity.at("height"), 4);
  EXPECT_EQ(intensity.at("encoding"), "f32le-base64");
  std::vector<float> expected(16, 1.0f);
  expected[2 * 4 + 1] = 0.5f;  // texel (1, 2): row 2, column 1
  EXPECT_EQ(decodeFloats(intensity.at("data").get<std::string>()).value(), expected);
}

TEST(EncodeDocument, WritesFloatFillsWithTheirShortestDigits) {
  Document doc = test::smallDocument();
  doc.highlight.configs[0].color = ColorLayer(4, 4, ColorTexel(0.18f, 0.1f, 1e-7f));
  const std::string text = encodeDocument(doc).dump();
  EXPECT_NE(text.find("\"fill\":[0.18,0.1,1e-07]"), std::string::npos) << text;
  EXPECT_EQ(decodeDocument(parseJson(text).value()).value(), doc);
}

TEST(EncodeOp, OmitsEmptyOptionalsAndNamesTheKind) {
  EditControlPointOp edit;
  edit.config = 1;
  edit.index = 3;
  edit.radius = 0.25;
  EXPECT_EQ(encodeOp(edit), json::parse(R"({"kind": "edit-control-point", "config": 1, "index": 3,
                            "radius": 0.25})"));
  SketchFitOp fit;
  fit.points = {{0.1, 0}, {0, 0.1}};
  EXPECT_EQ(encodeOp(fit), json::parse(R"({"kind": "sketch-fit", "config": 0,
                                           "points": [[0.1, 0], [0, 0.1]], "closed": true})"));
}

TEST(EncodeCurve, WritesAnglesAndPoints) {
  const PolarCurve curve{{0, 1, 2}, {{0.1, 0, 0}, {0.2, -1, 1}, {0.3, 0.5, 0.5}}};
  EXPECT_EQ(encodeCurve(curve), json::parse(R"({"angles": [0, 1, 2], "points": [
      {"radius": 0.1, "tangentLeft": 0, "tangentRight": 0},
      {"radius": 0.2, "tangentLeft": -1, "tangentRight": 1},
      {"radius": 0.3, "tangentLeft": 0.5, "tangentRight": 0.5}]})"));
  EXPECT_EQ(decodeCurve(encodeCurve(curve)).value(), curve);
  EXPECT_TRUE(sameProblems(problemsOf(decodeCurve(json::parse(R"({"angles": []})"))),
                           {{"/points", "is required"}}));
}

TEST(EncodeFitReport, UsesTheCliFieldNames) {
  FitReport report;
  report.rms = 0.01;
  report.max = 0.05;
  report.starShaped = 0.9;
  report.coverage = 1;
  report.overlap = 0.1;
  report.iterations = 7;
  report.solveMs = 3.5;
  report.samples = 2000;
  report.inputPoints = 150;
  report.converged = true;
  report.dropped = 1;
  report.droppedPoints = {37};
  report.jitter = 0.003;
  report.notes = {"not star-shaped about the centre"};
  EXPECT_EQ(encodeFitReport(report), json::parse(R"({
      "rms": 0.01, "max": 0.05, "star_shaped": 0.9, "coverage": 1.0, "overlap": 0.1,
      "iterations": 7, "solve_ms": 3.5, "samples": 2000, "input_points": 150,
      "converged": true, "dropped": 1, "dropped_points": [37], "jitter": 0.003,
      "notes": ["not star-shaped about the centre"]})"));
}

// ---- the camera's target --------------------------------------------------------------------

TEST(CameraTarget, IsWrittenOnlyWhenPannedAndRoundTrips) {
  Document doc = test::smallDocument();
  const json unpanned = encodeDocument(doc);
  EXPECT_FALSE(unpanned["scene"]["camera"].contains("target")) << unpanned["scene"]["camera"];
  EXPECT_EQ(decodeDocument(unpanned).value(), doc);
  doc.scene.camera.target = Vec3(0.25, -0.5, 1.5);
  const json panned = encodeDocument(doc);
  EXPECT_EQ(panned["scene"]["camera"]["target"], json::parse("[0.25, -0.5, 1.5]"));
  EXPECT_EQ(decodeDocument(panned).value(), doc);
  // set-camera carries it the same way.
  SetCameraOp op{doc.scene.camera};
  EXPECT_EQ(encodeOp(op)["camera"]["target"], json::parse("[0.25, -0.5, 1.5]"));
  EXPECT_EQ(std::get<SetCameraOp>(decodeOp(encodeOp(op)).value()), op);
  EXPECT_FALSE(encodeOp(SetCameraOp{})["camera"].contains("target"));
}

TEST(CameraTarget, TheViewMessagesCameraCarriesIt) {
  const json message = {{"type", "view"},
                        {"views", {"model"}},
                        {"camera", {{"yaw", 10}, {"target", {0.1, 0.2, -0.3}}}}};
  auto decoded = decodeClientMessage(message);
  ASSERT_TRUE(std::holds_alternative<ClientMessage>(decoded));
  const auto& view = std::get<ViewMessage>(std::get<ClientMessage>(decoded));
  ASSERT_TRUE(view.camera);
  EXPECT_EQ(view.camera->target, Vec3(0.1, 0.2, -0.3));
  EXPECT_EQ(view.camera->yaw, 10);
  EXPECT_EQ(encodeCamera(*view.camera)["target"], message["camera"]["target"]);
}

TEST(CameraTarget, BadTargetsNameTheField) {
  EXPECT_TRUE(sameProblems(documentProblems([](json& d) {
                             d[at("/scene/camera/target")] = {1, 2};
                           }),
                           {{"/scene/camera/target", "must be an array of 3 numbers"}}));
  EXPECT_TRUE(sameProblems(documentProblems([](json& d) {
                             d[at("/scene/camera/target")] = {1, nullptr, 0};
                           }),
                           {{"/scene/camera/target/1", "must be a finite number"}}));
  // Core's bound, after the types are right.
  const std::vector<Problem> far = documentProblems([](json& d) {
    d[at("/scene/camera/target")] = {0, 12, 0};
  });
  ASSERT_EQ(far.size(), 1u) << test::show(far);
  EXPECT_EQ(far[0].pointer, "/scene/camera/target");
  EXPECT_TRUE(hasProblem(opProblems(R"({"kind": "set-camera", "camera": {"target": "middle"}})"),
                         {"/camera/target", "must be an array of 3 numbers"}));
  auto decoded = decodeClientMessage(
      json{{"type", "view"}, {"views", {"model"}}, {"camera", {{"target", {0, "up", 0}}}}});
  ASSERT_TRUE(std::holds_alternative<MessageError>(decoded));
  EXPECT_EQ(std::get<MessageError>(decoded).problems.at(0).pointer, "/camera/target/1");
}

}  // namespace
}  // namespace glint::protocol
