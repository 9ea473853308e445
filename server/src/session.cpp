#include "glint/server/session.h"

#include <algorithm>
#include <chrono>
#include <thread>
#include <type_traits>
#include <utility>

#include <nlohmann/json.hpp>

#include "glint/core/examples.h"
#include "glint/protocol/codec.h"
#include "glint/protocol/messages.h"
#include "glint/protocol/server_messages.h"
#include "glint/server/document_load.h"
#include "glint/server/frame_service.h"
#include "glint/server/tokens.h"
#include "unexpected.h"

namespace glint::server {

namespace {

using nlohmann::json;

/// A whole document is written to the store every this many versions, so that loading one
/// replays at most this many ops.
constexpr std::uint64_t kSnapshotEvery = 200;
/// Undo depth per author; the memory the inverses held by all undo and redo lists of a document
/// may take (past it the oldest go back to the store, their entries stay: a whole-layer op on
/// 1024^2 layers keeps 12 MB); how much of the log's metadata rebuilds the lists on load.
constexpr std::size_t kMaxUndoDepth = 200;
constexpr std::size_t kMaxUndoBytes = 64u << 20;
constexpr std::size_t kUndoTailEntries = 2000;
/// Ops committed together at most (one transaction, one fsync), and mailbox rounds an actor
/// runs before it gives its pool thread to other documents.
constexpr std::size_t kMaxGroupedOps = 64;
constexpr int kDrainRounds = 16;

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

/// What an applied op set, as plain data (core's effectOf), exactly as the document now holds it:
/// a key is stored normalised (and an added configuration's key with it), so its effect carries
/// the stored key, not the one sent; a mirror that applies effects then holds what the server
/// holds, bit for bit.
Op storedEffect(const Document& after, const Op& op, const Op& inverse) {
  Op effect = effectOf(after, op, inverse);
  if (auto* key = std::get_if<SetKeyDirectionOp>(&effect)) {
    key->key = after.highlight.configs[key->config].key;
  } else if (auto* add = std::get_if<AddConfigurationOp>(&effect); add && add->source) {
    if (const auto* remove = std::get_if<RemoveConfigurationOp>(&inverse)) {
      add->index = remove->index;
      add->source = after.highlight.configs[remove->index];
    }
  }
  return effect;
}

/// The reject message of a refused op, undo or redo (docs/protocol.md).
protocol::RejectMessage rejectOf(std::int64_t seq, const OpOutcome& out) {
  const Problem p = out.problems.empty() ? Problem{"", out.code} : out.problems.front();
  return {seq, out.code, p.message, p.pointer};
}

protocol::ClientRole clientRoleOf(Role role) {
  return role == Role::Edit ? protocol::ClientRole::Edit : protocol::ClientRole::View;
}

std::optional<Op> decodeStoredOp(const std::string& text) {
  Result<json> parsed = protocol::parseJson(text);
  if (!parsed) return std::nullopt;
  Result<Op> op = protocol::decodeOp(parsed.value());
  if (!op) return std::nullopt;
  return std::move(op.value());
}

/// A footprint as the log keeps it (the `footprint` column), with the version an undo or redo
/// consumed: {"parts", "configs": [[config, parts]], "layers": [[config, 0|1, [tile]]],
/// "undoes"}.
std::string footprintText(const Footprint& f, std::optional<std::uint64_t> undoes,
                          std::optional<std::uint64_t> amends = std::nullopt) {
  json configs = json::array();
  for (const Footprint::ConfigField& c : f.configFields) configs.push_back({c.config, c.parts});
  json layers = json::array();
  for (const Footprint::LayerTiles& l : f.layers)
    layers.push_back({l.config, l.layer == LayerKind::Color ? 0 : 1, l.tiles});
  json out = {{"parts", f.parts}, {"configs", std::move(configs)}, {"layers", std::move(layers)}};
  if (undoes) out["undoes"] = *undoes;
  // A drag's later op: its author's undo entry ending with the drag's first op (the log row
  // `amends`) takes it in, so a reload keeps the drag one undo step.
  if (amends) out["amends"] = *amends;
  return protocol::dumpJson(out);
}

struct StoredFootprint {
  std::optional<Footprint> footprint;  ///< unset: the row has none (written before they were)
  std::optional<std::uint64_t> undoes;
  std::optional<std::uint64_t> amends;
};

StoredFootprint readFootprint(const std::string& text) {
  StoredFootprint out;
  if (text.empty()) return out;
  Result<json> parsed = protocol::parseJson(text);
  if (!parsed || !parsed.value().is_object()) return out;
  const json& j = parsed.value();
  try {
    if (j.contains("undoes")) out.undoes = j.at("undoes").get<std::uint64_t>();
    if (j.contains("amends")) out.amends = j.at("amends").get<std::uint64_t>();
    if (!j.contains("parts")) return out;
    Footprint f;
    f.parts = j.at("parts").get<std::uint32_t>();
    for (const json& c : j.at("configs"))
      f.configFields.push_back({c.at(0).get<int>(), c.at(1).get<std::uint32_t>()});
    for (const json& l : j.at("layers"))
      f.layers.push_back({l.at(0).get<int>(),
                          l.at(1).get<int>() == 0 ? LayerKind::Color : LayerKind::Intensity,
                          l.at(2).get<std::vector<std::uint32_t>>()});
    out.footprint = std::move(f);
  } catch (const json::exception&) {
    out.footprint.reset();  // unreadable: treated as a row without one
  }
  return out;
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
        } else if constexpr (std::is_same_v<T, SetDocumentOp>) {
          for (const Configuration& c : o.highlight.configs)
            bytes += c.color.size() * sizeof(ColorTexel) + c.intensity.size() * sizeof(float) +
                     c.points.size() * sizeof(ControlPoint);
          bytes += o.description.size();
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

// ---- Session: what any thread may ask ---------------------------------------------------------

Session::Session(DocumentRecord record, Document doc, const std::vector<LogEntry>& tail,
                 Store& store, DocumentListener* listener, TaskRunner& runner, Limits limits,
                 std::optional<std::uint64_t> lastSnapshotVersion, TaskRunner* heavyRunner)
    : id_(record.id),
      store_(store),
      listener_(listener),
      runner_(runner),
      heavyRunner_(heavyRunner ? *heavyRunner : runner),
      limits_(limits),
      record_(std::move(record)),
      snapshot_(std::make_shared<const Document>(doc)),
      doc_(std::move(doc)),
      lastSnapshotVersion_(lastSnapshotVersion.value_or(doc_.version)) {
  rebuildUndo(tail);
}

DocumentRecord Session::record() const {
  std::lock_guard lock(stateMutex_);
  DocumentRecord r = record_;
  r.version = snapshot_->version;
  return r;
}

Grant Session::grantFor(const std::string& token, const std::string& owner) const {
  std::string edit, view;
  {
    std::lock_guard lock(stateMutex_);
    edit = record_.editToken;
    view = record_.viewToken;
  }
  // Every comparison runs, whichever matches, so timing says nothing about which token it was.
  const bool isEdit = constantTimeEqual(token, edit);
  const bool isOwner = constantTimeEqual(token, owner);
  const bool isView = constantTimeEqual(token, view);
  if (isOwner) return Grant::Owner;
  if (isEdit) return Grant::Edit;
  if (isView) return Grant::View;
  return Grant::None;
}

Role Session::roleFor(const std::string& token, const std::string& owner) const {
  return roleOf(grantFor(token, owner));
}

std::shared_ptr<const Document> Session::snapshot() const {
  std::lock_guard lock(stateMutex_);
  return snapshot_;
}

void Session::setSnapshot(std::shared_ptr<const Document> doc) {
  std::lock_guard lock(stateMutex_);
  snapshot_ = std::move(doc);
}

std::chrono::steady_clock::time_point Session::lastActive() const {
  std::lock_guard lock(mailboxMutex_);
  return lastActive_;
}

bool Session::quiet() const {
  std::lock_guard lock(mailboxMutex_);
  return mailbox_.empty() && !scheduled_;
}

// ---- the mailbox ------------------------------------------------------------------------------

void Session::post(Lane lane, std::function<void()> command) {
  {
    std::lock_guard lock(mailboxMutex_);
    mailbox_.push_back({lane, std::move(command)});
    if (scheduled_) return;
    scheduled_ = true;
  }
  schedule(lane);
}

void Session::schedule(Lane lane) {
  (lane == Lane::Heavy ? heavyRunner_ : runner_).post([self = shared_from_this(), lane] {
    self->drain(lane);
  });
}

void Session::drain(Lane lane) {
  // Rounds of what the mailbox holds at its front for this lane: ops of one round are committed
  // together. After kDrainRounds the actor yields its thread to other documents and queues itself
  // again; when the next command is the other lane's, the actor moves to that lane's pool.
  for (int round = 0;; ++round) {
    std::vector<Command> commands;
    {
      std::lock_guard lock(mailboxMutex_);
      lastActive_ = std::chrono::steady_clock::now();
      if (mailbox_.empty()) {
        scheduled_ = false;
        return;
      }
      if (round == kDrainRounds) break;
      while (!mailbox_.empty() && mailbox_.front().lane == lane) {
        commands.push_back(std::move(mailbox_.front()));
        mailbox_.pop_front();
      }
    }
    if (commands.empty()) {
      schedule(lane == Lane::Heavy ? Lane::Normal : Lane::Heavy);
      return;
    }
    for (Command& command : commands) {
      try {
        command.run();
      } catch (...) {
        logUnexpected("a document actor's command");
      }
    }
    try {
      flush();
    } catch (...) {
      logUnexpected("a document actor's commit");
      staged_.clear();
    }
  }
  schedule(lane);
}

// ---- commands ---------------------------------------------------------------------------------

void Session::postJoin(JoinRequest request, std::function<void(Result<bool>)> done) {
  post([this, request = std::move(request), done = std::move(done)] {
    flush();
    if (static_cast<int>(clients_.size()) >= request.maxClients)
      return done(Problem{"", "this document already has " + std::to_string(clients_.size()) +
                                  " clients, the most it takes"});
    protocol::WelcomeMessage welcome;
    welcome.client = request.clientId;
    welcome.role = clientRoleOf(request.role);
    welcome.document = doc_;
    welcome.version = doc_.version;
    welcome.selected = doc_.highlight.selected;
    for (const auto& [id, c] : clients_)
      welcome.clients.push_back(
          {id, c.author.name, clientRoleOf(c.role), c.following, c.author.id, c.selected});
    welcome.limits = request.limits;
    welcome.author = request.identity;
    welcome.presenter = presenter_;
    // The welcome goes first: every op after it reaches this client after it.
    request.sink->sendText(
        std::make_shared<const std::string>(protocol::encodeServerMessage(welcome)));
    broadcast(protocol::JoinedMessage{request.clientId, request.author.name,
                                      clientRoleOf(request.role), request.author.id},
              request.clientId);
    clients_[request.clientId] =
        ClientEntry{request.clientId, request.author, request.role, request.sink,
                    std::nullopt,     request.grant,  std::nullopt};
    clientCount_ = clients_.size();
    notify(events::ClientJoined{request.clientId, request.sink, snapshot()});
    done(true);
  });
}

void Session::postLeave(std::int64_t clientId) {
  post([this, clientId] {
    auto it = clients_.find(clientId);
    if (it == clients_.end()) return;
    const ClientEntry gone = std::move(it->second);
    clients_.erase(it);
    clientCount_ = clients_.size();
    for (auto& [id, c] : clients_)
      if (c.following == clientId) c.following.reset();
    notify(events::ClientLeft{clientId});
    broadcast(protocol::LeftMessage{clientId, gone.author.name, clientRoleOf(gone.role)}, -1);
    // A presenter who leaves ends the presentation (their reconnect is a new client, who
    // presents again by asking).
    if (presenter_ == clientId) {
      presenter_.reset();
      broadcast(protocol::PresenterMessage{}, -1);
    }
  });
}

void Session::postOp(std::int64_t clientId, std::int64_t seq, Op op,
                     std::optional<std::string> drag) {
  const Lane lane = laneFor(payloadBytes(op));
  post(lane, [this, clientId, seq, op = std::move(op), drag = std::move(drag)] {
    auto it = clients_.find(clientId);
    if (it == clients_.end()) return;  // it left before its op's turn: nobody to answer
    const ClientEntry& c = it->second;
    stageOp(clientId, seq, c.author, c.role, op, nullptr, drag);
  });
}

void Session::postUndo(std::int64_t clientId, std::int64_t seq, bool redo) {
  post([this, clientId, seq, redo] {
    auto it = clients_.find(clientId);
    if (it == clients_.end()) return;
    const ClientEntry c = it->second;
    stageUndo(clientId, seq, c.author, c.role, redo, nullptr);
  });
}

void Session::postRestore(std::int64_t clientId, std::int64_t seq, std::uint64_t version) {
  post(Lane::Heavy, [this, clientId, seq, version] {
    auto it = clients_.find(clientId);
    if (it == clients_.end()) return;
    const ClientEntry c = it->second;
    flush();  // the version asked for may be one still staged
    auto refuse = [&](OpOutcome outcome) {
      staged_.push_back(Refusal{clientId, seq, std::move(outcome), nullptr});
    };
    if (lost_) return refuse(failure(kMoved, {{"", "this document moved to another server"}}));
    if (c.role != Role::Edit)
      return refuse(
          failure("read-only", {{"", "this client may view the document but not edit it"}}));
    if (version > doc_.version)
      return refuse(failure(kNotFound, {{"/version", "no version " + std::to_string(version) +
                                                         ": the document is at version " +
                                                         std::to_string(doc_.version)}}));
    Result<Document> at = loadDocument(store_, id_, version);
    if (!at) return refuse(failure("storage", at.problems()));
    stageOp(
        clientId, seq, c.author, c.role,
        SetDocumentOp{std::move(at->description), std::move(at->scene), std::move(at->highlight)},
        nullptr);
  });
}

void Session::postPresence(std::int64_t clientId, protocol::PeerPresenceMessage presence) {
  post([this, clientId, presence = std::move(presence)]() mutable {
    auto it = clients_.find(clientId);
    if (it == clients_.end()) return;
    it->second.selected = presence.config;
    presence.client = clientId;
    presence.name = it->second.author.name;
    broadcast(presence, clientId);
  });
}

void Session::postFollow(std::int64_t clientId, std::optional<std::int64_t> target) {
  post([this, clientId, target] {
    auto it = clients_.find(clientId);
    if (it == clients_.end()) return;
    if (target && clients_.count(*target) == 0)
      return sendTo(clientId, protocol::ErrorMessage{"not-found", "no such client in this document",
                                                     "/client", std::nullopt, std::nullopt});
    it->second.following = target;
    notify(events::FollowChanged{clientId, target});
  });
}

void Session::postPresent(std::int64_t clientId, bool on) {
  post([this, clientId, on] {
    auto it = clients_.find(clientId);
    if (it == clients_.end()) return;
    if (!on) {
      if (presenter_ != clientId) return;  // not presenting: nothing to stop
      presenter_.reset();
      return broadcast(protocol::PresenterMessage{}, -1);
    }
    if (it->second.role != Role::Edit)
      return sendTo(clientId, protocol::ErrorMessage{"read-only",
                                                     "presenting takes the edit capability; this "
                                                     "client may view the document",
                                                     "/on", std::nullopt, std::nullopt});
    if (presenter_ == clientId) return;  // presenting already
    if (presenter_) {
      auto current = clients_.find(*presenter_);
      const std::string who = current == clients_.end() ? "someone" : current->second.author.name;
      return sendTo(clientId, protocol::ErrorMessage{
                                  "conflict", who + " is presenting; one person presents at a time",
                                  "/on", std::nullopt, std::nullopt});
    }
    presenter_ = clientId;
    broadcast(protocol::PresenterMessage{clientId}, -1);
  });
}

void Session::postSetName(std::int64_t clientId, std::string name) {
  post([this, clientId, name = std::move(name)] {
    auto it = clients_.find(clientId);
    if (it == clients_.end()) return;
    it->second.author.name = name;
    broadcast(protocol::NameMessage{clientId, name}, -1);
  });
}

void Session::postCloseAll(int code, std::string reason) {
  post([this, code, reason = std::move(reason)] {
    for (auto& [id, c] : clients_) c.sink->close(code, reason);
  });
}

// ---- commands that wait ------------------------------------------------------------------------

OpOutcome Session::apply(std::int64_t clientId, const Author& author, std::int64_t seq, Role role,
                         const Op& op, const std::optional<std::string>& drag) {
  return call([&] {
    OpOutcome out;
    stageOp(
        clientId, seq, author, role, op, [&out](const OpOutcome& o) { out = o; }, drag);
    flush();
    return out;
  });
}

OpOutcome Session::undo(std::int64_t clientId, const Author& author, std::int64_t seq, Role role,
                        bool redo) {
  return call([&] {
    OpOutcome out;
    stageUndo(clientId, seq, author, role, redo, [&out](const OpOutcome& o) { out = o; });
    flush();
    return out;
  });
}

Result<bool> Session::join(std::int64_t clientId, const Author& author, Role role,
                           std::shared_ptr<ClientSink> sink, int maxClients, Grant grant) {
  std::promise<Result<bool>> joined;
  std::future<Result<bool>> result = joined.get_future();
  postJoin({clientId, author, role, grant, std::move(sink), maxClients, {}, std::nullopt},
           [&joined](Result<bool> r) { joined.set_value(std::move(r)); });
  return result.get();
}

void Session::leave(std::int64_t clientId) {
  postLeave(clientId);
  call([] {});  // it has run once a later command has
}

bool Session::hasClient(std::int64_t clientId) {
  return call([&] { return clients_.count(clientId) > 0; });
}

bool VersionPrecondition::holds(std::uint64_t version) const {
  return !anyOf || std::find(anyOf->begin(), anyOf->end(), version) != anyOf->end();
}

std::vector<Problem> VersionPrecondition::problemsAt(std::uint64_t version) const {
  std::string named;
  for (std::size_t i = 0; anyOf && i < anyOf->size(); ++i)
    named += (i ? ", " : "") + std::to_string((*anyOf)[i]);
  return {{"", "the document is at version " + std::to_string(version) + ", not " +
                   (named.empty() ? "a version If-Match names" : named) +
                   " (If-Match): read it again (its ETag), then write"}};
}

Session::BatchOutcome Session::applyBatch(const Author& author, const std::vector<Op>& ops,
                                          const VersionPrecondition& precondition) {
  std::size_t payload = 0;
  for (const Op& op : ops) payload += payloadBytes(op);
  return call(
      [&] {
        BatchOutcome out;
        flush();
        if (!precondition.holds(doc_.version)) {
          out.code = kPreconditionFailed;
          out.problems = precondition.problemsAt(doc_.version);
          return out;
        }
        if (lost_) {
          out.code = kMoved;
          out.problems = {{"", "this document moved to another server"}};
          return out;
        }
        const std::uint64_t before = doc_.version;
        auto rollBack = [&] {
          for (auto it = staged_.rbegin(); it != staged_.rend(); ++it)
            applyOp(doc_, std::get<Staged>(*it).inverse);
          staged_.clear();
          doc_.version = before;
        };
        for (std::size_t i = 0; i < ops.size(); ++i) {
          const std::string at = "/ops/" + std::to_string(i);
          if (std::vector<Problem> over = budgetOf(ops[i]); !over.empty()) {
            rollBack();
            out.code = "too-large";
            out.problems = prefixed(over, at);
            return out;
          }
          Result<AppliedOp> applied = applyToDocument(ops[i]);
          if (!applied) {
            rollBack();
            out.code = "invalid-op";
            out.problems = prefixed(applied.problems(), at);
            return out;
          }
          Staged s;
          s.author = author;
          s.op = ops[i];
          s.effect = storedEffect(doc_, ops[i], applied->inverse);
          s.inverse = std::move(applied->inverse);
          s.fit = std::move(applied->fit);
          s.version = doc_.version;
          s.done = [&out](const OpOutcome& o) {
            if (!o.ok) {
              out.code = o.code;
              out.problems = o.problems;
              return;
            }
            out.versions.push_back(o.version);
            out.fits.push_back(o.fit);
          };
          staged_.push_back(std::move(s));
        }
        flush();
        out.ok = out.code.empty();
        if (!out.ok) {
          out.versions.clear();
          out.fits.clear();
        }
        return out;
      },
      laneFor(payload));
}

OpOutcome Session::replace(Document doc, const Author& author,
                           const VersionPrecondition& precondition) {
  if (std::vector<Problem> over = checkDocumentBudget(doc, limits_); !over.empty())
    return failure("too-large", prefixed(over, "/document"));
  return call([&] {
    flush();
    if (!precondition.holds(doc_.version))
      return failure(kPreconditionFailed, precondition.problemsAt(doc_.version));
    doc.version = doc_.version + 1;
    const std::string encoded = protocol::dumpJson(protocol::encodeDocument(doc));
    LogEntry entry;
    entry.version = doc.version;
    entry.author = author.id;
    entry.authorName = author.name;
    entry.kind = LogKind::Replace;
    entry.op = encoded;
    entry.timeMs = nowMs();
    if (lost_) return failure(kMoved, {{"", "this document moved to another server"}});
    if (Result<bool> committed = store_.appendLog(id_, {entry}, fence_); !committed) {
      const bool fenced = wasFenced(committed.problems());
      if (fenced) loseOwnership();
      return failure(fenced ? kMoved : "storage", committed.problems());
    }
    if (store_.writeSnapshot(id_, {doc.version, encoded}, fence_))
      lastSnapshotVersion_ = doc.version;
    // The list's name is the document's: a replacement that renames it renames the record.
    if (doc.name != record().name && store_.renameDocument(id_, doc.name)) {
      std::lock_guard lock(stateMutex_);
      record_.name = doc.name;
    }
    doc_ = std::move(doc);
    clearUndo();
    setSnapshot(std::make_shared<const Document>(doc_));
    broadcast(protocol::DocumentMessage{doc_, doc_.version, "replaced by " + author.name}, -1);
    notify(events::DocumentCommitted{snapshot(), true});
    OpOutcome out;
    out.ok = true;
    out.version = doc_.version;
    return out;
  });
}

OpOutcome Session::rename(const std::string& name, const VersionPrecondition& precondition) {
  return call([&]() -> OpOutcome {
    flush();
    if (!precondition.holds(doc_.version))
      return failure(kPreconditionFailed, precondition.problemsAt(doc_.version));
    if (lost_) return failure(kMoved, {{"", "this document moved to another server"}});
    Result<bool> done = store_.renameDocument(id_, name);
    if (!done) return failure("storage", done.problems());
    {
      std::lock_guard lock(stateMutex_);
      record_.name = name;
    }
    // The document's own name follows without a version (a rename is no edit: no log row, no
    // undo step); a load takes it from the record again (Hub::loadSession).
    doc_.name = name;
    setSnapshot(std::make_shared<const Document>(doc_));
    broadcast(protocol::RenamedMessage{name}, -1);
    OpOutcome out;
    out.ok = true;
    out.version = doc_.version;
    return out;
  });
}

OpOutcome Session::retireForDeletion(const VersionPrecondition& precondition) {
  return call([&]() -> OpOutcome {
    flush();
    if (!precondition.holds(doc_.version))
      return failure(kPreconditionFailed, precondition.problemsAt(doc_.version));
    // From here every write is refused before it is applied, as a moved document's are.
    lost_ = true;
    OpOutcome out;
    out.ok = true;
    out.version = doc_.version;
    return out;
  });
}

std::vector<Problem> versionNameProblems(const std::string& name) {
  constexpr std::size_t kMost = protocol::limits::kMaxVersionNameBytes;
  if (name.empty()) return {{"", "must not be empty"}};
  if (name.size() > kMost)
    return {{"", "must be at most " + std::to_string(kMost) + " bytes long (UTF-8), not " +
                     std::to_string(name.size())}};
  for (const char c : name)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      return {{"", "must not hold control characters (tabs, line breaks, ...)"}};
  if (name.front() == ' ' || name.back() == ' ')
    return {{"", "must not start or end with a space"}};
  if (std::all_of(name.begin(), name.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return {{"", "must not be digits alone: version=" + name +
                     " would be read as a version number (add a word: \"v" + name + "\")"}};
  return {};
}

namespace {

NameOutcome nameFailure(std::string code, std::vector<Problem> problems) {
  NameOutcome out;
  out.code = std::move(code);
  out.problems = std::move(problems);
  return out;
}

}  // namespace

NameOutcome Session::nameVersion(const std::string& name, std::optional<std::uint64_t> version,
                                 const Author& author, const VersionPrecondition& precondition) {
  if (std::vector<Problem> bad = versionNameProblems(name); !bad.empty())
    return nameFailure("bad-message", prefixed(bad, "/name"));
  return call([&]() -> NameOutcome {
    flush();
    if (!precondition.holds(doc_.version))
      return nameFailure(kPreconditionFailed, precondition.problemsAt(doc_.version));
    if (lost_) return nameFailure(kMoved, {{"", "this document moved to another server"}});
    const std::uint64_t at = version.value_or(doc_.version);
    if (at > doc_.version)
      return nameFailure(kNotFound, {{"/version", "no version " + std::to_string(at) +
                                                      ": the document is at version " +
                                                      std::to_string(doc_.version)}});
    if (std::optional<NamedVersion> taken = store_.namedVersion(id_, name))
      return nameFailure(
          kNameTaken,
          {{"/name", "version " + std::to_string(taken->version) + " is already named '" + name +
                         "'; a name names one version of a document: take it off "
                         "that one first (DELETE /api/docs/" +
                         id_ + "/named-versions/NAME) or choose another"}});
    constexpr std::size_t kMost = protocol::limits::kMaxNamedVersions;
    if (store_.namedVersions(id_).size() >= kMost)
      return nameFailure("too-large", {{"/name", "this document has " + std::to_string(kMost) +
                                                     " named versions, the most it may hold; "
                                                     "take a name off first"}});
    NamedVersion named{name, at, author.id, author.name, nowMs()};
    Result<bool> added = store_.addNamedVersion(id_, named, fence_);
    if (!added) {
      const bool fenced = wasFenced(added.problems());
      if (fenced) loseOwnership();
      return nameFailure(fenced ? kMoved : "storage", added.problems());
    }
    if (!added.value())  // taken between the look and the write: by another process
      return nameFailure(kNameTaken, {{"/name", "another version was just named '" + name + "'"}});
    broadcast(protocol::VersionNamedMessage{named.name, named.version, named.author,
                                            named.authorName, named.timeMs},
              -1);
    notify(events::VersionNamed{named.name, named.version, named.author, named.authorName,
                                named.timeMs});
    NameOutcome out;
    out.ok = true;
    out.named = std::move(named);
    return out;
  });
}

NameOutcome Session::unnameVersion(const std::string& name,
                                   const VersionPrecondition& precondition) {
  return call([&]() -> NameOutcome {
    flush();
    if (!precondition.holds(doc_.version))
      return nameFailure(kPreconditionFailed, precondition.problemsAt(doc_.version));
    if (lost_) return nameFailure(kMoved, {{"", "this document moved to another server"}});
    std::optional<NamedVersion> named = store_.namedVersion(id_, name);
    auto missing = [&] {
      return nameFailure(kNotFound,
                         {{"/name", "no version of this document is named '" + name + "'"}});
    };
    if (!named) return missing();
    Result<bool> deleted = store_.deleteNamedVersion(id_, name, fence_);
    if (!deleted) {
      const bool fenced = wasFenced(deleted.problems());
      if (fenced) loseOwnership();
      return nameFailure(fenced ? kMoved : "storage", deleted.problems());
    }
    if (!deleted.value()) return missing();
    broadcast(protocol::VersionUnnamedMessage{named->name, named->version}, -1);
    NameOutcome out;
    out.ok = true;
    out.named = std::move(*named);
    return out;
  });
}

// ---- comments -------------------------------------------------------------------------------

protocol::Comment commentOf(const StoredComment& stored) {
  protocol::Comment c;
  c.id = stored.id;
  c.version = stored.version;
  c.by = {stored.author, stored.authorName, stored.timeMs};
  c.text = stored.text;
  if (Result<json> parsed = protocol::parseJson(stored.pin); parsed)
    if (Result<protocol::CommentPin> pin = protocol::decodeCommentPin(parsed.value()); pin)
      c.pin = std::move(pin.value());
  c.resolved = stored.resolved;
  if (!stored.resolvedBy.empty())
    c.resolution =
        protocol::CommentMark{stored.resolvedBy, stored.resolvedByName, stored.resolvedMs};
  for (const StoredReply& r : stored.replies)
    c.replies.push_back({{r.author, r.authorName, r.timeMs}, r.text});
  return c;
}

StoredComment storedCommentOf(const protocol::Comment& comment) {
  StoredComment s;
  s.version = comment.version;
  s.author = comment.by.author;
  s.authorName = comment.by.authorName;
  s.timeMs = comment.by.timeMs;
  s.text = comment.text;
  s.pin = protocol::dumpJson(protocol::encodeCommentPin(comment.pin));
  s.resolved = comment.resolved;
  if (comment.resolution) {
    s.resolvedBy = comment.resolution->author;
    s.resolvedByName = comment.resolution->authorName;
    s.resolvedMs = comment.resolution->timeMs;
  }
  for (const protocol::CommentReply& r : comment.replies)
    s.replies.push_back({r.by.author, r.by.authorName, r.by.timeMs, r.text});
  return s;
}

namespace {

CommentOutcome commentFailure(std::string code, std::vector<Problem> problems) {
  CommentOutcome out;
  out.code = std::move(code);
  out.problems = std::move(problems);
  return out;
}

CommentOutcome commentSuccess(protocol::Comment comment) {
  CommentOutcome out;
  out.ok = true;
  out.comment = std::move(comment);
  return out;
}

std::vector<Problem> noSuchComment(std::int64_t commentId) {
  return {{"/comment", "this document has no comment " + std::to_string(commentId) +
                           " (GET /api/docs/{id}/comments lists them)"}};
}

}  // namespace

void Session::tellComment(const protocol::Comment& comment, bool added,
                          CommentRequester requester) {
  auto tell = [&](std::optional<std::int64_t> seq) {
    if (added) return protocol::ServerMessage(protocol::CommentAddedMessage{comment, seq});
    return protocol::ServerMessage(protocol::CommentUpdatedMessage{comment, seq});
  };
  broadcast(tell(std::nullopt), requester.client);
  if (requester.client >= 0) sendTo(requester.client, tell(requester.seq));
}

CommentOutcome Session::addCommentNow(const Author& author, const std::string& text,
                                      const protocol::CommentPin& pin, CommentRequester requester) {
  if (std::vector<Problem> bad = protocol::commentTextProblems(text); !bad.empty())
    return commentFailure("bad-message", prefixed(bad, "/text"));
  flush();  // the comment is on the version its writer sees, staged edits included
  if (lost_) return commentFailure(kMoved, {{"", "this document moved to another server"}});
  constexpr std::size_t kMost = protocol::limits::kMaxComments;
  if (store_.commentCount(id_) >= kMost)
    return commentFailure("too-large", {{"/comment", "this document has " + std::to_string(kMost) +
                                                         " comments, the most it may hold; "
                                                         "delete resolved ones first"}});
  protocol::Comment comment;
  comment.version = doc_.version;
  comment.by = {author.id, author.name, nowMs()};
  comment.text = text;
  comment.pin = pin;
  Result<std::int64_t> added = store_.addComment(id_, storedCommentOf(comment), fence_);
  if (!added) {
    const bool fenced = wasFenced(added.problems());
    if (fenced) loseOwnership();
    return commentFailure(fenced ? kMoved : "storage", added.problems());
  }
  comment.id = added.value();
  tellComment(comment, true, requester);
  return commentSuccess(std::move(comment));
}

CommentOutcome Session::replyNow(const Author& author, std::int64_t commentId,
                                 const std::string& text, CommentRequester requester) {
  if (std::vector<Problem> bad = protocol::commentTextProblems(text); !bad.empty())
    return commentFailure("bad-message", prefixed(bad, "/text"));
  flush();
  if (lost_) return commentFailure(kMoved, {{"", "this document moved to another server"}});
  std::optional<StoredComment> stored = store_.comment(id_, commentId);
  if (!stored) return commentFailure(kNotFound, noSuchComment(commentId));
  constexpr std::size_t kMost = protocol::limits::kMaxCommentReplies;
  if (stored->replies.size() >= kMost)
    return commentFailure("too-large",
                          {{"/replies", "this comment's thread has " + std::to_string(kMost) +
                                            " replies, the most it may hold"}});
  const StoredReply reply{author.id, author.name, nowMs(), text};
  Result<bool> added = store_.addCommentReply(id_, commentId, reply, fence_);
  if (!added) {
    const bool fenced = wasFenced(added.problems());
    if (fenced) loseOwnership();
    return commentFailure(fenced ? kMoved : "storage", added.problems());
  }
  if (!added.value()) return commentFailure(kNotFound, noSuchComment(commentId));
  stored->replies.push_back(reply);
  protocol::Comment comment = commentOf(*stored);
  tellComment(comment, false, requester);
  return commentSuccess(std::move(comment));
}

CommentOutcome Session::resolveNow(const Author& author, std::int64_t commentId, bool resolved,
                                   CommentRequester requester) {
  flush();
  if (lost_) return commentFailure(kMoved, {{"", "this document moved to another server"}});
  std::optional<StoredComment> stored = store_.comment(id_, commentId);
  if (!stored) return commentFailure(kNotFound, noSuchComment(commentId));
  const std::int64_t now = nowMs();
  Result<bool> changed =
      store_.setCommentResolved(id_, commentId, resolved, author.id, author.name, now, fence_);
  if (!changed) {
    const bool fenced = wasFenced(changed.problems());
    if (fenced) loseOwnership();
    return commentFailure(fenced ? kMoved : "storage", changed.problems());
  }
  if (!changed.value()) return commentFailure(kNotFound, noSuchComment(commentId));
  stored->resolved = resolved;
  stored->resolvedBy = author.id;
  stored->resolvedByName = author.name;
  stored->resolvedMs = now;
  protocol::Comment comment = commentOf(*stored);
  tellComment(comment, false, requester);
  // Pipelines hear a resolution (a reopening is no event of theirs): webhooks.h.
  if (resolved) notify(events::CommentResolved{commentId, author.id, author.name, now});
  return commentSuccess(std::move(comment));
}

CommentOutcome Session::addComment(const Author& author, const std::string& text,
                                   const protocol::CommentPin& pin) {
  return call([&] { return addCommentNow(author, text, pin); });
}

CommentOutcome Session::replyToComment(const Author& author, std::int64_t commentId,
                                       const std::string& text) {
  return call([&] { return replyNow(author, commentId, text); });
}

CommentOutcome Session::resolveComment(const Author& author, std::int64_t commentId,
                                       bool resolved) {
  return call([&] { return resolveNow(author, commentId, resolved); });
}

CommentOutcome Session::deleteComment(const Author& author, Role role, std::int64_t commentId) {
  return call([&] { return deleteNow(author, role, commentId); });
}

CommentOutcome Session::deleteNow(const Author& author, Role role, std::int64_t commentId,
                                  CommentRequester requester) {
  flush();
  if (lost_) return commentFailure(kMoved, {{"", "this document moved to another server"}});
  std::optional<StoredComment> stored = store_.comment(id_, commentId);
  if (!stored) return commentFailure(kNotFound, noSuchComment(commentId));
  if (stored->author != author.id && !mayDeleteAnyComment(role))
    return commentFailure("forbidden",
                          {{"/comment", "comment " + std::to_string(commentId) +
                                            " is another person's: only its author, or the "
                                            "holder of the document's edit token, may delete it"}});
  Result<bool> deleted = store_.deleteComment(id_, commentId, fence_);
  if (!deleted) {
    const bool fenced = wasFenced(deleted.problems());
    if (fenced) loseOwnership();
    return commentFailure(fenced ? kMoved : "storage", deleted.problems());
  }
  if (!deleted.value()) return commentFailure(kNotFound, noSuchComment(commentId));
  broadcast(protocol::CommentDeletedMessage{commentId, std::nullopt}, requester.client);
  if (requester.client >= 0)
    sendTo(requester.client, protocol::CommentDeletedMessage{commentId, requester.seq});
  return commentSuccess(commentOf(*stored));
}

void Session::postCommentCommand(
    std::int64_t clientId, std::int64_t seq,
    std::function<CommentOutcome(const Author&, CommentRequester)> work) {
  post([this, clientId, seq, work = std::move(work)] {
    auto it = clients_.find(clientId);
    if (it == clients_.end()) return;
    const ClientEntry c = it->second;
    CommentOutcome out;
    if (!mayComment(c.role)) {
      out = commentFailure("read-only", {{"", "this client's token may not comment"}});
    } else {
      out = work(c.author, CommentRequester{clientId, seq});
    }
    if (out.ok) return;  // its comment-added or comment-updated was the answer
    flush();             // after the answers to what the client sent before
    OpOutcome refused;
    refused.code = out.code;
    refused.problems = std::move(out.problems);
    sendTo(clientId, rejectOf(seq, refused));
  });
}

void Session::postComment(std::int64_t clientId, protocol::CommentMessage message) {
  postCommentCommand(clientId, message.seq,
                     [this, message](const Author& author, CommentRequester requester) {
                       return addCommentNow(author, message.text, message.pin, requester);
                     });
}

void Session::postReply(std::int64_t clientId, protocol::ReplyMessage message) {
  postCommentCommand(clientId, message.seq,
                     [this, message](const Author& author, CommentRequester requester) {
                       return replyNow(author, message.comment, message.text, requester);
                     });
}

void Session::postDeleteComment(std::int64_t clientId, protocol::DeleteCommentMessage message) {
  postCommentCommand(clientId, message.seq,
                     [this, message](const Author& author, CommentRequester requester) {
                       const auto it = clients_.find(requester.client);
                       const Role role = it == clients_.end() ? Role::None : it->second.role;
                       return deleteNow(author, role, message.comment, requester);
                     });
}

void Session::postResolve(std::int64_t clientId, protocol::ResolveMessage message) {
  postCommentCommand(clientId, message.seq,
                     [this, message](const Author& author, CommentRequester requester) {
                       return resolveNow(author, message.comment, message.resolved, requester);
                     });
}

void Session::postJobFinished(Grant grant, protocol::JobFinishedMessage message) {
  if (grant == Grant::None) return;
  post([this, grant, message = std::move(message)] {
    std::shared_ptr<const std::string> text;
    for (auto& [id, c] : clients_) {
      if (c.grant != grant) continue;
      if (!text) text = std::make_shared<const std::string>(protocol::encodeServerMessage(message));
      c.sink->sendText(text);
    }
  });
}

Result<std::string> Session::rotateToken(Grant which) {
  if (which != Grant::Edit && which != Grant::View)
    return Problem{"/token", "only a document's edit or view token can be replaced"};
  return call([&]() -> Result<std::string> {
    const std::string fresh = randomToken();
    DocumentRecord r = record();
    const std::string edit = which == Grant::Edit ? fresh : r.editToken;
    const std::string view = which == Grant::View ? fresh : r.viewToken;
    if (Result<bool> stored = store_.setTokens(id_, edit, view); !stored) return stored.problems();
    {
      std::lock_guard lock(stateMutex_);
      record_.editToken = edit;
      record_.viewToken = view;
    }
    for (auto& [id, c] : clients_)
      if (c.grant == which)
        c.sink->close(
            kTokenRevokedCloseCode,
            std::string("the ") + (which == Grant::Edit ? "edit" : "view") + " link was revoked");
    return fresh;
  });
}

// ---- the actor's own work ----------------------------------------------------------------------

std::vector<Problem> Session::budgetOf(const Op& op) const {
  // The ops that grow a document's memory: one configuration more, or a whole new highlight.
  if (const auto* set = std::get_if<SetDocumentOp>(&op)) {
    Document sized;
    sized.highlight.layerSize = set->highlight.layerSize;
    sized.highlight.configs.resize(set->highlight.configs.size());
    return checkDocumentBudget(sized, limits_);
  }
  if (!std::holds_alternative<AddConfigurationOp>(op)) return {};
  return checkDocumentBudget(doc_, limits_, 1);
}

Result<AppliedOp> Session::applyToDocument(const Op& op) {
  // Undo and redo come here directly: an undone removal must fit the budget too.
  if (std::vector<Problem> over = budgetOf(op); !over.empty()) return over;
  return applyOp(doc_, op);
}

void Session::stageOp(std::int64_t clientId, std::int64_t seq, const Author& author, Role role,
                      const Op& op, std::function<void(const OpOutcome&)> done,
                      std::optional<std::string> drag) {
  // A drag's op is judged against its author's undo list as committed (like an undo).
  if (drag) flush();
  auto refuse = [&](OpOutcome outcome) {
    staged_.push_back(Refusal{clientId, seq, std::move(outcome), std::move(done)});
  };
  if (lost_) return refuse(failure(kMoved, {{"", "this document moved to another server"}}));
  if (role != Role::Edit)
    return refuse(
        failure("read-only", {{"", "this client may view the document but not edit it"}}));
  if (std::vector<Problem> over = budgetOf(op); !over.empty())
    return refuse(failure("too-large", prefixed(over, "/op")));
  // A later step of a gradient's drag moves the one gradient the drag placed (docs/protocol.md,
  // "Drags"): it is drawn over the layer as it was before the drag, not over the previous step,
  // so that a translucent gradient does not pile up on itself. Whether it folds into the drag's
  // undo entry is known before it is drawn: a gradient's footprint is its layer (which of its
  // tiles it changes decides nothing), so it is drawn once, over that layer.
  std::optional<std::uint64_t> amends;
  std::optional<RestoreTilesOp> changed;  // a folded gradient step: what differs from the last
  AppliedOp applied;
  const auto* gradient = drag ? std::get_if<GradientOp>(&op) : nullptr;
  if (gradient)
    amends = foldsInto(author.id, *drag, op, RestoreTilesOp{gradient->config, gradient->layer, {}});
  if (amends) {
    GradientDragStep step;
    if (std::optional<OpOutcome> refusal = drawGradientDragStep(author, *gradient, step))
      return refuse(std::move(*refusal));
    applied = std::move(step.applied);
    changed = std::move(step.changed);
  } else {
    Result<AppliedOp> result = applyToDocument(op);
    if (!result) return refuse(failure("invalid-op", prefixed(result.problems(), "/op")));
    applied = std::move(result.value());
    if (drag) amends = foldsInto(author.id, *drag, op, applied.inverse);
  }
  Staged s;
  s.clientId = clientId;
  s.seq = seq;
  s.author = author;
  s.op = op;
  s.effect = storedEffect(doc_, op, changed ? Op{*changed} : applied.inverse);
  // A folded gradient step's own inverse saved its tiles as they were before the drag: what the
  // entry's inverse takes in when the step draws a tile no earlier step did.
  s.inverse = std::move(applied.inverse);
  s.fit = std::move(applied.fit);
  s.version = doc_.version;
  s.done = std::move(done);
  s.amends = amends;
  s.drag = std::move(drag);
  staged_.push_back(std::move(s));
  if (staged_.size() >= kMaxGroupedOps) flush();
}

std::optional<OpOutcome> Session::drawGradientDragStep(const Author& author, const GradientOp& op,
                                                       GradientDragStep& step) {
  // The drag's undo entry holds the layer as it was before the drag: its inverse puts back every
  // tile the drag changed (foldTiles).
  Result<const Op*> base = entryInverse(done_[author.id].back());
  if (!base) return failure("storage", base.problems());
  const auto* restore = std::get_if<RestoreTilesOp>(base.value());
  if (!restore)
    return failure("conflict", {{"", "the drag's undo step no longer holds its layer"}});
  // A copy shares the layers (O(configurations)); the document changes only if both apply.
  Document over = doc_;
  const std::uint64_t version = over.version;
  if (Result<AppliedOp> restored = applyOp(over, *restore); !restored)
    return failure("conflict", prefixed(restored.problems(), "/op"));
  over.version = version;  // the restore is part of this step, not a version of its own
  Result<AppliedOp> applied = applyOp(over, Op{op});
  if (!applied) return failure("invalid-op", prefixed(applied.problems(), "/op"));
  doc_ = std::move(over);
  step.applied = std::move(applied.value());
  // What changed since the previous step: the tiles put back and the tiles drawn, read from the
  // document now (an op that draws no tile still puts back what the drag had drawn).
  step.changed = RestoreTilesOp{op.config, op.layer, {}};
  auto add = [&](const LayerTile& t) {
    std::vector<LayerTile>& tiles = step.changed.tiles;
    if (std::none_of(tiles.begin(), tiles.end(),
                     [&](const LayerTile& u) { return u.x == t.x && u.y == t.y; }))
      tiles.push_back(LayerTile{t.x, t.y, {}});
  };
  for (const LayerTile& t : restore->tiles) add(t);
  if (const auto* drawn = std::get_if<RestoreTilesOp>(&step.applied.inverse))
    for (const LayerTile& t : drawn->tiles) add(t);
  return std::nullopt;
}

namespace {

/// Only the curves (every shape op's footprint).
bool curvesOnly(const Footprint& f) {
  return f.parts == Footprint::kCurves && f.configFields.empty() && f.layers.empty();
}

/// Only tiles of one layer (a paint op's footprint).
bool oneLayerOnly(const Footprint& f) {
  return f.parts == 0 && f.configFields.empty() && f.layers.size() == 1;
}

/// Only configuration `config`'s key direction (a set-key-direction's footprint).
bool keyDirectionOnly(const Footprint& f, int config) {
  return f.parts == 0 && f.layers.empty() && f.configFields.size() == 1 &&
         f.configFields.front().config == config && f.configFields.front().parts == Footprint::kKey;
}

}  // namespace

std::optional<std::uint64_t> Session::foldsInto(const std::string& authorId,
                                                const std::string& drag, const Op& op,
                                                const Op& inverse) const {
  const auto it = done_.find(authorId);
  if (it == done_.end() || it->second.empty()) return std::nullopt;
  const std::vector<UndoEntry>& list = it->second;
  const UndoEntry& last = list.back();
  if (last.drag != drag || last.conflicted) return std::nullopt;
  // The first op's inverse must put back all this op changes too.
  const Footprint footprint = footprintOf(op, inverse);
  const DragCover& cover = last.cover;
  bool covered = false;
  if (curvesOnly(footprint)) {
    const auto* point = std::get_if<EditControlPointOp>(&op);
    covered = cover.kind == DragCover::Curves ||
              (cover.kind == DragCover::Point && point && point->config == cover.config &&
               point->index == cover.index);
  } else if (oneLayerOnly(footprint) && cover.kind == DragCover::Tiles) {
    // A paint drag (a gradient's handle) on the same layer: the entry's inverse takes in the
    // tiles this op saves that no earlier op of the drag did (foldTiles), so that it puts back
    // every tile the drag changed as it was before the drag.
    const Footprint::LayerTiles& changed = footprint.layers.front();
    covered = changed.config == cover.config && changed.layer == cover.layer;
  } else if (const auto* key = std::get_if<SetKeyDirectionOp>(&op)) {
    // A key dragged over the hemisphere: the drag's first op was a set-key-direction of the
    // same key (the entry's footprint is that key's direction alone), whose inverse sets the
    // key back where it was before the drag.
    covered =
        keyDirectionOnly(footprint, key->config) && keyDirectionOnly(last.footprint, key->config);
  }
  if (!covered) return std::nullopt;
  // Someone else changed that part since: undoing the whole drag would undo theirs too.
  if (conflictOf(list, list.size() - 1, authorId)) return std::nullopt;
  return last.inverseVersion;
}

namespace {

/// Adds to `into` the tiles of `from` it does not hold (the earliest saved copy of a tile wins).
void addMissingTiles(RestoreTilesOp& into, const RestoreTilesOp& from) {
  for (const LayerTile& t : from.tiles) {
    const bool held = std::any_of(into.tiles.begin(), into.tiles.end(),
                                  [&](const LayerTile& u) { return u.x == t.x && u.y == t.y; });
    if (!held) into.tiles.push_back(t);
  }
}

/// The union of two sorted tile lists.
std::vector<std::uint32_t> tileUnion(const std::vector<std::uint32_t>& a,
                                     const std::vector<std::uint32_t>& b) {
  std::vector<std::uint32_t> out;
  out.reserve(a.size() + b.size());
  std::set_union(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  return out;
}

}  // namespace

void Session::foldTiles(UndoEntry& entry, const Footprint& footprint, const Op* inverse) {
  if (!oneLayerOnly(footprint) || entry.footprint.layers.size() != 1) return;
  std::vector<std::uint32_t>& tiles = entry.footprint.layers.front().tiles;
  tiles = tileUnion(tiles, footprint.layers.front().tiles);
  if (entry.cover.kind == DragCover::Tiles) entry.cover.tiles = tiles;
  auto* held = entry.inverse ? std::get_if<RestoreTilesOp>(&*entry.inverse) : nullptr;
  const auto* more = inverse ? std::get_if<RestoreTilesOp>(inverse) : nullptr;
  if (!held || !more) return;
  addMissingTiles(*held, *more);
  undoBytes_ -= entry.bytes;
  entry.bytes = payloadBytes(*entry.inverse);
  undoBytes_ += entry.bytes;
}

void Session::forgetFolded(const UndoEntry& entry) {
  if (entry.folded.empty()) return;
  std::erase_if(touches_, [&](const Touch& t) {
    return std::find(entry.folded.begin(), entry.folded.end(), t.version) != entry.folded.end();
  });
}

std::optional<std::string> Session::conflictOf(const std::vector<UndoEntry>& list,
                                               std::size_t index,
                                               const std::string& authorId) const {
  const UndoEntry& entry = list[index];
  for (const Touch& t : touches_) {
    if (t.version <= entry.version || t.authorId == authorId) continue;
    if (t.footprint.overlaps(entry.footprint))
      return "touched what " + t.authorName + " changed at version " + std::to_string(t.version);
  }
  // Your own ops that undo passed over stay applied: an older op under one of them must stay.
  for (std::size_t j = index + 1; j < list.size(); ++j)
    if (list[j].conflicted && list[j].footprint.overlaps(entry.footprint))
      return "touched what your op at version " + std::to_string(list[j].version) +
             " changed, which stays because it conflicts";
  return std::nullopt;
}

Result<const Op*> Session::entryInverse(UndoEntry& entry) {
  if (entry.inverse) return &*entry.inverse;
  // Not in memory (loaded from the log's metadata, or let go for the budget): its row has it.
  // A drag's entry: the row of the drag's first op, whose inverse undoes the whole drag.
  auto unreadable = [](std::uint64_t v) {
    return Problem{"", "the log row of version " + std::to_string(v) + " could not be read back"};
  };
  std::optional<LogEntry> row = store_.logEntry(id_, entry.inverseVersion);
  std::optional<Op> inverse = row ? decodeStoredOp(row->inverse) : std::nullopt;
  if (!inverse) return unreadable(entry.inverseVersion);
  // A paint drag's entry: the later ops' rows add the tiles the first op did not save.
  if (auto* tiles = std::get_if<RestoreTilesOp>(&*inverse); tiles && !entry.folded.empty()) {
    std::vector<std::uint64_t> later(entry.folded.begin() + 1, entry.folded.end());
    later.push_back(entry.version);
    for (std::uint64_t v : later) {
      std::optional<LogEntry> more = store_.logEntry(id_, v);
      std::optional<Op> moreInverse = more ? decodeStoredOp(more->inverse) : std::nullopt;
      const auto* moreTiles = moreInverse ? std::get_if<RestoreTilesOp>(&*moreInverse) : nullptr;
      if (!moreTiles) return unreadable(v);
      addMissingTiles(*tiles, *moreTiles);
    }
  }
  entry.inverse = std::move(inverse);
  return &*entry.inverse;
}

void Session::stageUndo(std::int64_t clientId, std::int64_t seq, const Author& author, Role role,
                        bool redo, std::function<void(const OpOutcome&)> done) {
  flush();  // the lists must be those of every op before this one
  auto refuse = [&](OpOutcome outcome) {
    staged_.push_back(Refusal{clientId, seq, std::move(outcome), std::move(done)});
  };
  const char* verb = redo ? "redo" : "undo";
  if (lost_) return refuse(failure(kMoved, {{"", "this document moved to another server"}}));
  if (role != Role::Edit)
    return refuse(
        failure("read-only", {{"", "this client may view the document but not edit it"}}));
  std::vector<UndoEntry>& from = redo ? undone_[author.id] : done_[author.id];
  if (from.empty())
    return refuse(failure(redo ? "nothing-to-redo" : "nothing-to-undo",
                          {{"", std::string("you have no op to ") + verb}}));
  // From the newest: an op someone else has overwritten since is refused once (`conflict`) and
  // marked; later undos pass over marked ops (listed in the ack's `skipped`) to the newest one
  // that still applies, so the rest of the history stays reachable.
  std::vector<std::uint64_t> skipped;
  std::optional<std::size_t> target;
  for (std::size_t i = from.size(); i-- > 0;) {
    std::optional<std::string> conflict = conflictOf(from, i, author.id);
    if (!conflict) {
      target = i;
      break;
    }
    if (!from[i].conflicted && i + 1 == from.size()) {
      from[i].conflicted = true;
      return refuse(
          failure("conflict", {{"", std::string("cannot ") + verb + ": your op at version " +
                                        std::to_string(from[i].version) + " " + *conflict + "; " +
                                        verb + " again to pass over it to your earlier ops"}}));
    }
    from[i].conflicted = true;
    skipped.push_back(from[i].version);
  }
  if (!target)
    return refuse(
        failure("conflict",
                {{"", std::string("cannot ") + verb + ": every op of yours left (" +
                          std::to_string(from.size()) + ") touches what others changed since"}}));
  UndoEntry& entry = from[*target];
  Result<const Op*> inverse = entryInverse(entry);
  if (!inverse) return refuse(failure("storage", inverse.problems()));
  Result<AppliedOp> applied = applyToDocument(*inverse.value());
  if (!applied) return refuse(failure("conflict", prefixed(applied.problems(), "/op")));
  Staged s;
  s.clientId = clientId;
  s.seq = seq;
  s.author = author;
  s.kind = redo ? LogKind::Redo : LogKind::Undo;
  s.op = *entry.inverse;
  s.effect = storedEffect(doc_, s.op, applied->inverse);
  s.inverse = std::move(applied->inverse);
  s.version = doc_.version;
  s.undoes = entry.version;
  s.skipped = std::move(skipped);
  s.done = std::move(done);
  staged_.push_back(std::move(s));
  flush();
}

void Session::flush() {
  if (staged_.empty()) return;
  std::vector<Reply> replies;
  replies.swap(staged_);
  std::vector<LogEntry> entries;
  std::vector<std::size_t> entryOf(replies.size());  // the log row of each staged reply
  bool pixels = false;
  bool dragging = false;  // a drag's step among them: the frames take the quality ladder
  for (std::size_t i = 0; i < replies.size(); ++i) {
    const auto* s = std::get_if<Staged>(&replies[i]);
    if (!s) continue;
    entryOf[i] = entries.size();
    LogEntry e;
    e.version = s->version;
    e.author = s->author.id;
    e.authorName = s->author.name;
    e.clientSeq = s->seq;
    e.kind = s->kind;
    e.op = protocol::dumpJson(protocol::encodeOp(s->op));
    e.inverse = protocol::dumpJson(protocol::encodeOp(s->inverse));
    e.timeMs = nowMs();
    e.footprint = footprintText(
        footprintOf(s->op, s->inverse),
        s->kind == LogKind::Op ? std::nullopt : std::optional<std::uint64_t>(s->undoes), s->amends);
    // An op that is its own effect (an import's set-layer, the plain ops) is encoded once.
    e.effect = s->effect == s->op ? e.op : protocol::dumpJson(protocol::encodeOp(s->effect));
    entries.push_back(std::move(e));
    pixels = pixels || opChangesPixels(s->op);
    dragging = dragging || s->drag.has_value();
  }
  std::shared_ptr<const Document> committed;
  Result<bool> stored = true;
  if (!entries.empty()) {
    // Drawing starts before the commit; its frames wait for DocumentCommitted (frame_service.h).
    committed = std::make_shared<const Document>(doc_);
    if (pixels) notify(events::DocumentPending{committed, dragging});
    stored = store_.appendLog(id_, entries, fence_);
    if (!stored) {
      // Not durable, so none of it happened: restore the document exactly, newest first.
      for (auto it = replies.rbegin(); it != replies.rend(); ++it)
        if (const auto* s = std::get_if<Staged>(&*it)) applyOp(doc_, s->inverse);
      doc_.version = entries.front().version - 1;
      if (pixels) notify(events::DocumentCommitted{snapshot(), true});
    } else {
      setSnapshot(committed);
    }
  }
  for (std::size_t i = 0; i < replies.size(); ++i) {
    Reply& r = replies[i];
    if (auto* refusal = std::get_if<Refusal>(&r)) {
      if (refusal->clientId >= 0)
        sendTo(refusal->clientId, rejectOf(refusal->seq, refusal->outcome));
      if (refusal->done) refusal->done(refusal->outcome);
      continue;
    }
    Staged& s = std::get<Staged>(r);
    if (!stored) {
      OpOutcome out = failure(wasFenced(stored.problems()) ? kMoved : "storage", stored.problems());
      if (s.clientId >= 0) sendTo(s.clientId, rejectOf(s.seq, out));
      if (s.done) s.done(out);
      continue;
    }
    // Undo bookkeeping, in version order.
    const std::string& who = s.author.id;
    if (s.kind == LogKind::Op) {
      clearRedo(who);
      std::vector<UndoEntry>& done = done_[who];
      if (s.amends && !done.empty() && done.back().inverseVersion == *s.amends) {
        // The next step of the drag: the entry now ends here; its inverse (the drag's first
        // op's) undoes it all.
        done.back().folded.push_back(done.back().version);
        done.back().version = s.version;
        foldTiles(done.back(), footprintOf(s.op, s.inverse), &s.inverse);
      } else {
        UndoEntry& pushed = pushUndo(done, s.version, footprintOf(s.op, s.inverse), s.inverse);
        pushed.drag = s.drag;
        DragCover& cover = pushed.cover;
        if (const auto* point = std::get_if<EditControlPointOp>(&s.inverse);
            point && point->radius && point->tangentLeft && point->tangentRight) {
          cover.kind = DragCover::Point;
          cover.config = point->config;
          cover.index = point->index;
        } else if (std::holds_alternative<SetCurvesOp>(s.inverse)) {
          cover.kind = DragCover::Curves;
        } else if (std::holds_alternative<RestoreTilesOp>(s.inverse) &&
                   oneLayerOnly(pushed.footprint)) {
          const Footprint::LayerTiles& saved = pushed.footprint.layers.front();
          cover.kind = DragCover::Tiles;
          cover.config = saved.config;
          cover.layer = saved.layer;
          cover.tiles = saved.tiles;
        }
      }
    } else {
      auto& from = s.kind == LogKind::Redo ? undone_[who] : done_[who];
      auto& to = s.kind == LogKind::Redo ? done_[who] : undone_[who];
      for (auto it = from.begin(); it != from.end(); ++it)
        if (it->version == s.undoes) {
          if (s.kind == LogKind::Undo) forgetFolded(*it);
          undoBytes_ -= it->bytes;
          from.erase(it);
          break;
        }
      pushUndo(to, s.version, footprintOf(s.op, s.inverse), s.inverse);
    }
    recordTouch(s.kind, s.version, s.undoes, s.author, footprintOf(s.op, s.inverse));
    const LogEntry& row = entries[entryOf[i]];
    publish(s, {row.op, row.effect});
    if (s.done) {
      OpOutcome out;
      out.ok = true;
      out.version = s.version;
      out.fit = s.fit;
      out.effect = s.effect;
      out.skipped = s.skipped;
      s.done(out);
    }
  }
  if (!stored && wasFenced(stored.problems())) loseOwnership();
  if (stored && committed) {
    notify(events::DocumentCommitted{committed, pixels, dragging});
    maybeSnapshot();
  }
}

void Session::notify(const DocumentEvent& event) const {
  if (listener_) listener_->onDocumentEvent(id_, event);
}

void Session::publish(const Staged& s, const protocol::OpTexts& texts) {
  // The op and effect go out as the log row's texts (encoded once, in flush); the messages'
  // own op fields stay empty.
  const bool fromClient = s.clientId >= 0 && clients_.count(s.clientId) > 0;
  if (fromClient) {
    protocol::AckMessage ack{s.seq, s.version, {}, s.fit, std::nullopt};
    if (!s.skipped.empty()) ack.skipped = s.skipped;
    sendEncoded(s.clientId, [&] { return protocol::encodeServerMessage(ack, texts); });
  }
  const protocol::PeerOpMessage peer{
      fromClient ? s.clientId : -1, s.author.name, s.author.id, s.version, {}, {},
      s.kind != LogKind::Op};
  broadcastEncoded([&] { return protocol::encodeServerMessage(peer, texts); }, s.clientId);
}

void Session::sendTo(std::int64_t clientId, const protocol::ServerMessage& message) {
  sendEncoded(clientId, [&] { return protocol::encodeServerMessage(message); });
}

void Session::broadcast(const protocol::ServerMessage& message, std::int64_t except) {
  broadcastEncoded([&] { return protocol::encodeServerMessage(message); }, except);
}

void Session::sendEncoded(std::int64_t clientId, const std::function<std::string()>& encode) {
  if (auto it = clients_.find(clientId); it != clients_.end())
    it->second.sink->sendText(std::make_shared<const std::string>(encode()));
}

void Session::broadcastEncoded(const std::function<std::string()>& encode, std::int64_t except) {
  // Encoded once for all (and not at all when nobody is there to hear it).
  if (clients_.empty() || (clients_.size() == 1 && clients_.count(except))) return;
  auto shared = std::make_shared<const std::string>(encode());
  for (auto& [id, c] : clients_)
    if (id != except) c.sink->sendText(shared);
}

void Session::maybeSnapshot() {
  if (doc_.version - lastSnapshotVersion_ < kSnapshotEvery) return;
  // A failed snapshot loses nothing (the log has every op); the next op tries again.
  if (store_.writeSnapshot(id_, {doc_.version, protocol::dumpJson(protocol::encodeDocument(doc_))},
                           fence_))
    lastSnapshotVersion_ = doc_.version;
}

void Session::loseOwnership() {
  if (lost_) return;
  lost_ = true;
  // Where the document went, when its new owner is known already: the clients' reconnects go
  // there (through the proxy they land there anyway; a client without one follows this).
  std::optional<std::string> location;
  if (std::optional<LeaseState> lease = store_.lease(id_); lease && lease->holder != fence_.holder)
    if (const std::size_t space = lease->url.find(' '); space != std::string::npos)
      location = lease->url.substr(space + 1) + "/ws/" + id_;
  broadcast(protocol::ErrorMessage{kMoved, "this document moved to another server; reconnect", "",
                                   std::nullopt, location},
            -1);
  for (auto& [clientId, c] : clients_)
    c.sink->close(kDocumentMovedCloseCode, "the document moved to another server");
  if (onLost_) onLost_();
}

void Session::rebuildUndo(const std::vector<LogEntry>& tail) {
  // Replays the bookkeeping (not the document) of the log's end from its metadata: ops push
  // onto their author's undo list, undos move the entry they consumed to the redo list, redos
  // move it back; a replace ends them all. Inverses stay in the store until an undo needs one;
  // only rows written before footprints were stored are read whole.
  for (const LogEntry& e : tail) {
    if (e.kind == LogKind::Replace) {
      clearUndo();
      continue;
    }
    StoredFootprint stored = readFootprint(e.footprint);
    if (!stored.footprint) {
      std::optional<LogEntry> row = store_.logEntry(id_, e.version);
      std::optional<Op> op = row ? decodeStoredOp(row->op) : std::nullopt;
      std::optional<Op> inverse = row ? decodeStoredOp(row->inverse) : std::nullopt;
      if (!op || !inverse) continue;
      stored.footprint = footprintOf(*op, *inverse);
    }
    std::optional<std::uint64_t> undoes = stored.undoes;
    auto& done = done_[e.author];
    auto& undone = undone_[e.author];
    auto pop = [&](std::vector<UndoEntry>& list) {
      if (list.empty()) return;
      auto it = std::prev(list.end());
      if (undoes)  // rows from before undo could pass over conflicted ops consumed the newest
        it = std::find_if(list.begin(), list.end(),
                          [&](const UndoEntry& u) { return u.version == *undoes; });
      if (it == list.end()) return;
      if (!undoes) undoes = it->version;
      if (e.kind == LogKind::Undo) forgetFolded(*it);
      undoBytes_ -= it->bytes;
      list.erase(it);
    };
    if (e.kind == LogKind::Op) {
      clearRedo(e.author);
      if (stored.amends && !done.empty() && done.back().inverseVersion == *stored.amends) {
        done.back().folded.push_back(done.back().version);
        done.back().version = e.version;
        foldTiles(done.back(), *stored.footprint, nullptr);
      } else {
        pushUndo(done, e.version, *stored.footprint, std::nullopt);
      }
    } else if (e.kind == LogKind::Undo) {
      pop(done);
      pushUndo(undone, e.version, *stored.footprint, std::nullopt);
    } else if (e.kind == LogKind::Redo) {
      pop(undone);
      pushUndo(done, e.version, *stored.footprint, std::nullopt);
    }
    recordTouch(e.kind, e.version, undoes.value_or(0),
                Author{e.author, e.authorName.empty() ? e.author : e.authorName},
                std::move(*stored.footprint));
  }
}

void Session::recordTouch(LogKind kind, std::uint64_t version, std::uint64_t undoes,
                          const Author& author, Footprint footprint) {
  // An undo that was allowed found its op's part as that op left it (nobody else had touched
  // it since), and leaves it as it was before: the op's touch goes, and the undo adds none, so
  // whoever that op had overwritten can undo again.
  if (kind == LogKind::Undo) {
    std::erase_if(touches_, [&](const Touch& t) { return t.version == undoes; });
    return;
  }
  touches_.push_back({version, author.id, author.name, std::move(footprint)});
  if (touches_.size() > kUndoTailEntries) touches_.erase(touches_.begin());
}

Session::UndoEntry& Session::pushUndo(std::vector<UndoEntry>& list, std::uint64_t version,
                                      Footprint footprint, std::optional<Op> inverse) {
  UndoEntry entry;
  entry.version = version;
  entry.inverseVersion = version;
  entry.footprint = std::move(footprint);
  entry.inverse = std::move(inverse);
  entry.bytes = entry.inverse ? payloadBytes(*entry.inverse) : 0;
  undoBytes_ += entry.bytes;
  list.push_back(std::move(entry));
  if (list.size() > kMaxUndoDepth) {
    undoBytes_ -= list.front().bytes;
    list.erase(list.begin());
  }
  // Over the memory budget the oldest inverses held in memory go back to the store (the
  // entries stay: an undo reads its inverse from the log row), never the newest one.
  while (undoBytes_ > kMaxUndoBytes) {
    UndoEntry* oldest = nullptr;
    for (auto* lists : {&done_, &undone_})
      for (auto& [author, l] : *lists)
        for (UndoEntry& u : l)
          if (u.inverse && (!oldest || u.version < oldest->version)) {
            oldest = &u;
            break;  // each list is ordered by version: its first held entry is its oldest
          }
    if (!oldest || oldest == &list.back()) break;
    undoBytes_ -= oldest->bytes;
    oldest->bytes = 0;
    oldest->inverse.reset();
  }
  return list.back();
}

void Session::clearRedo(const std::string& authorId) {
  auto& undone = undone_[authorId];
  for (const UndoEntry& u : undone) undoBytes_ -= u.bytes;
  undone.clear();
}

void Session::clearUndo() {
  done_.clear();
  undone_.clear();
  touches_.clear();
  undoBytes_ = 0;
}

// ---- Hub --------------------------------------------------------------------------------------

Hub::Hub(Store& store, DocumentListener* listener, Limits limits, std::string ownerToken,
         TaskRunner* actors, TaskRunner* loaders, TaskRunner* heavyActors)
    : store_(store),
      listener_(listener),
      limits_(limits),
      owner_(std::move(ownerToken)),
      actors_(actors ? *actors : inline_),
      loaders_(loaders ? *loaders : inline_),
      heavyActors_(heavyActors ? *heavyActors : actors_) {}

std::int64_t Hub::nextClientId() {
  return nextClient_++;
}

void Hub::registerMesh(const std::string& name, const std::string& docId) {
  std::lock_guard lock(meshMutex_);
  meshes_[name] = docId;
}

bool Hub::hasMesh(const std::string& name, const std::string& docId) const {
  if (name == "sphere" || name == "torus" || name == "vase" || name == "plane") return true;
  std::lock_guard lock(meshMutex_);
  const auto it = meshes_.find(name);
  return it != meshes_.end() && it->second == docId;
}

std::vector<Problem> Hub::checkOpLimits(const Op& op, const std::string& docId) const {
  if (const auto* sketch = std::get_if<SketchFitOp>(&op);
      sketch && sketch->points.size() > limits_.maxStrokePoints)
    return {{"/points", "must hold at most " + std::to_string(limits_.maxStrokePoints) +
                            " points, not " + std::to_string(sketch->points.size())}};
  // A document names only its own uploads: mesh ids are counted (obj-1, obj-2, ...), and one
  // document's editors must not show another document's file.
  auto unknownMesh = [](const std::string& pointer, const std::string& mesh) {
    return std::vector<Problem>{
        {pointer, "no mesh called '" + mesh +
                      "' in this document: sphere, torus, vase, plane, or an obj-N uploaded to it "
                      "(POST /api/docs/{id}/mesh)"}};
  };
  if (const auto* mesh = std::get_if<SetMeshOp>(&op); mesh && !hasMesh(mesh->mesh, docId))
    return unknownMesh("/mesh", mesh->mesh);
  if (const auto* set = std::get_if<SetDocumentOp>(&op); set && !hasMesh(set->scene.mesh, docId))
    return unknownMesh("/scene/mesh", set->scene.mesh);
  return {};
}

Result<Document> Hub::load(const std::string& id, std::uint64_t untilVersion,
                           std::uint64_t* snapshotVersion) {
  return loadDocument(store_, id, untilVersion, snapshotVersion);
}

void Hub::shareStore(Ownership ownership) {
  ownership_ = std::move(ownership);
  lastRenewal_ = std::chrono::steady_clock::now();
}

Result<Fence> Hub::claim(const std::string& id) {
  using namespace std::chrono;
  const Ownership& me = *ownership_;
  const std::int64_t leaseMs = me.lease.count();
  // Past this, a holder that keeps its lease is taken to be alive, however its renewals look.
  const auto giveUp = steady_clock::now() + me.lease + milliseconds(500);
  std::optional<steady_clock::time_point> seenExpiry;
  for (;;) {
    Result<LeaseState> lease =
        store_.acquireLease(id, me.holder, me.restUrl + " " + me.wsUrl, leaseMs);
    if (!lease) return lease.problems();
    if (lease->held) return Fence{me.holder, lease->epoch};
    // Another holder's lease still runs. One that dies stops renewing, and its lease runs out
    // within a lease; one that renews it meanwhile (its expiry moves on) is alive: it keeps the
    // document, and the client is sent there.
    const auto now = steady_clock::now();
    const auto expiry = now + milliseconds(lease->expiresInMs);
    if (seenExpiry && expiry > *seenExpiry + milliseconds(100)) return Problem{"", kMoved};
    if (!seenExpiry || expiry > *seenExpiry) seenExpiry = expiry;
    if (now > giveUp) return Problem{"", kMoved};
    std::this_thread::sleep_for(
        milliseconds(std::clamp<std::int64_t>(lease->expiresInMs + 5, 5, 200)));
  }
}

std::optional<OwnerAddress> Hub::ownerOf(const std::string& id) {
  std::optional<LeaseState> lease = store_.lease(id);
  if (!lease || lease->expiresInMs <= 0) return std::nullopt;
  OwnerAddress out{lease->holder, lease->url, ""};
  if (const std::size_t space = lease->url.find(' '); space != std::string::npos) {
    out.restUrl = lease->url.substr(0, space);
    out.wsUrl = lease->url.substr(space + 1);
  }
  return out;
}

std::vector<std::shared_ptr<Session>> Hub::liveSessions() const {
  std::vector<std::shared_ptr<Session>> out;
  std::lock_guard lock(mutex_);
  for (const auto& [id, slot] : sessions_)
    if (slot.loaded.wait_for(std::chrono::seconds(0)) == std::future_status::ready &&
        slot.loaded.get())
      out.push_back(slot.loaded.get().value());
  return out;
}

void Hub::forgetLost(const std::string& id, const Session* session) {
  std::lock_guard lock(mutex_);
  auto it = sessions_.find(id);
  if (it == sessions_.end() ||
      it->second.loaded.wait_for(std::chrono::seconds(0)) != std::future_status::ready)
    return;
  const Loaded& loaded = it->second.loaded.get();
  if (!loaded || loaded.value().get() != session) return;
  loaded.value()->evicted_ = true;
  sessions_.erase(it);
  if (listener_) listener_->onDocumentEvent(id, events::DocumentForgotten{});
}

int Hub::renewLeases() {
  if (!ownership_) return 0;
  const auto now = std::chrono::steady_clock::now();
  std::vector<std::shared_ptr<Session>> live = liveSessions();
  std::vector<std::string> ids;
  for (const auto& session : live) ids.push_back(session->id());
  Result<std::vector<std::pair<std::string, std::uint64_t>>> held =
      store_.renewLeases(ownership_->holder, ids, ownership_->lease.count());
  std::set<std::string> kept;
  if (held) {
    lastRenewal_ = now;
    for (const auto& [id, epoch] : held.value()) kept.insert(id + "#" + std::to_string(epoch));
  } else if (now - lastRenewal_ < ownership_->lease) {
    return 0;  // the store did not answer; the leases still run: try again next time
  }
  // Taken over (or deleted) meanwhile, or the store unreachable for longer than a lease (the
  // leases may have been taken since): the actor refuses from now on and closes its clients.
  int lost = 0;
  for (const auto& session : live) {
    if (kept.contains(session->id() + "#" + std::to_string(session->fence_.epoch))) continue;
    ++lost;
    session->post([session] { session->loseOwnership(); });
  }
  return lost;
}

void Hub::releaseLeases() {
  if (!ownership_) return;
  for (const auto& session : liveSessions())
    (void)store_.releaseLease(session->id(), session->fence_);
}

Hub::Loaded Hub::loadSession(const std::string& id, bool replica) {
  std::optional<DocumentRecord> record = store_.findDocument(id);
  if (!record) return Problem{"", kNotFound};
  // In a cluster the lease comes first: what is loaded after it is all the previous owner
  // committed (its commits hold the lease row until they end).
  Fence fence;
  if (ownership_ && !replica) {
    Result<Fence> claimed = claim(id);
    if (!claimed) return claimed.problems();
    fence = claimed.value();
    record = store_.findDocument(id);
    if (!record) return Problem{"", kNotFound};
  }
  std::uint64_t snapshotVersion = 0;
  Result<Document> doc = load(id, UINT64_MAX, &snapshotVersion);
  if (!doc) return doc.problems();
  const std::uint64_t version = doc->version;
  // The record's name is the document's (Session::rename changes both, and only the record's is
  // stored).
  doc->name = record->name;
  // A replica never edits: it needs no undo lists, so not the log's end they are built from.
  const std::vector<LogEntry> tail =
      replica ? std::vector<LogEntry>()
              : store_.log(id, version > kUndoTailEntries ? version - kUndoTailEntries : 0, version,
                           SIZE_MAX, LogColumns::Metadata);
  auto session = std::make_shared<Session>(*record, std::move(doc.value()), tail, store_, listener_,
                                           actors_, limits_, snapshotVersion, &heavyActors_);
  session->fence_ = fence;
  if (replica)
    session->lost_ = true;  // it refuses every edit with kMoved
  else
    session->onLost_ = [this, id, raw = session.get()] { forgetLost(id, raw); };
  return session;
}

Result<std::shared_ptr<Session>> Hub::openForReading(const std::string& id) {
  if (!ownership_) return open(id);
  {
    std::lock_guard lock(mutex_);
    if (auto it = sessions_.find(id);
        it != sessions_.end() &&
        it->second.loaded.wait_for(std::chrono::seconds(0)) == std::future_status::ready &&
        it->second.loaded.get())
      return it->second.loaded.get();
  }
  try {
    return loadSession(id, true);
  } catch (...) {
    return Problem{"", "loading the document failed: " + logUnexpected("a document read")};
  }
}

std::pair<std::shared_future<Hub::Loaded>, std::shared_ptr<std::promise<Hub::Loaded>>> Hub::slotFor(
    const std::string& id) {
  std::lock_guard lock(mutex_);
  if (auto it = sessions_.find(id); it != sessions_.end()) return {it->second.loaded, nullptr};
  auto promise = std::make_shared<std::promise<Loaded>>();
  std::shared_future<Loaded> loaded = promise->get_future().share();
  sessions_[id] = Slot{loaded};
  return {loaded, promise};
}

void Hub::finishLoad(const std::string& id, const std::shared_ptr<std::promise<Loaded>>& promise) {
  // Outside every lock: a heavy load delays only those who wait for this document.
  Loaded loaded = Problem{"", kNotFound};
  try {
    loaded = loadSession(id);
  } catch (...) {
    loaded = Problem{"", "loading the document failed: " + logUnexpected("a document load")};
  }
  if (!loaded) {
    // Failed loads are not kept: the next open tries again.
    std::lock_guard lock(mutex_);
    sessions_.erase(id);
  }
  promise->set_value(std::move(loaded));
}

Result<std::shared_ptr<Session>> Hub::open(const std::string& id) {
  for (;;) {
    auto [loaded, promise] = slotFor(id);
    if (promise) finishLoad(id, promise);
    Loaded session = loaded.get();
    if (!session) return session;
    // Taken from its slot, it is held: eviction (under the same lock) leaves a held session
    // alone. One evicted in between is loaded again.
    std::lock_guard lock(mutex_);
    if (!session.value()->evicted_) return session;
  }
}

void Hub::openAsync(const std::string& id, std::function<void(Loaded)> done) {
  {
    std::unique_lock lock(mutex_);
    if (auto it = sessions_.find(id);
        it != sessions_.end() &&
        it->second.loaded.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
      Loaded session = it->second.loaded.get();
      lock.unlock();
      return done(std::move(session));
    }
  }
  loaders_.post([this, id, done = std::move(done)] { done(open(id)); });
}

int Hub::evictIdle(std::chrono::steady_clock::duration idleFor) {
  const auto now = std::chrono::steady_clock::now();
  std::vector<std::shared_ptr<Session>> evicted;
  {
    std::lock_guard lock(mutex_);
    for (auto it = sessions_.begin(); it != sessions_.end();) {
      if (it->second.loaded.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
        ++it;
        continue;
      }
      const Loaded& loaded = it->second.loaded.get();
      // use_count 1: only the slot's result holds it (no connection, no request, no command).
      if (!loaded || loaded.value().use_count() != 1 || loaded.value()->clientCount() != 0 ||
          !loaded.value()->quiet() || now - loaded.value()->lastActive() < idleFor) {
        ++it;
        continue;
      }
      loaded.value()->evicted_ = true;
      evicted.push_back(loaded.value());
      it = sessions_.erase(it);
    }
    if (listener_)
      for (const auto& s : evicted)
        listener_->onDocumentEvent(s->id(), events::DocumentForgotten{});
  }
  // The next node to be asked for them need not wait for the leases to run out.
  if (ownership_)
    for (const auto& s : evicted) (void)store_.releaseLease(s->id(), s->fence_);
  return static_cast<int>(evicted.size());
}

std::size_t Hub::liveCount() const {
  std::lock_guard lock(mutex_);
  return sessions_.size();
}

std::shared_ptr<Session> Hub::liveSession(const std::string& id) const {
  std::lock_guard lock(mutex_);
  const auto it = sessions_.find(id);
  if (it == sessions_.end() ||
      it->second.loaded.wait_for(std::chrono::seconds(0)) != std::future_status::ready)
    return nullptr;
  const auto& loaded = it->second.loaded.get();
  return loaded ? loaded.value() : nullptr;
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

Result<bool> Hub::remove(const std::string& id, const VersionPrecondition& precondition,
                         OpOutcome* refused) {
  std::shared_ptr<Session> session;
  if (precondition.anyOf) {
    // Checked on the session's actor (loaded for it when nobody has the document open), where
    // no write can come between the check and the removal.
    Result<std::shared_ptr<Session>> live = open(id);
    if (!live) return live.problems();
    OpOutcome checked = live.value()->retireForDeletion(precondition);
    if (!checked.ok) {
      if (refused) *refused = std::move(checked);
      return false;
    }
  }
  {
    std::lock_guard lock(mutex_);
    if (auto it = sessions_.find(id); it != sessions_.end()) {
      if (it->second.loaded.wait_for(std::chrono::seconds(0)) == std::future_status::ready &&
          it->second.loaded.get()) {
        session = it->second.loaded.get().value();
        session->evicted_ = true;
      }
      sessions_.erase(it);
    }
    if (listener_) listener_->onDocumentEvent(id, events::DocumentForgotten{});
  }
  Result<bool> removed = store_.deleteDocument(id);
  if (session) session->postCloseAll(kDocumentDeletedCloseCode, "the document was deleted");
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
    // The nodes of a cluster start together on an empty database: another made it first.
    if (!made && store_.findDocument(id)) continue;
    if (!made) return made.problems();
    ++created;
  }
  return created;
}

Result<Document> Hub::documentAt(const std::string& id, std::uint64_t version) {
  std::optional<DocumentRecord> record = store_.findDocument(id);
  if (!record) return Problem{"", kNotFound};
  if (version > record->version)
    return Problem{"/version", "the document is at version " + std::to_string(record->version)};
  return load(id, version);
}

}  // namespace glint::server
