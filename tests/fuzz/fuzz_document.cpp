// libFuzzer target: documents as JSON text, as `POST /api/docs` and `PUT /api/docs/{id}` receive
// them (inside {"document": ...}).
//
// Feeds: the input as text to protocol::parseJson, then protocol::decodeDocument (which also
// runs core's validateDocument).
// Checks: nothing crashes, leaks or trips ASan/UBSan; on success the round trip is stable:
// encodeDocument(doc) decodes (as a value and through its text) to a document equal to doc, and
// encodes to the same JSON again; on failure the server's error reply (type, code, message and
// pointer of the problems) serialises as the server serialises it and reads back as JSON.
#include <cstddef>
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "fuzz_util.h"
#include "glint/core/document.h"
#include "glint/protocol/codec.h"

using glint::Document;
using glint::Result;
using nlohmann::json;
namespace protocol = glint::protocol;
namespace fuzz = glint::fuzz;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Result<json> parsed = protocol::parseJson(fuzz::asText(data, size));
  if (!parsed) {
    fuzz::errorReply("error", "bad-json", parsed.problems());
    return 0;
  }
  Result<Document> doc = protocol::decodeDocument(parsed.value());
  if (!doc) {
    fuzz::errorReply("error", "bad-message", doc.problems());
    return 0;
  }

  const json encoded = protocol::encodeDocument(doc.value());
  Result<Document> again = protocol::decodeDocument(encoded);
  GLINT_FUZZ_CHECK(again.ok(),
                   "the encoded document does not decode:\n" +
                       fuzz::show(again.ok() ? std::vector<glint::Problem>{} : again.problems()) +
                       encoded.dump(-1, ' ', true));
  GLINT_FUZZ_CHECK(again.value() == doc.value(),
                   "decode(encode(doc)) != doc; encoded: " + encoded.dump(-1, ' ', true));
  GLINT_FUZZ_CHECK(protocol::encodeDocument(again.value()) == encoded,
                   "encode(decode(encode(doc))) != encode(doc)");

  const std::string text = fuzz::serverDump(encoded);
  Result<json> reparsed = protocol::parseJson(text);
  GLINT_FUZZ_CHECK(reparsed.ok(),
                   "the encoded document's text does not parse: " + reparsed.error() + "\n" + text);
  Result<Document> fromText = protocol::decodeDocument(reparsed.value());
  GLINT_FUZZ_CHECK(fromText.ok() && fromText.value() == doc.value(),
                   "the encoded document's text does not decode to the same document:\n" + text);
  return 0;
}
