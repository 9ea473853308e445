#include "glint/server/session.h"

#include <algorithm>
#include <chrono>
#include <type_traits>
#include <utility>

#include <nlohmann/json.hpp>

#include "glint/core/examples.h"
#include "glint/protocol/codec.h"
#include "glint/protocol/messages.h"
#include "glint/server/document_load.h"
#include "glint/server/frame_service.h"
#include "glint/server/tokens.h"

namespace glint::server {

namespace {

using nlohmann::json;

/// A whole document is written to the store every this many versions, so that loading one
/// replays at most this many ops.
constexpr std::uint64_t kSnapshotEvery = 200;
/// Undo depth per user, the memory all undo and redo lists of a document may hold (a whole-layer
/// op on 1024^2 layers keeps 12 MB for its inverse), and how much of the log is read back to
/// rebuild them.
constexpr std::size_t kMaxUndoDepth = 200;
constexpr std::size_t kMaxUndoBytes = 256u << 20;
constexpr std::size_t kUndoTailEntries = 2000;

std::int64_t nowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

OpOutcome failure(std::string code, std::vector<Problem> problems) {
  OpOutcome out;
  out.code = std::move(code);
  out.problems = std::move(problems);
  return out;
}

std::optional<Op> decodeStoredOp(const std::string& text) {
  Result<json> parsed = protocol::parseJson(text);
  if (!parsed) return std::nullopt;
  Result<Op> op = protocol::decodeOp(parsed.value());
  if (!op) return std::nullopt;
  return std::move(op.value());
}

/// Bytes an op's payload holds (its pixels, tiles, points), roughly.
std::size_t payloadBytes(const Op& op) {
  return std::visit(
      [](const auto& o) -> std::size_t {
        using T = std::decay_t<decltype(o)>;
        std::size_t bytes = sizeof(T);
        if constexpr (std::is_same_v<T, RestoreTilesOp>) {
          for (const LayerTile& t : o.tiles) bytes += t.texels.size() * sizeof(float);
        } else if constexpr (std::is_same_v<T, SetLayerOp>) {
          bytes += o.pixels.size() * sizeof(float);
        } else if constexpr (std::is_same_v<T, SetCurvesOp>) {
          for (const auto& points : o.points) bytes += points.size() * sizeof(ControlPoint);
          bytes += o.angles.size() * sizeof(double);
        } else if constexpr (std::is_same_v<T, SketchFitOp> || std::is_same_v<T, BrushStrokeOp>) {
          bytes += o.points.size() * sizeof(Vec2);
        } else if constexpr (std::is_same_v<T, AddConfigurationOp>) {
          if (o.source)
            bytes += o.source->color.size() * sizeof(ColorTexel) +
                     o.source->intensity.size() * sizeof(float);
        }
        return bytes;
      },
      op);
}

}  // namespace

Role roleOf(Grant grant) {
  switch (grant) {
    case Grant::Owner:
    case Grant::Edit:
      return Role::Edit;
    case Grant::View:
      return Role::View;
    case Grant::None:
      return Role::None;
  }
  return Role::None;
}

const char* roleName(Role role) {
  switch (role) {
    case Role::Edit:
      return "edit";
    case Role::View:
      return "view";
    case Role::None:
      return "none";
  }
  return "none";
}

std::vector<Problem> checkDocumentBudget(const Document& doc, const Limits& limits,
                                         int extraConfigurations) {
  const std::int64_t side = doc.highlight.layerSize;
  const std::int64_t configs =
      static_cast<std::int64_t>(doc.highlight.configs.size()) + extraConfigurations;
  const std::int64_t texels = configs * side * side;
  if (texels <= limits.maxLayerTexels) return {};
  const std::int64_t fit = side > 0 ? limits.maxLayerTexels / (side * side) : 0;
  return {{"/highlight/configs",
           std::to_string(configs) + " configurations of " + std::to_string(side) + "x" +
               std::to_string(side) + " layers are " + std::to_string(texels) +
               " texels; a document may hold at most " + std::to_string(limits.maxLayerTexels) +
               " (here " + std::to_string(fit) +
               " configurations: use a smaller layerSize for more)"}};
}

bool opChangesPixels(const Op& op) {
  return !std::holds_alternative<RenameConfigurationOp>(op) &&
         !std::holds_alternative<SelectConfigurationOp>(op);
}

// ---- Session ----------------------------------------------------------------------------------

Session::Session(DocumentRecord record, Document doc, const std::vector<LogEntry>& tail,
                 Store& store, FrameService* frames, Limits limits,
                 std::optional<std::uint64_t> lastSnapshotVersion)
    : record_(std::move(record)),
      doc_(std::move(doc)),
      snapshot_(std::make_shared<const Document>(doc_)),
      store_(store),
      frames_(frames),
      lastSnapshotVersion_(lastSnapshotVersion.value_or(doc_.version)),
      limits_(limits) {
  rebuildUndo(tail);
}

void Session::rebuildUndo(const std::vector<LogEntry>& tail) {
  // Replays the bookkeeping (not the document) of the log's end: ops push onto their author's
  // undo list, undos move the top to the redo list, redos move it back; a replace ends them all.
  for (const LogEntry& e : tail) {
    if (e.kind == LogKind::Replace) {
      clearUndoLocked();
      continue;
    }
    std::optional<Op> op = decodeStoredOp(e.op);
    std::optional<Op> inverse = decodeStoredOp(e.inverse);
    if (!op || !inverse) continue;
    touches_.push_back({e.version, e.author, footprintOf(*op, *inverse)});
    auto& done = done_[e.author];
    auto& undone = undone_[e.author];
    auto pop = [&](std::vector<UndoEntry>& list) {
      if (list.empty()) return;
      undoBytes_ -= list.back().bytes;
      list.pop_back();
    };
    if (e.kind == LogKind::Op) {
      for (const UndoEntry& u : undone) undoBytes_ -= u.bytes;
      undone.clear();
      pushUndoLocked(done, e.version, *op, std::move(*inverse));
    } else if (e.kind == LogKind::Undo) {
      pop(done);
      pushUndoLocked(undone, e.version, *op, std::move(*inverse));
    } else if (e.kind == LogKind::Redo) {
      pop(undone);
      pushUndoLocked(done, e.version, *op, std::move(*inverse));
    }
  }
}

void Session::pushUndoLocked(std::vector<UndoEntry>& list, std::uint64_t version, const Op& op,
                             Op inverse) {
  UndoEntry entry{version, footprintOf(op, inverse), std::move(inverse), 0};
  entry.bytes = payloadBytes(entry.inverse);
  undoBytes_ += entry.bytes;
  list.push_back(std::move(entry));
  if (list.size() > kMaxUndoDepth) {
    undoBytes_ -= list.front().bytes;
    list.erase(list.begin());
  }
  while (undoBytes_ > kMaxUndoBytes) {
    // The oldest entry of any list goes first (each list is ordered by version).
    std::vector<UndoEntry>* oldest = nullptr;
    for (auto* lists : {&done_, &undone_})
      for (auto& [author, l] : *lists)
        if (!l.empty() && (!oldest || l.front().version < oldest->front().version)) oldest = &l;
    if (!oldest || (oldest == &list && list.size() == 1)) break;  // keep the newest entry
    undoBytes_ -= oldest->front().bytes;
    oldest->erase(oldest->begin());
  }
}

void Session::clearRedoLocked(const std::string& author) {
  auto& undone = undone_[author];
  for (const UndoEntry& u : undone) undoBytes_ -= u.bytes;
  undone.clear();
}

void Session::clearUndoLocked() {
  done_.clear();
  undone_.clear();
  touches_.clear();
  undoBytes_ = 0;
}

DocumentRecord Session::record() const {
  std::lock_guard lock(mutex_);
  DocumentRecord r = record_;
  r.version = doc_.version;
  return r;
}

Grant Session::grantFor(const std::string& token, const std::string& owner) const {
  std::lock_guard lock(mutex_);
  // Every comparison runs, whichever matches, so timing says nothing about which token it was.
  const bool edit = constantTimeEqual(token, record_.editToken);
  const bool isOwner = constantTimeEqual(token, owner);
  const bool view = constantTimeEqual(token, record_.viewToken);
  if (isOwner) return Grant::Owner;
  if (edit) return Grant::Edit;
  if (view) return Grant::View;
  return Grant::None;
}

Role Session::roleFor(const std::string& token, const std::string& owner) const {
  return roleOf(grantFor(token, owner));
}

Result<std::string> Session::rotateToken(Grant which) {
  if (which != Grant::Edit && which != Grant::View)
    return Problem{"/token", "only a document's edit or view token can be replaced"};
  std::lock_guard lock(mutex_);
  const std::string fresh = randomToken();
  const std::string edit = which == Grant::Edit ? fresh : record_.editToken;
  const std::string view = which == Grant::View ? fresh : record_.viewToken;
  if (Result<bool> stored = store_.setTokens(record_.id, edit, view); !stored)
    return stored.problems();
  record_.editToken = edit;
  record_.viewToken = view;
  for (auto& [id, c] : clients_)
    if (c.grant == which)
      c.sink->close(
          kTokenRevokedCloseCode,
          std::string("the ") + (which == Grant::Edit ? "edit" : "view") + " link was revoked");
  return fresh;
}

std::shared_ptr<const Document> Session::snapshot() const {
  std::lock_guard lock(mutex_);
  return snapshot_;
}

Result<std::string> Session::join(std::int64_t clientId, const std::string& name, Role role,
                                  std::shared_ptr<ClientSink> sink, int maxClients,
                                  const json& welcomeExtra, Grant grant) {
  std::lock_guard lock(mutex_);
  if (static_cast<int>(clients_.size()) >= maxClients)
    return Problem{"", "this document already has " + std::to_string(clients_.size()) +
                           " clients, the most it takes"};
  json others = json::array();
  for (const auto& [id, c] : clients_) {
    json entry = {{"client", id}, {"name", c.name}, {"role", roleName(c.role)}};
    if (c.following) entry["following"] = *c.following;
    others.push_back(std::move(entry));
  }
  clients_[clientId] = ClientEntry{clientId, name, role, sink, std::nullopt, grant};
  broadcastLocked(
      protocol::dumpJson(
          json{{"type", "joined"}, {"client", clientId}, {"name", name}, {"role", roleName(role)}}),
      clientId);
  if (frames_) frames_->attach(clientId, record_.id, snapshot_, sink);
  json welcome = {{"type", "welcome"},
                  {"protocol", protocol::kProtocolVersion},
                  {"client", clientId},
                  {"role", roleName(role)},
                  {"document", protocol::encodeDocument(doc_)},
                  {"version", doc_.version},
                  {"clients", std::move(others)}};
  welcome.update(welcomeExtra);
  return protocol::dumpJson(welcome);
}

void Session::leave(std::int64_t clientId) {
  std::lock_guard lock(mutex_);
  auto it = clients_.find(clientId);
  if (it == clients_.end()) return;
  const std::string name = it->second.name;
  clients_.erase(it);
  for (auto& [id, c] : clients_)
    if (c.following == clientId) c.following.reset();
  if (frames_) frames_->detach(clientId);
  broadcastLocked(protocol::dumpJson(json{{"type", "left"}, {"client", clientId}, {"name", name}}),
                  -1);
}

void Session::closeAll(int code, const std::string& reason) {
  std::lock_guard lock(mutex_);
  for (auto& [id, c] : clients_) c.sink->close(code, reason);
}

bool Session::hasClient(std::int64_t clientId) const {
  std::lock_guard lock(mutex_);
  return clients_.count(clientId) > 0;
}

std::size_t Session::clientCount() const {
  std::lock_guard lock(mutex_);
  return clients_.size();
}

void Session::setFollowing(std::int64_t clientId, std::optional<std::int64_t> target) {
  std::lock_guard lock(mutex_);
  auto it = clients_.find(clientId);
  if (it != clients_.end()) it->second.following = target;
}

void Session::presence(std::int64_t clientId, const json& fields) {
  std::lock_guard lock(mutex_);
  auto it = clients_.find(clientId);
  if (it == clients_.end()) return;
  json message = fields;
  message["type"] = "presence";
  message["client"] = clientId;
  message["name"] = it->second.name;
  broadcastLocked(protocol::dumpJson(message), clientId);
}

void Session::broadcastLocked(const std::string& message, std::int64_t except) {
  auto shared = std::make_shared<const std::string>(message);
  for (auto& [id, c] : clients_)
    if (id != except) c.sink->sendText(shared);
}

std::vector<Problem> Session::budgetLocked(const Op& op) const {
  // The one op that grows a document's memory.
  if (!std::holds_alternative<AddConfigurationOp>(op)) return {};
  return checkDocumentBudget(doc_, limits_, 1);
}

Result<AppliedOp> Session::applyLocked(const Op& op) {
  // Undo and redo come here directly: an undone removal must fit the budget too.
  if (std::vector<Problem> over = budgetLocked(op); !over.empty()) return over;
  return applyOp(doc_, op);
}

void Session::publishLocked(std::int64_t clientId, std::int64_t seq, const std::string& author,
                            const Op& op, const Op& inverse, const Op& effect,
                            std::uint64_t version, bool isUndo,
                            const std::optional<FitReport>& fit) {
  touches_.push_back({version, author, footprintOf(op, inverse)});
  if (touches_.size() > kUndoTailEntries) touches_.erase(touches_.begin());
  // The copy made for rendering ahead is this very document (nothing changed doc_ since).
  snapshot_ = pending_ ? std::move(pending_) : std::make_shared<const Document>(doc_);
  pending_.reset();
  json broadcast = {
      {"type", "op"},       {"author", clientId},           {"name", author},
      {"version", version}, {"op", protocol::encodeOp(op)}, {"effect", protocol::encodeOp(effect)},
      {"undo", isUndo}};
  if (auto sender = clients_.find(clientId); sender != clients_.end()) {
    json ack = {
        {"type", "ack"}, {"seq", seq}, {"version", version}, {"effect", broadcast["effect"]}};
    if (fit) ack["fit"] = protocol::encodeFitReport(*fit);
    sender->second.sink->sendText(std::make_shared<const std::string>(protocol::dumpJson(ack)));
  }
  broadcastLocked(protocol::dumpJson(broadcast), clientId);
  if (frames_) frames_->documentChanged(record_.id, snapshot_, opChangesPixels(op));
  maybeSnapshotLocked();
}

void Session::renderAheadLocked(const Op& op) {
  if (!frames_ || !opChangesPixels(op)) return;
  pending_ = std::make_shared<const Document>(doc_);
  frames_->documentPending(record_.id, pending_);
}

void Session::cancelRenderAheadLocked() {
  if (!pending_) return;
  pending_.reset();
  if (frames_) frames_->documentChanged(record_.id, snapshot_, true);
}

void Session::maybeSnapshotLocked() {
  if (doc_.version - lastSnapshotVersion_ < kSnapshotEvery) return;
  // A failed snapshot loses nothing (the log has every op); the next op tries again.
  if (store_.writeSnapshot(record_.id,
                           {doc_.version, protocol::dumpJson(protocol::encodeDocument(doc_))}))
    lastSnapshotVersion_ = doc_.version;
}

OpOutcome Session::apply(std::int64_t clientId, const std::string& author, std::int64_t seq,
                         Role role, const Op& op) {
  if (role != Role::Edit)
    return failure("read-only", {{"", "this client may view the document but not edit it"}});
  std::lock_guard lock(mutex_);
  const std::uint64_t before = doc_.version;
  if (std::vector<Problem> over = budgetLocked(op); !over.empty())
    return failure("too-large", prefixed(over, "/op"));
  Result<AppliedOp> applied = applyLocked(op);
  if (!applied) return failure("invalid-op", prefixed(applied.problems(), "/op"));
  renderAheadLocked(op);
  LogEntry entry{doc_.version,
                 author,
                 seq,
                 LogKind::Op,
                 protocol::dumpJson(protocol::encodeOp(op)),
                 protocol::dumpJson(protocol::encodeOp(applied->inverse)),
                 nowMs()};
  if (Result<bool> committed = store_.appendLog(record_.id, {entry}); !committed) {
    // Not durable, so it never happened: restore the document exactly and say why.
    applyOp(doc_, applied->inverse);
    doc_.version = before;
    cancelRenderAheadLocked();
    return failure("storage", committed.problems());
  }
  clearRedoLocked(author);
  pushUndoLocked(done_[author], doc_.version, op, applied->inverse);
  Op effect = effectOf(doc_, op, applied->inverse);
  publishLocked(clientId, seq, author, op, applied->inverse, effect, doc_.version, false,
                applied->fit);
  OpOutcome out;
  out.ok = true;
  out.version = doc_.version;
  out.fit = applied->fit;
  out.effect = std::move(effect);
  return out;
}

Session::BatchOutcome Session::applyBatch(const std::string& author, const std::vector<Op>& ops) {
  BatchOutcome out;
  std::lock_guard lock(mutex_);
  const std::uint64_t before = doc_.version;
  std::vector<Op> inverses;
  std::vector<Op> effects;  // each read from the document right after its op
  std::vector<LogEntry> entries;
  auto rollBack = [&] {
    for (auto it = inverses.rbegin(); it != inverses.rend(); ++it) applyOp(doc_, *it);
    doc_.version = before;
  };
  for (std::size_t i = 0; i < ops.size(); ++i) {
    if (std::vector<Problem> over = budgetLocked(ops[i]); !over.empty()) {
      rollBack();
      out.code = "too-large";
      out.problems = prefixed(over, "/ops/" + std::to_string(i));
      return out;
    }
    Result<AppliedOp> applied = applyLocked(ops[i]);
    if (!applied) {
      rollBack();
      out.code = "invalid-op";
      out.problems = prefixed(applied.problems(), "/ops/" + std::to_string(i));
      return out;
    }
    entries.push_back({doc_.version, author, -1, LogKind::Op,
                       protocol::dumpJson(protocol::encodeOp(ops[i])),
                       protocol::dumpJson(protocol::encodeOp(applied->inverse)), nowMs()});
    out.versions.push_back(doc_.version);
    out.fits.push_back(applied->fit);
    effects.push_back(effectOf(doc_, ops[i], applied->inverse));
    inverses.push_back(std::move(applied->inverse));
  }
  if (Result<bool> committed = store_.appendLog(record_.id, entries); !committed) {
    rollBack();
    out.versions.clear();
    out.fits.clear();
    out.code = "storage";
    out.problems = committed.problems();
    return out;
  }
  // Publish each op as if it had come alone, with the document as it was after it: the snapshot
  // of the last one serves for all (clients apply the ops themselves).
  for (std::size_t i = 0; i < ops.size(); ++i) {
    clearRedoLocked(author);
    pushUndoLocked(done_[author], out.versions[i], ops[i], inverses[i]);
    publishLocked(-1, -1, author, ops[i], inverses[i], effects[i], out.versions[i], false,
                  out.fits[i]);
  }
  out.ok = true;
  return out;
}

OpOutcome Session::undo(std::int64_t clientId, const std::string& author, std::int64_t seq,
                        Role role, bool redo) {
  if (role != Role::Edit)
    return failure("read-only", {{"", "this client may view the document but not edit it"}});
  std::lock_guard lock(mutex_);
  auto& from = redo ? undone_[author] : done_[author];
  auto& to = redo ? done_[author] : undone_[author];
  if (from.empty())
    return failure(redo ? "nothing-to-redo" : "nothing-to-undo",
                   {{"", std::string("you have no op to ") + (redo ? "redo" : "undo")}});
  const UndoEntry& last = from.back();
  // Refuse when someone else changed the same part since: applying the saved inverse would
  // silently throw their work away.
  for (const Touch& t : touches_) {
    if (t.version <= last.version || t.author == author) continue;
    if (t.footprint.overlaps(last.footprint))
      return failure("conflict", {{"", std::string("cannot ") + (redo ? "redo" : "undo") +
                                           ": your op at version " + std::to_string(last.version) +
                                           " touched what " + t.author + " changed at version " +
                                           std::to_string(t.version)}});
  }
  const std::uint64_t before = doc_.version;
  Result<AppliedOp> applied = applyLocked(last.inverse);
  if (!applied) return failure("conflict", prefixed(applied.problems(), "/op"));
  renderAheadLocked(last.inverse);
  LogEntry entry{doc_.version,
                 author,
                 seq,
                 redo ? LogKind::Redo : LogKind::Undo,
                 protocol::dumpJson(protocol::encodeOp(last.inverse)),
                 protocol::dumpJson(protocol::encodeOp(applied->inverse)),
                 nowMs()};
  if (Result<bool> committed = store_.appendLog(record_.id, {entry}); !committed) {
    applyOp(doc_, applied->inverse);
    doc_.version = before;
    cancelRenderAheadLocked();
    return failure("storage", committed.problems());
  }
  const Op inverse = last.inverse;
  undoBytes_ -= last.bytes;
  from.pop_back();
  pushUndoLocked(to, doc_.version, inverse, applied->inverse);
  Op effect = effectOf(doc_, inverse, applied->inverse);
  publishLocked(clientId, seq, author, inverse, applied->inverse, effect, doc_.version, true,
                std::nullopt);
  OpOutcome out;
  out.ok = true;
  out.version = doc_.version;
  out.effect = std::move(effect);
  return out;
}

OpOutcome Session::replace(Document doc, const std::string& author) {
  if (std::vector<Problem> over = checkDocumentBudget(doc, limits_); !over.empty())
    return failure("too-large", prefixed(over, "/document"));
  std::lock_guard lock(mutex_);
  doc.version = doc_.version + 1;
  const std::string encoded = protocol::dumpJson(protocol::encodeDocument(doc));
  LogEntry entry{doc.version, author, -1, LogKind::Replace, encoded, "", nowMs()};
  if (Result<bool> committed = store_.appendLog(record_.id, {entry}); !committed)
    return failure("storage", committed.problems());
  if (store_.writeSnapshot(record_.id, {doc.version, encoded})) lastSnapshotVersion_ = doc.version;
  doc_ = std::move(doc);
  clearUndoLocked();
  snapshot_ = std::make_shared<const Document>(doc_);
  broadcastLocked(protocol::dumpJson(json{{"type", "document"},
                                          {"document", protocol::encodeDocument(doc_)},
                                          {"version", doc_.version},
                                          {"reason", "replaced by " + author}}),
                  -1);
  if (frames_) frames_->documentChanged(record_.id, snapshot_, true);
  OpOutcome out;
  out.ok = true;
  out.version = doc_.version;
  return out;
}

Result<bool> Session::rename(const std::string& name) {
  std::lock_guard lock(mutex_);
  Result<bool> done = store_.renameDocument(record_.id, name);
  if (done) record_.name = name;
  return done;
}

// ---- Hub --------------------------------------------------------------------------------------

Hub::Hub(Store& store, FrameService* frames, Limits limits, std::string ownerToken)
    : store_(store), frames_(frames), limits_(limits), owner_(std::move(ownerToken)) {}

std::int64_t Hub::nextClientId() {
  std::lock_guard lock(mutex_);
  return nextClient_++;
}

void Hub::registerMesh(const std::string& name) {
  std::lock_guard lock(meshMutex_);
  meshes_.insert(name);
}

bool Hub::hasMesh(const std::string& name) const {
  std::lock_guard lock(meshMutex_);
  return meshes_.count(name) > 0;
}

std::vector<Problem> Hub::checkOpLimits(const Op& op) const {
  if (const auto* sketch = std::get_if<SketchFitOp>(&op);
      sketch && sketch->points.size() > limits_.maxStrokePoints)
    return {{"/points", "must hold at most " + std::to_string(limits_.maxStrokePoints) +
                            " points, not " + std::to_string(sketch->points.size())}};
  if (const auto* mesh = std::get_if<SetMeshOp>(&op); mesh && !hasMesh(mesh->mesh))
    return {{"/mesh", "no mesh called '" + mesh->mesh +
                          "'; sphere, torus, vase, plane or an uploaded obj-N"}};
  return {};
}

Result<Document> Hub::load(const std::string& id, std::uint64_t untilVersion,
                           std::uint64_t* snapshotVersion) {
  return loadDocument(store_, id, untilVersion, snapshotVersion);
}

Result<std::shared_ptr<Session>> Hub::open(const std::string& id) {
  std::lock_guard lock(mutex_);
  if (auto it = sessions_.find(id); it != sessions_.end()) return it->second;
  std::optional<DocumentRecord> record = store_.findDocument(id);
  if (!record) return Problem{"", "not-found"};
  std::uint64_t snapshotVersion = 0;
  Result<Document> doc = load(id, UINT64_MAX, &snapshotVersion);
  if (!doc) return doc.problems();
  const std::uint64_t version = doc->version;
  std::vector<LogEntry> tail =
      store_.log(id, version > kUndoTailEntries ? version - kUndoTailEntries : 0, version);
  auto session = std::make_shared<Session>(*record, std::move(doc.value()), tail, store_, frames_,
                                           limits_, snapshotVersion);
  sessions_[id] = session;
  return session;
}

Result<DocumentRecord> Hub::create(const std::string& name, Document doc,
                                   std::optional<std::string> id) {
  DocumentRecord record;
  record.id = id ? *id : randomId();
  record.name = name;
  record.editToken = randomToken();
  record.viewToken = randomToken();
  record.version = doc.version;
  record.createdMs = record.updatedMs = nowMs();  // as the store records them
  doc.name = name;
  if (std::vector<Problem> over = checkDocumentBudget(doc, limits_); !over.empty())
    return prefixed(over, "/document");
  Result<bool> created =
      store_.createDocument(record, protocol::dumpJson(protocol::encodeDocument(doc)));
  if (!created) return created.problems();
  return record;
}

Result<bool> Hub::remove(const std::string& id) {
  std::shared_ptr<Session> session;
  {
    std::lock_guard lock(mutex_);
    if (auto it = sessions_.find(id); it != sessions_.end()) {
      session = it->second;
      sessions_.erase(it);
    }
  }
  Result<bool> removed = store_.deleteDocument(id);
  if (session) session->closeAll(4004, "the document was deleted");
  return removed;
}

Result<int> Hub::seedExamples() {
  if (!store_.listDocuments().empty()) return 0;
  int created = 0;
  for (const std::string& id : exampleIds()) {
    std::optional<ExampleRecipe> recipe = exampleRecipe(id);
    if (!recipe) continue;
    Result<Document> doc = buildRecipe(*recipe);
    if (!doc) return doc.problems();
    doc->version = 0;
    const std::string name = doc->name;
    Result<DocumentRecord> made = create(name, std::move(doc.value()), id);
    if (!made) return made.problems();
    ++created;
  }
  return created;
}

Result<Document> Hub::documentAt(const std::string& id, std::uint64_t version) {
  std::optional<DocumentRecord> record = store_.findDocument(id);
  if (!record) return Problem{"", "not-found"};
  if (version > record->version)
    return Problem{"/version", "the document is at version " + std::to_string(record->version)};
  return load(id, version);
}

}  // namespace glint::server
