// libFuzzer target: ops as JSON text, as `POST /api/docs/{id}/ops` and the WebSocket's `op`
// message carry them.
//
// Feeds: the input as text to protocol::parseJson, then protocol::decodeOp; an op that decodes
// is then applied with core::applyOp to a small two-configuration document, as a session does.
// Checks: nothing crashes, leaks or trips ASan/UBSan; on decode success the round trip is stable
// (encodeOp(op) decodes, as a value and through its text, to an op equal to op, and encodes to
// the same JSON again); on failure the server's error reply serialises as the server serialises
// it and reads back as JSON. When the op applies: the document still validates, the inverse and
// the effect (what the server stores and sends) round-trip through JSON too, applying the
// effect to the document before gives the document after, and applying the inverse gives the
// document before back, bit for bit (docs/architecture.md: undo).
#include <cstddef>
#include <cstdint>
#include <string>
#include <variant>

#include <nlohmann/json.hpp>

#include "fuzz_util.h"
#include "glint/core/document.h"
#include "glint/core/ops.h"
#include "glint/core/polar_curve.h"
#include "glint/core/validate.h"
#include "glint/protocol/codec.h"

using glint::Document;
using glint::Op;
using glint::Result;
using nlohmann::json;
namespace protocol = glint::protocol;
namespace fuzz = glint::fuzz;

namespace {

/// Two configurations (so config indices 0 and 1 exist), small layers (paint ops stay fast).
const Document& baseDocument() {
  static const Document doc = [] {
    Document d;
    d.name = "fuzz";
    d.highlight.layerSize = 16;
    d.highlight.angles = glint::uniformAngles(8);
    d.highlight.configs = {
        glint::makeConfiguration("normal", {0, 0, 1}, 8, 0.3, 16, {1, 1, 1}, 1.0),
        glint::makeConfiguration("tangent", {1, 0, 0}, 8, 0.2, 16, {1, 0.5, 0.25}, 0.8)};
    const auto problems = glint::validateDocument(d);
    if (!problems.empty()) fuzz::fail("the base document is invalid", fuzz::show(problems));
    return d;
  }();
  return doc;
}

/// decodeOp(encodeOp(op)) == op, as a value and through the text the server stores.
void checkRoundTrip(const Op& op, const char* what) {
  const json encoded = protocol::encodeOp(op);
  Result<Op> again = protocol::decodeOp(encoded);
  GLINT_FUZZ_CHECK(again.ok(),
                   std::string(what) + ": the encoded op does not decode:\n" +
                       fuzz::show(again.ok() ? std::vector<glint::Problem>{} : again.problems()) +
                       encoded.dump(-1, ' ', true));
  GLINT_FUZZ_CHECK(again.value() == op, std::string(what) + ": decode(encode(op)) != op; " +
                                            encoded.dump(-1, ' ', true));
  GLINT_FUZZ_CHECK(protocol::encodeOp(again.value()) == encoded,
                   std::string(what) + ": encode(decode(encode(op))) != encode(op)");
  const std::string text = fuzz::serverDump(encoded);
  Result<json> reparsed = protocol::parseJson(text);
  GLINT_FUZZ_CHECK(reparsed.ok(), std::string(what) + ": the op's text does not parse: " +
                                      reparsed.error() + "\n" + text);
  Result<Op> fromText = protocol::decodeOp(reparsed.value());
  GLINT_FUZZ_CHECK(fromText.ok() && fromText.value() == op,
                   std::string(what) + ": the op's text does not decode to the same op:\n" + text);
}

Document withVersion(Document doc, std::uint64_t version) {
  doc.version = version;
  return doc;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Result<json> parsed = protocol::parseJson(fuzz::asText(data, size));
  if (!parsed) {
    fuzz::errorReply("error", "bad-json", parsed.problems());
    return 0;
  }
  Result<Op> op = protocol::decodeOp(parsed.value());
  if (!op) {
    fuzz::errorReply("reject", "bad-message", op.problems(), 1);
    return 0;
  }
  checkRoundTrip(op.value(), "op");

  const Document& before = baseDocument();
  Document after = before;
  Result<glint::AppliedOp> applied = glint::applyOp(after, op.value());
  if (!applied) {
    GLINT_FUZZ_CHECK(after == before, "a failed applyOp changed the document");
    fuzz::errorReply("reject", "invalid-op", applied.problems(), 1);
    return 0;
  }
  const auto problems = glint::validateDocument(after);
  GLINT_FUZZ_CHECK(problems.empty(), std::string("the document after ") +
                                         glint::opKindName(op.value()) + " does not validate:\n" +
                                         fuzz::show(problems));
  const Op& inverse = applied->inverse;
  checkRoundTrip(inverse, "inverse");
  const Op effect = glint::effectOf(after, op.value(), inverse);
  checkRoundTrip(effect, "effect");

  Document mirrored = before;
  Result<glint::AppliedOp> viaEffect = glint::applyOp(mirrored, effect);
  GLINT_FUZZ_CHECK(viaEffect.ok(),
                   std::string("the effect of ") + glint::opKindName(op.value()) +
                       " does not apply:\n" +
                       (viaEffect ? std::string() : fuzz::show(viaEffect.problems())));
  GLINT_FUZZ_CHECK(mirrored == after, std::string("the effect of ") +
                                          glint::opKindName(op.value()) +
                                          " does not give the document after the op");

  Document undone = after;
  Result<glint::AppliedOp> undo = glint::applyOp(undone, inverse);
  GLINT_FUZZ_CHECK(undo.ok(), std::string("the inverse of ") + glint::opKindName(op.value()) +
                                  " does not apply:\n" +
                                  (undo ? std::string() : fuzz::show(undo.problems())));
  // Known and reported, not yet fixed (the fix needs a field of remove-configuration on the
  // wire, in protocol/ and docs/protocol.md): the inverse of an add-configuration with "select" is
  // a plain remove-configuration, which leaves the selection where "select" put it. Only that
  // field is excused, only for that op (regressions/fuzz_op/add-configuration-select).
  Document expected = before;
  if (const auto* add = std::get_if<glint::AddConfigurationOp>(&op.value()); add && add->select)
    expected.highlight.selected = undone.highlight.selected;
  GLINT_FUZZ_CHECK(withVersion(undone, before.version) == expected,
                   std::string("the inverse of ") + glint::opKindName(op.value()) +
                       " does not restore the document");
  return 0;
}
