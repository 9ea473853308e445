#include "glint/server/frame_service.h"

#include "unexpected.h"

#include <algorithm>
#include <cstring>
#include <future>

#include "glint/core/evaluator.h"
#include "glint/renderer/frame_encoder.h"
#include "glint/renderer/render_thread.h"
#include "glint/server/session.h"

namespace glint::server {

namespace {

using Clock = std::chrono::steady_clock;

std::uint64_t wallMicros() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

template <typename T>
void putLe(std::uint8_t* out, T value) {
  for (std::size_t i = 0; i < sizeof(T); ++i)
    out[i] = static_cast<std::uint8_t>(static_cast<std::uint64_t>(value) >> (8 * i));
}

}  // namespace

void writeFrameHeader(const FrameHeader& h, std::uint8_t* out) {
  out[0] = 1;
  out[1] = h.view;
  out[2] = static_cast<std::uint8_t>(h.format);
  out[3] = static_cast<std::uint8_t>((h.exact ? 1 : 0) | ((h.divisor - 1) & 3) << 1);
  putLe(out + 4, h.frameNumber);
  putLe(out + 8, h.documentVersion);
  putLe(out + 16, h.serverTimeUs);
  putLe(out + 24, h.width);
  putLe(out + 26, h.height);
}

void setFrameNumber(std::vector<std::uint8_t>& frame, std::uint32_t number) {
  if (frame.size() >= kFrameHeaderBytes) putLe(frame.data() + 4, number);
}

renderer::RenderRequest renderRequestFor(const protocol::ViewMessage& view,
                                         protocol::ViewKind kind) {
  renderer::RenderRequest r;
  r.view =
      kind == protocol::ViewKind::Model ? renderer::ViewCode::Model : renderer::ViewCode::Plane;
  r.width = view.width;
  r.height = view.height;
  r.camera = view.camera;
  r.light = view.light;
  r.localLight = view.localLight;
  r.planeExtent = view.planeExtent;
  if (kind == protocol::ViewKind::Plane && view.planeSize) r.width = r.height = *view.planeSize;
  r.srgb8 = true;
  return r;
}

protocol::PickResultMessage pickAt(renderer::Renderer& renderer, const Document& doc,
                                   const protocol::ViewMessage& view, int x, int y) {
  protocol::PickResultMessage result;
  if (x < 0 || y < 0 || x >= view.width || y >= view.height) {
    result.reason = "outside the view";
    return result;
  }
  if (Result<bool> set = renderer.setDocument(doc); !set) {
    result.reason = set.error();
    return result;
  }
  renderer::RenderRequest request = renderRequestFor(view, protocol::ViewKind::Model);
  request.view = renderer::ViewCode::GBuffer;
  Result<renderer::GBuffer> g = renderer.renderGBuffer(request);
  if (!g) {
    result.reason = g.error();
    return result;
  }
  const std::size_t i = (static_cast<std::size_t>(y) * g->width + x) * 4;
  if (g->normal[i + 3] < 0.5f) return result;
  auto at = [&](const std::vector<float>& v) { return Vec3(v[i], v[i + 1], v[i + 2]); };
  Vec3 light =
      view.light ? *view.light
                 : (doc.scene.lights.empty() ? Vec3(0, 0, 1) : doc.scene.lights.front().direction);
  ShadingInputs in{at(g->normal), at(g->tangent), light, at(g->view)};
  in = withTangentRotation(doc.scene, in);
  const HighlightEvaluator evaluator(doc.highlight);
  const HighlightSample s = evaluator.sample(in);
  protocol::PickHit& hit = result.hit.emplace();
  hit.position = at(g->position);
  hit.normal = s.frame.normal;
  hit.tangent = s.frame.tangent;
  hit.dominant = s.dominant;
  for (int k = 0; k < s.weights.count; ++k) hit.weights.push_back(s.weights[k]);
  hit.plane = Vec2(s.plane.x, s.plane.y);
  hit.inside = s.inside;
  hit.color = s.color;
  hit.intensity = s.intensity;
  hit.highlight = s.highlight;
  return result;
}

std::future<Result<renderer::Frame>> RenderThreadQueue::draw(std::shared_ptr<const Document> doc,
                                                             renderer::RenderRequest request) {
  return render_.submit([doc = std::move(doc), request = std::move(request)](
                            renderer::Renderer& r) -> Result<renderer::Frame> {
    if (Result<bool> set = r.setDocument(*doc); !set) return set.problems();
    return r.render(request);
  });
}

void RenderThreadQueue::pickLater(std::function<void(const Picker&)> job) {
  render_.submit([job = std::move(job)](renderer::Renderer& r) {
    job([&r](const Document& doc, const protocol::ViewMessage& view, int x, int y) {
      return pickAt(r, doc, view, x, y);
    });
    return true;
  });
}

// ---- the quality ladder -------------------------------------------------------------------------

void QualityLadder::moveTo(int divisor) {
  divisor_ = divisor;
  fresh_ = true;
  streak_ = 0;
}

void QualityLadder::record(int divisor, Micros cost) {
  divisor = std::clamp(divisor, 1, kLastRung);
  if (divisor != divisor_) {
    moveTo(divisor);
    sinceUp_ = -1;
  }
  const double sample = static_cast<double>(cost.count());
  estimateUs_ = fresh_ ? sample : (estimateUs_ + sample) / 2;
  fresh_ = false;
  if (sinceUp_ >= 0) ++sinceUp_;
  const double target = static_cast<double>(target_.count());
  auto pixelsRatio = [](int from, int to) {  // pixels at rung `to` over pixels at rung `from`
    return static_cast<double>(from * from) / static_cast<double>(to * to);
  };
  if (estimateUs_ > target) {
    if (divisor_ == kLastRung) return;
    if (sinceUp_ >= 0 && sinceUp_ <= kProbeWindow)
      probeAfter_ = std::min(2 * probeAfter_, kMaxProbeAfter);  // the step up did not hold
    int down = divisor_ + 1;
    while (down < kLastRung && estimateUs_ * pixelsRatio(divisor_, down) > target) ++down;
    moveTo(down);
    sinceUp_ = -1;
    return;
  }
  if (divisor_ == 1) return;
  const bool aboveFits = estimateUs_ * pixelsRatio(divisor_, divisor_ - 1) <= kUpMargin * target;
  const bool wellUnder = estimateUs_ <= target / 2;
  streak_ = aboveFits || wellUnder ? streak_ + 1 : 0;
  if (streak_ >= (aboveFits ? kUpAfter : probeAfter_)) {
    moveTo(divisor_ - 1);
    sinceUp_ = 0;
  }
  // A rung held for long after a step up was a step up that worked: probes are cheap again.
  if (sinceUp_ > 4 * kProbeWindow) probeAfter_ = kFirstProbeAfter;
}

// ---- the scheduler ------------------------------------------------------------------------------

/// One render of one stream's view, and who receives it.
namespace {

/// `b` is `a` with its views listed in another order (and nothing else changed).
bool sameViewsReordered(const protocol::ViewMessage& a, const protocol::ViewMessage& b) {
  if (a.views == b.views ||
      !std::is_permutation(a.views.begin(), a.views.end(), b.views.begin(), b.views.end()))
    return false;
  protocol::ViewMessage reordered = a;
  reordered.views = b.views;
  return reordered == b;
}

}  // namespace

struct FrameService::Job {
  std::int64_t source = 0;
  /// Where its view stands in its stream's `views` (0: the one the artist looks at): drawn and
  /// sent in that order, before the size decides.
  int rank = 0;
  std::vector<std::int64_t> alsoFor;  ///< other streams with an identical view: one render for all
  std::string docId;
  protocol::ViewMessage viewParams;
  int view = 0;
  bool exactOnly = false;  ///< re-encode the last picture colour-exact; no render
  bool lossless = false;   ///< encode this render colour-exact (quality "exact", or at rest)
  bool moving = false;     ///< a frame of a movement: its cost is a sample for the ladder
  int divisor = 1;         ///< the ladder rung it is drawn at (1: full resolution)
  protocol::LossyFormat format = protocol::LossyFormat::Webp;
  std::shared_ptr<const Document> doc;
  renderer::RenderRequest request;
  std::uint64_t viewRev = 0;
  std::vector<std::shared_ptr<ClientSink>> watchers;
  std::future<Result<renderer::Frame>> frame;
  std::shared_ptr<const std::vector<std::uint8_t>> rgba;
  int width = 0, height = 0;
  std::uint64_t version = 0;
};

FrameService::FrameService(RenderQueue& render, FrameOptions options, Threading threading,
                           ForegroundGate* foreground)
    : render_(render), options_(options), foreground_(foreground) {
  if (threading == Threading::OwnThread) thread_ = std::thread([this] { run(); });
}

FrameService::~FrameService() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void FrameService::onDocumentEvent(const std::string& docId, const DocumentEvent& event) {
  std::visit(
      [&](const auto& e) {
        using E = std::decay_t<decltype(e)>;
        if constexpr (std::is_same_v<E, events::ClientJoined>)
          attach(e.client, docId, e.doc, e.sink);
        else if constexpr (std::is_same_v<E, events::ClientLeft>)
          detach(e.client);
        else if constexpr (std::is_same_v<E, events::FollowChanged>)
          follow(e.client, e.target);
        else if constexpr (std::is_same_v<E, events::DocumentPending>)
          documentPending(docId, e.doc, e.dragging);
        else if constexpr (std::is_same_v<E, events::DocumentCommitted>)
          documentChanged(docId, e.doc, e.pixels, e.dragging);
        else if constexpr (std::is_same_v<E, events::DocumentForgotten>)
          forgetDocument(docId);
        // A version named or a comment resolved shows nothing new.
      },
      event);
}

void FrameService::attach(std::int64_t client, const std::string& docId,
                          std::shared_ptr<const Document> doc, std::weak_ptr<ClientSink> sink) {
  std::lock_guard lock(mutex_);
  Client& c = clients_[client];
  c.docId = docId;
  c.sink = std::move(sink);
  for (ViewStream& stream : c.streams) stream.ladder = QualityLadder(options_.movingFrameTarget);
  if (!docs_.count(docId)) docs_[docId] = std::move(doc);
}

void FrameService::detach(std::int64_t client) {
  std::lock_guard lock(mutex_);
  clients_.erase(client);
  picks_.erase(client);  // a pick under way still answers; its reply finds the sink gone
  for (auto& [id, c] : clients_)
    if (c.following == client) {
      c.following.reset();
      dirty_ = true;
    }
  wake_.notify_all();
}

void FrameService::setView(std::int64_t client, const protocol::ViewMessage& view) {
  std::lock_guard lock(mutex_);
  auto it = clients_.find(client);
  if (it == clients_.end()) return;
  if (it->second.view && *it->second.view == view) return;  // nothing visible changed
  if (it->second.view && sameViewsReordered(*it->second.view, view)) {
    // Only the order of the views changed (the artist looks at the other one now): it decides
    // which is drawn and sent first from the next round on; nothing is drawn for it.
    it->second.view = view;
    return;
  }
  // A movement changes only where the light or the camera is (or the plane's extent, which a
  // curve's drag may move): anything else is a new view, drawn at full resolution.
  bool moved = false;
  if (it->second.view) {
    protocol::ViewMessage unmoved = view;
    unmoved.camera = it->second.view->camera;
    unmoved.light = it->second.view->light;
    unmoved.localLight = it->second.view->localLight;
    unmoved.planeExtent = it->second.view->planeExtent;
    moved = unmoved == *it->second.view;
  }
  it->second.view = view;
  ++it->second.viewRev;
  if (!moved) it->second.settledViewRev = it->second.viewRev;
  dirty_ = true;
  wake_.notify_all();
}

void FrameService::follow(std::int64_t client, std::optional<std::int64_t> target) {
  std::lock_guard lock(mutex_);
  auto it = clients_.find(client);
  if (it == clients_.end()) return;
  if (target) {
    auto t = clients_.find(*target);
    if (t == clients_.end() || t->second.docId != it->second.docId || *target == client) return;
  }
  it->second.following = target;
  // A new watcher of a stream needs a picture even if the stream has not changed.
  const std::int64_t source = sourceOf(client);
  auto s = clients_.find(source);
  if (s != clients_.end())
    for (ViewStream& stream : s->second.streams) stream.renderedVersion = UINT64_MAX;
  dirty_ = true;
  wake_.notify_all();
}

void FrameService::documentChanged(const std::string& docId, std::shared_ptr<const Document> doc,
                                   bool pixels, bool dragging) {
  // Frames are handed to sinks under the lock (sendFrame only posts to the socket's strand), so
  // a socket gets them in the order this service decided, held ones included.
  std::lock_guard lock(mutex_);
  const std::uint64_t committed = doc->version;
  if (auto p = pending_.find(docId); p != pending_.end()) {
    if (p->second->version > committed) {
      // The pending version was never committed: its pictures must not be shown, and the
      // version number will be used again, so every stream of the document draws again.
      pixels = true;
      for (auto& [id, c] : clients_)
        if (c.docId == docId)
          for (ViewStream& stream : c.streams) {
            stream.renderedVersion = UINT64_MAX;
            stream.lastRgba.reset();
            stream.exactSent = true;
          }
    }
    pending_.erase(p);
  }
  if (dragging)
    draggedVersion_[docId] = committed;
  else if (auto d = draggedVersion_.find(docId);
           d != draggedVersion_.end() && d->second <= committed)
    draggedVersion_.erase(d);
  docs_[docId] = std::move(doc);
  // Held frames up to the committed version go now; newer ones (a failed commit's) are dropped.
  for (auto it = held_.begin(); it != held_.end();) {
    if (it->docId != docId) {
      ++it;
      continue;
    }
    if (it->version <= committed) {
      stats_.sent += it->watchers.size();
      for (auto& sink : it->watchers) sink->sendFrame(it->view, it->message);
      startSendsLocked(it->sources, it->view, it->watchers);
    } else {
      ++stats_.dropped;
    }
    it = held_.erase(it);
  }
  if (pixels) {
    dirty_ = true;
    wake_.notify_all();
  }
}

void FrameService::documentPending(const std::string& docId, std::shared_ptr<const Document> doc,
                                   bool dragging) {
  std::lock_guard lock(mutex_);
  if (dragging)
    draggedVersion_[docId] = doc->version;
  else
    draggedVersion_.erase(docId);
  pending_[docId] = std::move(doc);
  dirty_ = true;
  wake_.notify_all();
}

void FrameService::forgetDocument(const std::string& docId) {
  std::lock_guard lock(mutex_);
  docs_.erase(docId);
  pending_.erase(docId);
  draggedVersion_.erase(docId);
  std::erase_if(held_, [&](const HeldFrame& h) { return h.docId == docId; });
}

void FrameService::wake() {
  std::lock_guard lock(mutex_);
  endSendsLocked();
  dirty_ = true;
  wake_.notify_all();
}

namespace {

protocol::PickResultMessage noPick(std::string reason) {
  protocol::PickResultMessage result;
  result.reason = std::move(reason);
  return result;
}

}  // namespace

void FrameService::pick(std::int64_t client, int x, int y,
                        std::function<void(protocol::PickResultMessage)> reply) {
  std::shared_ptr<PendingPick> slot;
  std::function<void(protocol::PickResultMessage)> replaced;
  {
    std::unique_lock lock(mutex_);
    auto it = clients_.find(sourceOf(client));
    if (it == clients_.end() || !it->second.view) {
      lock.unlock();
      reply(noPick("send a view message first"));
      return;
    }
    // One pick per client waits for the render thread; a newer one takes its place (newest
    // wins), and the one it replaced is answered at once.
    std::shared_ptr<PendingPick>& waiting = picks_[client];
    // The slot locked here must outlive the lock: a slot the render thread has taken is
    // replaced below, and this may be its last owner (ThreadSanitizer found it freed under the
    // lock).
    const std::shared_ptr<PendingPick> locked = waiting;
    std::lock_guard pickLock(locked ? locked->mutex : pickMutexForNew_);
    if (waiting && !waiting->taken) {
      replaced = std::move(waiting->reply);
      waiting->x = x;
      waiting->y = y;
      waiting->reply = std::move(reply);
      waiting->doc = docs_[it->second.docId];
      waiting->view = *it->second.view;
    } else {
      waiting = std::make_shared<PendingPick>();
      waiting->x = x;
      waiting->y = y;
      waiting->reply = std::move(reply);
      waiting->doc = docs_[it->second.docId];
      waiting->view = *it->second.view;
      slot = waiting;
    }
  }
  if (replaced) {
    replaced(noPick("a newer pick of this client replaced it"));
    return;
  }
  render_.pickLater([slot](const RenderQueue::Picker& pickAtPixel) {
    PendingPick pick;
    {
      std::lock_guard lock(slot->mutex);
      slot->taken = true;
      pick.x = slot->x;
      pick.y = slot->y;
      pick.reply = std::move(slot->reply);
      pick.doc = std::move(slot->doc);
      pick.view = slot->view;
    }
    if (!pick.doc) return pick.reply(noPick("no document to pick on"));
    pick.reply(pickAtPixel(*pick.doc, pick.view, pick.x, pick.y));
  });
}

FrameService::Stats FrameService::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

std::uint64_t FrameService::committedVersionLocked(const std::string& docId) const {
  const auto it = docs_.find(docId);
  return it != docs_.end() && it->second ? it->second->version : 0;
}

Clock::time_point FrameService::measureNow() const {
  return options_.clock ? options_.clock() : Clock::now();
}

void FrameService::startSendsLocked(const std::vector<std::int64_t>& sources, int view,
                                    const std::vector<std::shared_ptr<ClientSink>>& watchers) {
  const Clock::time_point now = measureNow();
  for (std::int64_t source : sources) {
    auto it = clients_.find(source);
    if (it == clients_.end()) continue;
    ViewStream& stream = it->second.streams[view];
    stream.sendStartedAt = now;
    stream.sendingTo.assign(watchers.begin(), watchers.end());
  }
}

void FrameService::endSendsLocked() {
  const Clock::time_point now = measureNow();
  for (auto& [id, c] : clients_)
    for (int v = 0; v < 2; ++v) {
      ViewStream& stream = c.streams[v];
      if (!stream.sendStartedAt) continue;
      const bool taken =
          std::any_of(stream.sendingTo.begin(), stream.sendingTo.end(), [&](auto& w) {
            auto sink = w.lock();
            return sink && sink->frameSlotFree(v);
          });
      if (!taken) continue;
      stream.lastSend =
          std::chrono::duration_cast<std::chrono::microseconds>(now - *stream.sendStartedAt);
      stream.sendStartedAt.reset();
      stream.sendingTo.clear();
    }
}

std::int64_t FrameService::sourceOf(std::int64_t id) const {
  // Follow chains end at a client that follows nobody; a cycle (A follows B follows A) ends at
  // the client where it closes.
  std::int64_t current = id;
  for (std::size_t hops = 0; hops <= clients_.size(); ++hops) {
    auto it = clients_.find(current);
    if (it == clients_.end() || !it->second.following) return current;
    const std::int64_t next = *it->second.following;
    if (next == id || !clients_.count(next)) return current;
    current = next;
  }
  return current;
}

std::vector<FrameService::Job> FrameService::collectJobsLocked(Clock::time_point now,
                                                               Clock::time_point& nextWake) {
  // Watchers per stream source.
  std::map<std::int64_t, std::vector<std::shared_ptr<ClientSink>>> watchers;
  for (const auto& [id, c] : clients_)
    if (auto sink = c.sink.lock()) watchers[sourceOf(id)].push_back(std::move(sink));

  std::vector<Job> jobs;
  for (auto& [source, sinks] : watchers) {
    Client& c = clients_[source];
    if (!c.view) continue;
    // The newest document: the one being committed if there is one.
    auto docIt = pending_.find(c.docId);
    if (docIt == pending_.end()) docIt = docs_.find(c.docId);
    if (docIt == docs_.end() || !docIt->second) continue;
    const std::shared_ptr<const Document>& doc = docIt->second;
    for (std::size_t rank = 0; rank < c.view->views.size(); ++rank) {
      const protocol::ViewKind kind = c.view->views[rank];
      const int v = kind == protocol::ViewKind::Model ? 0 : 1;
      ViewStream& stream = c.streams[v];
      // One frame in flight per socket: a stream whose every watcher still has a frame waiting
      // is not drawn now; the sink's wake() brings the scheduler back.
      const bool someoneCanTake =
          std::any_of(sinks.begin(), sinks.end(), [&](auto& s) { return s->frameSlotFree(v); });
      if (!someoneCanTake) continue;
      const bool versionChanged = stream.renderedVersion != doc->version;
      const bool viewChanged = stream.renderedViewRev != c.viewRev;
      // The resting frame of a picture drawn at a reduced rung is drawn again at full size.
      const bool restReduced = !versionChanged && !viewChanged && stream.lastRgba &&
                               stream.lastDivisor > 1 && now >= stream.restAt &&
                               stream.lastVersion <= committedVersionLocked(c.docId);
      Job job;
      job.source = source;
      job.rank = static_cast<int>(rank);
      job.docId = c.docId;
      job.view = v;
      job.watchers = sinks;
      job.format = c.view->format;
      if (versionChanged || viewChanged || restReduced) {
        // Moving: only the light or the camera changed since the last picture (no other change
        // of the view is still undrawn), or the document changed by a drag's step.
        const auto dragged = draggedVersion_.find(c.docId);
        const bool moving =
            !restReduced && ((viewChanged && stream.renderedViewRev >= c.settledViewRev) ||
                             (versionChanged && dragged != draggedVersion_.end() &&
                              dragged->second == doc->version));
        const bool ladder =
            moving && c.view->ladder && c.view->quality != protocol::FrameQuality::Exact;
        const bool lossless = c.view->quality == protocol::FrameQuality::Exact ||
                              (restReduced && c.view->quality == protocol::FrameQuality::Auto);
        // Streams that show the same document through the same view (a review where everyone
        // kept the default camera) share one render and one encode, at the first one's rung.
        auto same = std::find_if(jobs.begin(), jobs.end(), [&](const Job& j) {
          return !j.exactOnly && j.view == v && j.docId == c.docId && j.viewParams == *c.view &&
                 j.doc == doc && j.moving == ladder && j.lossless == lossless;
        });
        stream.renderedVersion = doc->version;
        stream.renderedViewRev = c.viewRev;
        if (!restReduced) stream.restAt = now + options_.restDelay;
        if (same != jobs.end()) {
          same->alsoFor.push_back(source);
          for (auto& sink : sinks) same->watchers.push_back(sink);
          stream.exactSent = same->lossless || c.view->quality == protocol::FrameQuality::Lossy;
          continue;
        }
        job.viewParams = *c.view;
        job.doc = doc;
        job.request = renderRequestFor(*c.view, kind);
        job.viewRev = c.viewRev;
        job.lossless = lossless;
        job.moving = ladder;
        job.divisor = ladder ? stream.ladder.divisor() : 1;
        job.request.width = ladderSide(job.request.width, job.divisor);
        job.request.height = ladderSide(job.request.height, job.divisor);
        stream.exactSent = job.lossless || c.view->quality == protocol::FrameQuality::Lossy;
        jobs.push_back(std::move(job));
      } else if (stream.lastDivisor > 1 && stream.lastRgba) {
        if (now < stream.restAt) nextWake = std::min(nextWake, stream.restAt);
        // else the commit's documentChanged wakes the scheduler
      } else if (!stream.exactSent && stream.lastRgba) {
        // The resting frame of a picture whose version is being committed waits for the commit.
        if (now >= stream.restAt && stream.lastVersion <= committedVersionLocked(c.docId)) {
          auto same = std::find_if(jobs.begin(), jobs.end(), [&](const Job& j) {
            return j.exactOnly && j.view == v && j.rgba == stream.lastRgba;
          });
          stream.exactSent = true;
          if (same != jobs.end()) {
            for (auto& sink : sinks) same->watchers.push_back(sink);
            continue;
          }
          job.exactOnly = true;
          job.rgba = stream.lastRgba;
          job.width = stream.lastWidth;
          job.height = stream.lastHeight;
          job.version = stream.lastVersion;
          stream.exactSent = true;
          jobs.push_back(std::move(job));
        } else if (now < stream.restAt) {
          nextWake = std::min(nextWake, stream.restAt);
        }  // else the commit's documentChanged wakes the scheduler
      }
    }
  }
  return jobs;
}

void FrameService::run() {
  for (;;) {
    try {
      if (!serveOnce()) return;
    } catch (...) {
      // A frame lost; the streams draw again on their next change.
      logUnexpected("the frame service");
    }
  }
}

bool FrameService::serveOnce() {
  std::vector<Job> jobs;
  {
    std::unique_lock lock(mutex_);
    Clock::time_point nextWake = Clock::now() + std::chrono::hours(1);
    for (;;) {
      if (stopping_) return false;
      dirty_ = false;
      jobs = collectJobsLocked(Clock::now(), nextWake);
      if (!jobs.empty()) break;
      wake_.wait_until(lock, nextWake, [&] { return stopping_ || dirty_; });
      nextWake = Clock::now() + std::chrono::hours(1);
    }
  }
  serveJobs(jobs);
  return true;
}

int FrameService::serveDue(Clock::time_point now) {
  std::vector<Job> jobs;
  {
    std::lock_guard lock(mutex_);
    Clock::time_point nextWake = now + std::chrono::hours(1);
    dirty_ = false;
    jobs = collectJobsLocked(now, nextWake);
  }
  serveJobs(jobs);
  return static_cast<int>(jobs.size());
}

void FrameService::serveJobs(std::vector<Job>& jobs) {
  std::optional<ForegroundGate::Scope> foreground;
  if (foreground_ && !jobs.empty()) foreground.emplace(foreground_);
  {
    // The render thread and this one serve jobs in order. First the view each stream lists
    // first (the one its artist looks at: the studio lists the 3D view first while the pointer
    // works there or on the light, the plane view while it sketches or paints), then shortest
    // first: serving the smallest picture first (a plane view of a few hundred pixels beside a
    // 1280 x 1024 model view) gives the least mean wait over all frames; the big one waits for a
    // draw of a few milliseconds. Resting re-encodes (no draw, the slowest encode) go last.
    std::stable_sort(jobs.begin(), jobs.end(), [](const Job& a, const Job& b) {
      auto cost = [](const Job& j) {
        return j.exactOnly ? INT64_MAX : std::int64_t{j.request.width} * j.request.height;
      };
      if (a.exactOnly != b.exactOnly) return b.exactOnly;
      if (a.rank != b.rank) return a.rank < b.rank;
      return cost(a) < cost(b);
    });
    // A frame's cost, for the ladder, runs from here (its draw may wait for the round's earlier
    // draws, which is time it takes too) to its encode's end, plus the stream's last send.
    const Clock::time_point roundStart = measureNow();
    // Queue every draw at once: the render thread draws job i+1 while this thread encodes job i.
    for (Job& job : jobs) {
      if (job.exactOnly) continue;
      job.frame = render_.draw(job.doc, job.request);
    }
    for (Job& job : jobs) {
      bool lossless = job.lossless || job.exactOnly;
      if (!job.exactOnly) {
        Result<renderer::Frame> frame = job.frame.get();
        if (!frame) continue;  // a document the renderer refuses: nothing to show
        job.width = frame->width;
        job.height = frame->height;
        job.version = job.doc->version;
        job.rgba = std::make_shared<const std::vector<std::uint8_t>>(std::move(frame->rgba8));
      }
      renderer::ImageRgba8 image{job.width, job.height,
                                 std::vector<std::uint8_t>(job.rgba->begin(), job.rgba->end())};
      renderer::EncodeOptions encode;
      FrameFormatCode code = FrameFormatCode::WebpLossy;
      if (lossless) {
        encode.format = renderer::FrameFormat::WebpLossless;
        encode.losslessLevel = options_.losslessLevel;
        code = FrameFormatCode::WebpLossless;
      } else if (job.format == protocol::LossyFormat::Jpeg) {
        encode.format = renderer::FrameFormat::Jpeg;
        encode.quality = options_.lossyQuality;
        code = FrameFormatCode::Jpeg;
      } else {
        encode.format = renderer::FrameFormat::WebpLossy;
        encode.quality = options_.lossyQuality;
        encode.webpMethod = options_.webpMethod;
      }
      Result<std::vector<std::uint8_t>> bytes = renderer::encodeFrame(image, encode);
      if (!bytes) continue;
      auto message = std::make_shared<std::vector<std::uint8_t>>(kFrameHeaderBytes + bytes->size());
      FrameHeader header;
      header.view = static_cast<std::uint8_t>(job.view);
      header.format = code;
      header.exact = lossless;
      header.documentVersion = job.version;
      header.serverTimeUs = wallMicros();
      header.width = static_cast<std::uint16_t>(job.width);
      header.height = static_cast<std::uint16_t>(job.height);
      header.divisor = static_cast<std::uint8_t>(job.exactOnly ? 1 : job.divisor);
      writeFrameHeader(header, message->data());
      std::memcpy(message->data() + kFrameHeaderBytes, bytes->data(), bytes->size());
      const auto renderAndEncode =
          std::chrono::duration_cast<std::chrono::microseconds>(measureNow() - roundStart);
      std::lock_guard lock(mutex_);
      if (job.exactOnly)
        ++stats_.exact;
      else
        ++stats_.rendered;
      if (job.divisor > 1) ++stats_.reduced;
      if (!job.exactOnly) job.alsoFor.push_back(job.source);
      const std::vector<std::int64_t> sources =
          job.exactOnly ? std::vector<std::int64_t>{job.source} : job.alsoFor;
      // A picture of the version being committed waits for documentChanged; one of a version
      // whose commit failed meanwhile (neither committed nor pending) is never shown.
      if (job.version > committedVersionLocked(job.docId)) {
        const auto p = pending_.find(job.docId);
        if (job.exactOnly || p == pending_.end() || p->second != job.doc) {
          ++stats_.dropped;
          continue;
        }
        ++stats_.held;
        held_.push_back({job.docId, job.version, job.view, job.watchers, message, sources});
      } else {
        stats_.sent += job.watchers.size();
        for (auto& sink : job.watchers) sink->sendFrame(job.view, message);
        startSendsLocked(sources, job.view, job.watchers);
      }
      if (!job.exactOnly) {
        for (std::int64_t source : job.alsoFor) {
          auto it = clients_.find(source);
          if (it == clients_.end()) continue;
          ViewStream& stream = it->second.streams[job.view];
          stream.lastRgba = job.rgba;
          stream.lastWidth = job.width;
          stream.lastHeight = job.height;
          stream.lastVersion = job.version;
          stream.lastDivisor = job.divisor;
          if (job.moving) stream.ladder.record(job.divisor, renderAndEncode + stream.lastSend);
        }
      }
    }
  }
}

}  // namespace glint::server
