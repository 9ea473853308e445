// JSON <-> typed documents and ops: the one place where JSON meets the model (docs/protocol.md
// is the specification; its examples are decoded by the tests).
//
// Decoding never throws and never stops at the first problem: it reports every problem it finds,
// each with an absolute RFC 6901 JSON pointer into the value given and a plain message
// ("/highlight/configs/0/points/3/radius: must be a finite number"). Unknown fields are
// problems too, so a misspelt optional field is never silently ignored. Decoding checks types,
// shapes and size limits; what depends on the meaning of values is checked by core (documents:
// validateDocument, run here once the types are right; ops: validateOp, run by whoever applies
// the op to a document).
//
// Encoding never fails: every model value has a JSON form. (A document holding NaN encodes, as
// JSON null, and does not decode again; core's validation keeps NaN out of real documents.)
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "glint/core/document.h"
#include "glint/core/fit.h"
#include "glint/core/ops.h"
#include "glint/core/polar_curve.h"
#include "glint/core/result.h"
#include "glint/core/types.h"

namespace glint::protocol {

/// The protocol version a document's "v" must carry. The protocol grows by adding message and op
/// kinds, never by changing old ones; a change that old clients could misread gets a new version.
inline constexpr int kProtocolVersion = 1;

/// Deepest nesting of arrays and objects parseJson accepts (Glint's deepest message needs 8).
inline constexpr int kMaxJsonDepth = 64;

/// Most problems a decode reports; past it a last problem says that more were left out.
inline constexpr std::size_t kMaxProblems = 100;

/// Largest width or height of the pixels of a set-layer op (they are resampled to the layer);
/// the same as core's import limit in ops.cpp.
inline constexpr int kMaxImageSide = kMaxImportSide;

/// Parses JSON text strictly (RFC 8259: no comments, no trailing commas, valid UTF-8), also
/// rejecting duplicate keys and nesting deeper than kMaxJsonDepth. Errors read
/// "invalid JSON at line 3, column 7: ..." with pointer "", or, for a duplicate key, name its
/// pointer.
/// Text that is not UTF-8 is refused before parsing, naming the first bad byte and where it is;
/// a message never quotes a partial character (it stays valid UTF-8, so it can be sent back).
///
/// `maxValues` bounds the tree it builds (every number, string, array and object counts one): a
/// server passes its budget so that a message of tiny numbers cannot grow into a tree many times
/// its size; parsing stops at the first value past it, naming the open array or object with the
/// most members. Then, and only then, `partial` (when given) receives the tree read so far, so
/// that a server can still answer by the message's "seq" when it came first.
Result<nlohmann::json> parseJson(std::string_view text, std::size_t maxValues = SIZE_MAX,
                                 nlohmann::json* partial = nullptr);

/// The compact JSON text of `value`. Never throws: a string in it that is not valid UTF-8 (which
/// parseJson never produces, but a truncated name or a library's message might hold) has each
/// bad byte replaced by U+FFFD. Everything the server sends or stores is written by it, so no
/// input can make an encoder throw on a thread that cannot answer.
std::string dumpJson(const nlohmann::json& value);

/// `text` with every byte that is not part of a well-formed UTF-8 character (RFC 3629: no
/// overlong forms, no surrogates, nothing above U+10FFFF) replaced by U+FFFD.
std::string toValidUtf8(std::string_view text);

/// The document as JSON, with "v": kProtocolVersion. Uniform layers are written as fills.
nlohmann::json encodeDocument(const Document& doc);

/// Decodes and validates a document. Problems' pointers start at the document's root. Core's
/// validateDocument runs only when the JSON decoded without problems, so that a value that could
/// not be read never causes a second, misleading complaint.
Result<Document> decodeDocument(const nlohmann::json& json);

/// The op as {"kind": opKindName(op), ...fields}; empty std::optional fields are omitted.
nlohmann::json encodeOp(const Op& op);

/// Decodes an op (types and limits only; see validateOp for checks against a document).
/// Problems' pointers are relative to the op, as validateOp's are.
Result<Op> decodeOp(const nlohmann::json& json);

/// {"angles": [...], "points": [{"radius", "tangentLeft", "tangentRight"}, ...]}.
nlohmann::json encodeCurve(const PolarCurve& curve);

/// Inverse of encodeCurve (types only: the curve is not validated).
Result<PolarCurve> decodeCurve(const nlohmann::json& json);

/// {"rms", "max", "star_shaped", "coverage", "overlap", "iterations", "solve_ms", "samples",
///  "input_points", "converged", "dropped", "dropped_points", "jitter", "notes"}: the report's
/// fields in snake_case, as the CLI's output specification names them.
nlohmann::json encodeFitReport(const FitReport& report);

/// A stroke given as a JSON array of [x, y] pairs, at most kMaxStrokePoints of them.
Result<std::vector<Vec2>> decodeStroke(const nlohmann::json& json);

/// The JSON Schemas of what the codec reads and writes, as OpenAPI 3.0 Schema Objects keyed by
/// component name: "Document", "Op" (one of the op kinds, each a component such as
/// "SketchFitOp"), "PolarCurve", "Stroke", "FitReport" and the parts they share ("Scene",
/// "Camera", ...), referring to each other as "#/components/schemas/NAME". They are written from
/// the same field lists (schema.h) that decodeDocument, decodeOp and their encoders walk, so a
/// field cannot be renamed, added or made optional in one and not the other; /api/openapi.json
/// serves them (docs/protocol.md, "The schemas").
nlohmann::json wireSchemas();

}  // namespace glint::protocol
