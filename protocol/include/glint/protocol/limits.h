// Every limit of the contract in one table (docs/protocol.md, "Limits"): what a document, an op,
// a message and a request may hold. Core's own bounds (a document's shape, an op's points) are
// named here from core's headers, not written again; the server's budgets are its defaults
// (server::Limits takes each from here), its REST and WebSocket checks read them, and
// GET /api/config and welcome.limits report them (tests/server/test_contract.py checks that the
// REST and WebSocket refusals happen at the values /api/config reports).
//
// Two pairs look alike and are two rules on purpose:
//   - strokes: a document file or a CLI fit may carry up to kMaxStrokePoints (1,000,000, core's
//     validation); a server takes at most kMaxServedStrokePoints (100,000) in one op or fit,
//     which bounds the fit a client can make a server run;
//   - picture sides: a served frame or still is at most kMaxFrameSide (2048) a side; the
//     renderer itself draws up to 8192 a side for `glint render` (renderer.cpp), which no
//     client can ask for.
#pragma once

#include <cstddef>
#include <cstdint>

#include "glint/core/document.h"
#include "glint/core/layer.h"
#include "glint/core/ops.h"
#include "glint/core/polar_curve.h"
#include "glint/core/types.h"

namespace glint::protocol::limits {

// ---- documents and ops (core's validation; decoding checks the same bounds) -----------------

/// Points of a stroke in a document file, a recipe or `glint fit` (core's kMaxStrokePoints).
inline constexpr std::size_t kMaxStrokePoints = glint::kMaxStrokePoints;
/// Points of a brush stroke (core's kMaxBrushPoints).
inline constexpr std::size_t kMaxBrushPoints = glint::kMaxBrushPoints;
/// Configurations of a highlight (core's kMaxConfigurations).
inline constexpr int kMaxConfigurations = glint::kMaxConfigurations;
/// Lights of a scene (core's kMaxLights).
inline constexpr int kMaxLights = glint::kMaxLights;
/// The side of a layer (core's kMaxLayerSize).
inline constexpr int kMaxLayerSize = glint::kMaxLayerSize;
/// Control points of a curve (core's kMaxControlPoints).
inline constexpr int kMaxControlPoints = glint::kMaxControlPoints;
/// Bytes of UTF-8 in a name: a document's, a configuration's, the list's (core's private
/// kMaxNameLength in core/src/checks.h; tests/protocol/limits_test.cpp ties the two).
inline constexpr std::size_t kMaxNameBytes = 128;

// ---- messages and requests (the server) -----------------------------------------------------

/// Points of one sketch-fit a server takes (WebSocket and REST ops, POST /api/fit).
inline constexpr std::size_t kMaxServedStrokePoints = 100'000;
/// Sides of a served frame (a WebSocket view) or still (REST render, pick).
inline constexpr int kMinFrameSide = 16;
inline constexpr int kMaxFrameSide = 2048;
/// Bytes of one WebSocket message.
inline constexpr std::size_t kMaxMessageBytes = std::size_t{16} << 20;
/// JSON values (numbers, strings, arrays, objects) in one message or REST body.
inline constexpr std::size_t kMaxJsonValues = 1'000'000;
/// Bytes of a REST body: most routes; POST /api/fit; an OBJ upload; rename, duplicate, pick.
inline constexpr std::size_t kMaxRestBodyBytes = std::size_t{32} << 20;
inline constexpr std::size_t kMaxFitBodyBytes = std::size_t{8} << 20;
inline constexpr std::size_t kMaxObjBytes = std::size_t{32} << 20;
inline constexpr std::size_t kMaxSmallBodyBytes = std::size_t{64} << 10;
/// Width and height of an uploaded image.
inline constexpr int kMaxImageSide = 4096;
/// Ops in one REST batch.
inline constexpr std::size_t kMaxBatchOps = 1000;
/// Entries of one page of GET /api/docs/{id}/ops.
inline constexpr std::uint64_t kMaxOpsPage = 10'000;
/// Webhooks registered on one document, and bytes of a hook's URL.
inline constexpr std::size_t kMaxWebhooks = 10;
inline constexpr std::size_t kMaxWebhookUrlBytes = 2048;
/// A document's layers: configurations x layerSize^2 texels.
inline constexpr std::int64_t kMaxLayerTexels = std::int64_t{4} << 20;
/// Bytes of a display name (hello, set-name) and of a REST op's `author`.
inline constexpr std::size_t kMaxDisplayNameBytes = 64;
/// Bytes of UTF-8 in the name of a named version ("approved for shot 12"), and the named
/// versions one document holds.
inline constexpr std::size_t kMaxVersionNameBytes = 128;
inline constexpr std::size_t kMaxNamedVersions = 1000;
/// Bytes of UTF-8 in a comment's text or a reply's (1 at least); the comments one document
/// holds (resolved ones count until deleted); the replies in one comment's thread.
inline constexpr std::size_t kMaxCommentBytes = 4000;
inline constexpr std::size_t kMaxComments = 1000;
inline constexpr std::size_t kMaxCommentReplies = 200;

static_assert(kMaxServedStrokePoints <= kMaxStrokePoints);
static_assert(kMaxLayerTexels >= std::int64_t{kMaxLayerSize} * kMaxLayerSize);

}  // namespace glint::protocol::limits
