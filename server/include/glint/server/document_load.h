// Rebuilding a document from the store: its newest snapshot at or below a version, then the log
// after it.
//
// A log row holds what its op did as data (its `effect`, core's effectOf: a sketch-fit's effect
// is the set-curves of the fitted curve, a brush stroke's the restore-tiles of the texels it
// painted), and loading applies the effects, never the commands: no fit and no rasterisation
// runs, so a load costs the same whatever the ops were, and gives the document the server
// acknowledged bit for bit even when a later build would fit or paint differently (core/fit.h
// options, Ceres versions). Rows written before effects were stored have none; for them alone
// the op is applied (and a sketch-fit among them is fitted again).
#pragma once

#include <cstdint>
#include <string>

#include "glint/core/document.h"
#include "glint/core/result.h"
#include "glint/server/store.h"

namespace glint::server {

/// The document `id` at `untilVersion` (UINT64_MAX: its newest), with the version of the
/// snapshot it started from in *snapshotVersion (when given). Problems name what could not be
/// read: a missing snapshot, an undecodable snapshot (its problems, prefixed
/// "(snapshot N)"), a log row that does not decode, does not apply or is out of sequence.
Result<Document> loadDocument(Store& store, const std::string& id, std::uint64_t untilVersion,
                              std::uint64_t* snapshotVersion = nullptr);

}  // namespace glint::server
