// Frames for watchers: renders each client's views through the renderer's one GL thread, only
// when something those views show changed and somebody can take the frame, encodes them, and
// hands them to the clients' sinks (docs/protocol.md, "Binary frames").
//
// A client that follows another shares that client's stream: its frames are rendered and
// encoded once and sent to every watcher. Streams whose views are identical (same document,
// size, camera, light) share each render the same way. While a view changes, frames are lossy; once
// it has rested for FrameOptions::restDelay the last picture is sent again, colour-exact. The
// service's own thread schedules and encodes; the render thread only draws and reads back, so
// encoding a frame overlaps drawing the next.
//
// Drawing may start before an op is durable: the session hands over the applied document
// (documentPending) before its commit, so the draw overlaps the SQLite commit; the frames of a
// version that is not committed yet are held, sent once documentChanged brings that version,
// and dropped if it brings an older one (the commit failed). No client sees a picture of an op
// the server has not acknowledged.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "glint/core/document.h"
#include "glint/protocol/messages.h"
#include "glint/renderer/renderer.h"

namespace glint::renderer {
class RenderThread;
}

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
/// calling (render) thread and evaluates the reference evaluator there. {"hit": false} off the
/// mesh.
nlohmann::json pickAt(renderer::Renderer& renderer, const Document& doc,
                      const protocol::ViewMessage& view, int x, int y);

class FrameService {
 public:
  FrameService(renderer::RenderThread& render, FrameOptions options = {});
  ~FrameService();
  FrameService(const FrameService&) = delete;
  FrameService& operator=(const FrameService&) = delete;

  void attach(std::int64_t client, const std::string& docId, std::shared_ptr<const Document> doc,
              std::weak_ptr<ClientSink> sink);
  void detach(std::int64_t client);
  void setView(std::int64_t client, const protocol::ViewMessage& view);
  /// Unset: stop following. A target that is unknown or in another document is ignored.
  void follow(std::int64_t client, std::optional<std::int64_t> target);
  /// The document changed (committed); when `pixels` is false (a rename) nothing is
  /// re-rendered. Releases the held frames of versions up to doc's; after documentPending with
  /// a newer version, it is a roll-back: that version's frames are dropped and drawn again when
  /// the version number is reused.
  void documentChanged(const std::string& docId, std::shared_ptr<const Document> doc, bool pixels);
  /// The document as applied by an op whose commit is under way: drawn now, its frames held.
  void documentPending(const std::string& docId, std::shared_ptr<const Document> doc);
  /// The document left memory (evicted or deleted): its documents and held frames go. Its
  /// clients have detached already.
  void forgetDocument(const std::string& docId);
  /// A sink's frame slot became free: frames held back for it may go now.
  void wake();
  /// Pick at a pixel of the client's model view; `reply` runs on the render thread. At most one
  /// pick per client waits: a newer one replaces it (the replaced one is answered
  /// {"hit": false, "reason": ...} at once), so a client cannot queue work on the render thread.
  void pick(std::int64_t client, int x, int y, std::function<void(nlohmann::json)> reply);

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

  void run();
  /// One round: collect the jobs due, draw and encode them. False when stopping.
  bool serveOnce();
  /// The client whose stream `id` watches (itself, or whom it follows, transitively).
  std::int64_t sourceOf(std::int64_t id) const;
  std::uint64_t committedVersionLocked(const std::string& docId) const;
  std::vector<Job> collectJobsLocked(std::chrono::steady_clock::time_point now,
                                     std::chrono::steady_clock::time_point& nextWake);

  renderer::RenderThread& render_;
  FrameOptions options_;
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
    std::function<void(nlohmann::json)> reply;
    std::shared_ptr<const Document> doc;
    protocol::ViewMessage view;
  };
  std::map<std::int64_t, std::shared_ptr<PendingPick>> picks_;  ///< the newest of each client
  std::mutex pickMutexForNew_;  ///< locked in place of a slot that does not exist yet
  Stats stats_;
  std::thread thread_;
};

}  // namespace glint::server
