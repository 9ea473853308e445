// The public entry points of the codec. The schema itself is in schema.h.
#include "glint/protocol/codec.h"

#include <array>
#include <string>
#include <utility>
#include <variant>

#include <nlohmann/json.hpp>

#include "glint/core/validate.h"
#include "json_reader.h"
#include "json_writer.h"
#include "schema.h"

namespace glint::protocol {

namespace {

using detail::ObjectReader;
using detail::Problems;
using detail::Value;

// ---- op kinds -------------------------------------------------------------------------------
// The wire name of each alternative of Op is core's opKindName; the tables below are built from
// it, so a new op kind needs only its describe() in schema.h.

constexpr std::size_t kOpKinds = std::variant_size_v<Op>;

template <std::size_t... I>
std::array<std::string, kOpKinds> makeOpKindNames(std::index_sequence<I...>) {
  return {opKindName(Op(std::in_place_index<I>))...};
}

const std::array<std::string, kOpKinds>& opKindNames() {
  static const std::array<std::string, kOpKinds> names =
      makeOpKindNames(std::make_index_sequence<kOpKinds>());
  return names;
}

template <typename T>
Op decodeOpFields(ObjectReader& reader) {
  T op;
  describe(reader, op);
  return op;
}

using OpDecoder = Op (*)(ObjectReader&);

template <std::size_t... I>
constexpr std::array<OpDecoder, kOpKinds> makeOpDecoders(std::index_sequence<I...>) {
  return {&decodeOpFields<std::variant_alternative_t<I, Op>>...};
}

constexpr std::array<OpDecoder, kOpKinds> kOpDecoders =
    makeOpDecoders(std::make_index_sequence<kOpKinds>());

/// The index in Op of the kind named by `v`, or a problem listing the kinds.
std::optional<std::size_t> readOpKind(const Value& v) {
  const auto& names = opKindNames();
  if (v.json().is_string()) {
    const auto& text = v.json().get_ref<const std::string&>();
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == text) return i;
  }
  std::string list;
  for (const std::string& name : names) list += (list.empty() ? "" : ", ") + name;
  v.fail("must be one of: " + list);
  return std::nullopt;
}

// ---- documents ------------------------------------------------------------------------------

/// Checks "v". A document of another version is not decoded further: its fields may mean
/// something else, and complaints about them would bury the one that matters.
bool readProtocolVersion(ObjectReader& reader) {
  const std::optional<Value> v = reader.requiredMember("v");
  if (!v) return false;
  const nlohmann::json& j = v->json();
  // Compared as a number, as integer fields are: 1.0 is version 1.
  if (j.is_number() && j.get<double>() == kProtocolVersion) return true;
  v->fail("unsupported protocol version " + j.dump() + "; this server speaks " +
          std::to_string(kProtocolVersion));
  return false;
}

}  // namespace

nlohmann::json encodeDocument(const Document& doc) {
  nlohmann::json out = detail::encode(doc);
  out["v"] = kProtocolVersion;
  return out;
}

Result<Document> decodeDocument(const nlohmann::json& json) {
  Problems problems;
  Document doc;
  {
    const Value root(json, problems);
    ObjectReader reader(root);
    if (reader.isObject()) {
      if (readProtocolVersion(reader)) {
        describe(reader, doc);
      } else {
        reader.skipRest();
      }
    }
  }
  if (!problems.empty()) return problems.take();
  std::vector<Problem> invalid = validateDocument(doc);
  if (!invalid.empty()) return invalid;
  return doc;
}

nlohmann::json encodeOp(const Op& op) {
  nlohmann::json out =
      std::visit([](const auto& alternative) { return detail::encode(alternative); }, op);
  out["kind"] = opKindName(op);
  return out;
}

Result<Op> decodeOp(const nlohmann::json& json) {
  Problems problems;
  std::optional<Op> op;
  {
    const Value root(json, problems);
    ObjectReader reader(root);
    if (reader.isObject()) {
      const std::optional<Value> kind = reader.requiredMember("kind");
      const std::optional<std::size_t> index = kind ? readOpKind(*kind) : std::nullopt;
      if (index) {
        op = kOpDecoders[*index](reader);
      } else {
        reader.skipRest();
      }
    }
  }
  if (!problems.empty()) return problems.take();
  return std::move(*op);
}

nlohmann::json encodeCurve(const PolarCurve& curve) {
  return detail::encode(curve);
}

Result<PolarCurve> decodeCurve(const nlohmann::json& json) {
  Problems problems;
  PolarCurve curve;
  detail::read(Value(json, problems), curve);
  if (!problems.empty()) return problems.take();
  return curve;
}

nlohmann::json encodeFitReport(const FitReport& report) {
  return detail::encode(report);
}

Result<std::vector<Vec2>> decodeStroke(const nlohmann::json& json) {
  Problems problems;
  std::vector<Vec2> points;
  const Value root(json, problems);
  if (!json.is_array()) {
    root.fail("must be an array of [x, y] pairs");
  } else {
    detail::read(root, points, detail::kMaxStroke);
  }
  if (!problems.empty()) return problems.take();
  return points;
}

}  // namespace glint::protocol
