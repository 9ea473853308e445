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
// it has rested for FrameOptions::restDelay the last picture is sent again, colour-exact. The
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
};
/// Writes the header into the first kFrameHeaderBytes of `out` (little-endian).
void writeFrameHeader(const FrameHeader& header, std::uint8_t* out);
/// Overwrites the frame number of an encoded frame (each connection numbers its own frames).
void setFrameNumber(std::vector<std::uint8_t>& frame, std::uint32_t number);

struct FrameOptions {
  std::chrono::milliseconds restDelay{250};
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
  };
  struct Client {
    std::string docId;
    std::weak_ptr<ClientSink> sink;
    std::optional<protocol::ViewMessage> view;
    std::uint64_t viewRev = 1;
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
  };

  void attach(std::int64_t client, const std::string& docId, std::shared_ptr<const Document> doc,
              std::weak_ptr<ClientSink> sink);
  void detach(std::int64_t client);
  void follow(std::int64_t client, std::optional<std::int64_t> target);
  void documentChanged(const std::string& docId, std::shared_ptr<const Document> doc, bool pixels);
  void documentPending(const std::string& docId, std::shared_ptr<const Document> doc);
  void forgetDocument(const std::string& docId);

  void run();
  /// One round: waits until jobs are due, draws and encodes them. False when stopping.
  bool serveOnce();
  /// Draws and encodes `jobs`, and hands out their frames.
  void serveJobs(std::vector<Job>& jobs);
  /// The client whose stream `id` watches (itself, or whom it follows, transitively).
  std::int64_t sourceOf(std::int64_t id) const;
  std::uint64_t committedVersionLocked(const std::string& docId) const;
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
