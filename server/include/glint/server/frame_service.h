// Frames for watchers: renders each client's views through the renderer's one GL thread, only
// when something those views show changed and somebody can take the frame, encodes them, and
// hands them to the clients' sinks (docs/protocol.md, "Binary frames").
//
// The service listens to the documents' actors (document_events.h): a client is known here
// from its ClientJoined to its ClientLeft, follows whom its document said, and each document is
// drawn as its DocumentPending and DocumentCommitted events bring it. What is the service's own
// is each client's view (camera, size, light: setView) and the streams' last pictures.
//
// A client that follows another shares that client's stream: its frames are rendered and
// encoded once and sent to every watcher. Streams whose views are identical (same document,
// size, camera, light) share each render the same way. While a view changes, frames are lossy; once
// it has rested for FrameOptions::restDelay the last picture is sent again, colour-exact.
//
// The quality ladder: while a stream moves (its light, camera, local light or plane extent
// changed, and nothing else of its view, or its document changed by a drag's step), its frames
// are drawn at 1/1, 1/2, 1/3 or 1/4 of each side, the rung chosen by the stream's QualityLadder
// from the measured time of its recent frames; the page scales them up. The frame after the
// movement rests is drawn again at full resolution and sent colour-exact (lossy with quality
// "lossy"). A view with `ladder` false, or quality "exact", is always drawn at full size. The
// service's own thread schedules and encodes; the render queue only draws and reads back, so
// encoding a frame overlaps drawing the next.
//
// Drawing may start before an op is durable: the session hands over the applied document
// (DocumentPending) before its commit, so the draw overlaps the SQLite commit; the frames of a
// version that is not committed yet are held, sent once DocumentCommitted brings that version,
// and dropped if it brings an older one (the commit failed). No client sees a picture of an op
// the server has not acknowledged.
//
// The renderer is behind RenderQueue, so the scheduler is tested without a GL context
// (frame_scheduler_test.cpp, with a queue that paints solid frames) and without threads or
// sleeps (Threading::Manual: the test runs each round with serveDue at a time it chooses).
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "glint/core/document.h"
#include "glint/protocol/messages.h"
#include "glint/protocol/server_messages.h"
#include "glint/renderer/renderer.h"
#include "glint/server/document_events.h"
#include "glint/server/task_runner.h"

namespace glint::renderer {
class RenderThread;
}  // namespace glint::renderer

namespace glint::server {

class ClientSink;

/// Bytes of the binary frame header (docs/protocol.md).
inline constexpr std::size_t kFrameHeaderBytes = 28;

enum class FrameFormatCode : std::uint8_t { WebpLossy = 0, WebpLossless = 1, Jpeg = 2, Png = 3 };

struct FrameHeader {
  std::uint8_t view = 0;
  FrameFormatCode format = FrameFormatCode::WebpLossy;
  bool exact = false;
  std::uint32_t frameNumber = 0;
  std::uint64_t documentVersion = 0;
  std::uint64_t serverTimeUs = 0;
  std::uint16_t width = 0;
  std::uint16_t height = 0;
  /// The quality ladder's rung (1 full resolution; 2, 3, 4: each side divided by it, rounded
  /// up): flags bits 1-2 hold divisor - 1.
  std::uint8_t divisor = 1;
};
/// Writes the header into the first kFrameHeaderBytes of `out` (little-endian).
void writeFrameHeader(const FrameHeader& header, std::uint8_t* out);
/// Overwrites the frame number of an encoded frame (each connection numbers its own frames).
void setFrameNumber(std::vector<std::uint8_t>& frame, std::uint32_t number);

/// The side of a frame drawn at rung `divisor` of the quality ladder (1 full, 2, 3, 4): the
/// view's side divided and rounded up, so the page scales it up by at most `divisor`.
constexpr int ladderSide(int side, int divisor) {
  return (side + divisor - 1) / divisor;
}

/// Chooses the rung of the quality ladder a moving stream is drawn at, as an adaptive bitrate
/// does, from the measured cost of its recent frames (render + encode + send), to hold a frame
/// time target:
///  - the estimate is the mean of the last sample and the estimate before it (an exponential
///    average with weight 1/2), restarted at the first sample of a new rung;
///  - down, quickly: as soon as the estimate is over the target, to the first rung whose
///    predicted cost is within it (cost taken as proportional to the pixels: at rung d' the
///    estimate times (d/d')^2), or the last rung;
///  - up, slowly: one rung after kUpAfter samples in a row whose prediction for the rung above
///    is within kUpMargin of the target (the prediction ignores the costs that do not scale with
///    the pixels, so it errs towards staying down), or, as a probe for those costs, after
///    `probeAfter` samples in a row of at most half the target;
///  - hysteresis: a probe that has to come down again within kProbeWindow samples doubles the
///    wait before the next probe (up to kMaxProbeAfter), so the ladder does not flap between two
///    rungs where the upper one does not fit; a step up that holds for 4 kProbeWindow samples
///    makes probes cheap again.
/// A sample drawn at another rung than the current one (a render shared with another stream)
/// moves the ladder to that rung first.
class QualityLadder {
 public:
  using Micros = std::chrono::microseconds;
  static constexpr int kLastRung = 4;          ///< 1/4 of each side
  static constexpr int kUpAfter = 8;           ///< samples predicting the rung above fits
  static constexpr double kUpMargin = 0.85;    ///< of the target, for that prediction
  static constexpr int kFirstProbeAfter = 24;  ///< samples at half the target before a probe
  static constexpr int kMaxProbeAfter = 384;
  static constexpr int kProbeWindow = 8;  ///< a step down this soon after a step up: it failed

  explicit QualityLadder(Micros target = Micros{16667}) : target_(target) {}
  /// The current rung: each side of the frame divided by it (1: full resolution).
  int divisor() const { return divisor_; }
  /// A frame drawn at rung `divisor` cost `cost` (render + encode + send).
  void record(int divisor, Micros cost);

 private:
  void moveTo(int divisor);

  Micros target_;
  int divisor_ = 1;
  double estimateUs_ = 0;
  bool fresh_ = true;  ///< no sample at this rung yet
  int streak_ = 0;     ///< samples in a row that allow a step up
  int sinceUp_ = -1;   ///< samples since the last step up (-1: none since the last step down)
  int probeAfter_ = kFirstProbeAfter;
};

struct FrameOptions {
  std::chrono::milliseconds restDelay{250};
  /// The quality ladder's frame time target for moving streams (render + encode + send).
  std::chrono::microseconds movingFrameTarget{16667};
  /// The clock frame costs are measured with; unset: steady_clock. Tests set one that their
  /// render queue advances, so that a draw can be slow without a sleep.
  std::function<std::chrono::steady_clock::time_point()> clock;
  float lossyQuality = 75;
  int webpMethod = 0;     ///< fastest; docs/performance.md "Encoding"
  int losslessLevel = 0;  ///< WebP lossless preset for the resting frame
};

/// The render request a view message asks for.
renderer::RenderRequest renderRequestFor(const protocol::ViewMessage& view,
                                         protocol::ViewKind kind);

/// Pick info at pixel (x, y) of the model view (row 0 on top): renders the G-buffer on the
/// calling (render) thread and evaluates the reference evaluator there. No hit off the mesh;
/// a `reason` when nothing could be picked. The answer's seq is left 0.
protocol::PickResultMessage pickAt(renderer::Renderer& renderer, const Document& doc,
                                   const protocol::ViewMessage& view, int x, int y);

/// What the frame service needs of the renderer: draws and picks, run in the order queued on
/// one GL thread. RenderThreadQueue is the real one; tests paint frames without GL.
class RenderQueue {
 public:
  virtual ~RenderQueue() = default;
  /// Draws `request` of `doc`; the future holds the frame, or why the renderer refused.
  virtual std::future<Result<renderer::Frame>> draw(std::shared_ptr<const Document> doc,
                                                    renderer::RenderRequest request) = 0;
  /// Picks a pixel of a model view (as pickAt), on the render thread.
  using Picker = std::function<protocol::PickResultMessage(
      const Document& doc, const protocol::ViewMessage& view, int x, int y)>;
  /// Queues `job` behind the draws queued before it; it runs with a Picker.
  virtual void pickLater(std::function<void(const Picker&)> job) = 0;
};

/// The renderer's own thread as a RenderQueue (live frames' lane).
class RenderThreadQueue final : public RenderQueue {
 public:
  explicit RenderThreadQueue(renderer::RenderThread& render) : render_(render) {}
  std::future<Result<renderer::Frame>> draw(std::shared_ptr<const Document> doc,
                                            renderer::RenderRequest request) override;
  void pickLater(std::function<void(const Picker&)> job) override;

 private:
  renderer::RenderThread& render_;
};

class FrameService final : public DocumentListener {
 public:
  /// OwnThread: a thread of the service schedules and encodes (the server). Manual: nothing
  /// runs until serveDue is called (tests of the scheduler, with no threads and no sleeps).
  enum class Threading { OwnThread, Manual };
  /// With `foreground`, each round of draws and encodes holds it, so that background work
  /// yields to frames (task_runner.h).
  FrameService(RenderQueue& render, FrameOptions options = {},
               Threading threading = Threading::OwnThread, ForegroundGate* foreground = nullptr);
  ~FrameService() override;
  FrameService(const FrameService&) = delete;
  FrameService& operator=(const FrameService&) = delete;

  /// A document's event (document_events.h): clients joining, leaving and following, and each
  /// new state of the document. A DocumentCommitted releases the held frames of versions up to
  /// its document's; after a DocumentPending with a newer version it is a roll-back: that
  /// version's frames are dropped and drawn again when the version number is reused.
  void onDocumentEvent(const std::string& docId, const DocumentEvent& event) override;

  /// The client's view (what its streams show); ignored for a client not joined.
  void setView(std::int64_t client, const protocol::ViewMessage& view);
  /// A sink's frame slot became free: frames held back for it may go now.
  void wake();
  /// Pick at a pixel of the client's model view; `reply` runs on the render thread. At most one
  /// pick per client waits: a newer one replaces it (the replaced one is answered at once with
  /// no hit and a reason), so a client cannot queue work on the render thread.
  void pick(std::int64_t client, int x, int y,
            std::function<void(protocol::PickResultMessage)> reply);

  /// Manual threading: draws and encodes what is due at `now` (waiting for the queue's draws)
  /// and hands the frames to the sinks. Returns how many renders and resting re-encodes ran.
  int serveDue(std::chrono::steady_clock::time_point now = std::chrono::steady_clock::now());

  struct Stats {
    std::uint64_t rendered = 0;  ///< renders (one per stream and view)
    std::uint64_t sent = 0;      ///< frames handed to sinks
    std::uint64_t exact = 0;     ///< resting colour-exact frames encoded
    std::uint64_t held = 0;      ///< frames encoded before their version was committed
    std::uint64_t dropped = 0;   ///< held frames of a version whose commit failed
    std::uint64_t reduced = 0;   ///< renders at a reduced rung of the quality ladder
  };
  Stats stats() const;

 private:
  struct ViewStream {
    std::uint64_t renderedVersion = UINT64_MAX;  ///< document version last drawn
    std::uint64_t renderedViewRev = 0;           ///< view revision last drawn
    bool exactSent = true;
    std::chrono::steady_clock::time_point restAt{};
    std::shared_ptr<const std::vector<std::uint8_t>> lastRgba;  ///< for the resting frame
    int lastWidth = 0, lastHeight = 0;
    std::uint64_t lastVersion = 0;
    int lastDivisor = 1;  ///< the ladder rung of the last picture (above 1: redrawn at rest)
    QualityLadder ladder;
    /// The send of the last frame handed to the sinks: when, to whom, and how long the last
    /// measured one took (from the hand-over until a watcher's frame slot was free again).
    std::optional<std::chrono::steady_clock::time_point> sendStartedAt;
    std::vector<std::weak_ptr<ClientSink>> sendingTo;
    std::chrono::microseconds lastSend{0};
  };
  struct Client {
    std::string docId;
    std::weak_ptr<ClientSink> sink;
    std::optional<protocol::ViewMessage> view;
    std::uint64_t viewRev = 1;
    /// The revision of the last view change that was not a movement (the first view, a size,
    /// the views, the quality or format, the ladder switch): later revisions only moved.
    std::uint64_t settledViewRev = 1;
    std::optional<std::int64_t> following;
    ViewStream streams[2];
  };
  struct Job;
  /// An encoded frame of a version still being committed.
  struct HeldFrame {
    std::string docId;
    std::uint64_t version = 0;
    int view = 0;
    std::vector<std::shared_ptr<ClientSink>> watchers;
    std::shared_ptr<std::vector<std::uint8_t>> message;
    std::vector<std::int64_t> sources;  ///< the streams it is a frame of (their sends are timed)
  };

  void attach(std::int64_t client, const std::string& docId, std::shared_ptr<const Document> doc,
              std::weak_ptr<ClientSink> sink);
  void detach(std::int64_t client);
  void follow(std::int64_t client, std::optional<std::int64_t> target);
  void documentChanged(const std::string& docId, std::shared_ptr<const Document> doc, bool pixels,
                       bool dragging);
  void documentPending(const std::string& docId, std::shared_ptr<const Document> doc,
                       bool dragging);
  void forgetDocument(const std::string& docId);

  void run();
  /// One round: waits until jobs are due, draws and encodes them. False when stopping.
  bool serveOnce();
  /// Draws and encodes `jobs`, and hands out their frames.
  void serveJobs(std::vector<Job>& jobs);
  /// The client whose stream `id` watches (itself, or whom it follows, transitively).
  std::int64_t sourceOf(std::int64_t id) const;
  std::uint64_t committedVersionLocked(const std::string& docId) const;
  std::chrono::steady_clock::time_point measureNow() const;
  /// The frames of `sources`' streams of view `view` were handed to `watchers` now.
  void startSendsLocked(const std::vector<std::int64_t>& sources, int view,
                        const std::vector<std::shared_ptr<ClientSink>>& watchers);
  /// Ends the timing of each send whose frame a watcher has taken (its slot is free again).
  void endSendsLocked();
  std::vector<Job> collectJobsLocked(std::chrono::steady_clock::time_point now,
                                     std::chrono::steady_clock::time_point& nextWake);

  RenderQueue& render_;
  FrameOptions options_;
  ForegroundGate* foreground_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  bool dirty_ = false;
  std::map<std::int64_t, Client> clients_;
  std::map<std::string, std::shared_ptr<const Document>> docs_;     ///< committed
  std::map<std::string, std::shared_ptr<const Document>> pending_;  ///< committing (drawn)
  /// The newest version of each document that a drag's step made (its frames are moving).
  std::map<std::string, std::uint64_t> draggedVersion_;
  std::vector<HeldFrame> held_;
  /// A client's pick waiting for the render thread; the job takes it when it runs (`taken`), and
  /// until then a newer pick of that client replaces its contents.
  struct PendingPick {
    std::mutex mutex;
    bool taken = false;
    int x = 0, y = 0;
    std::function<void(protocol::PickResultMessage)> reply;
    std::shared_ptr<const Document> doc;
    protocol::ViewMessage view;
  };
  std::map<std::int64_t, std::shared_ptr<PendingPick>> picks_;  ///< the newest of each client
  std::mutex pickMutexForNew_;  ///< locked in place of a slot that does not exist yet
  Stats stats_;
  std::thread thread_;
};

}  // namespace glint::server
