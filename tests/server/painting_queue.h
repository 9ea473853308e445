// A RenderQueue for tests without GL: every frame is painted one solid colour, the document's
// diffuse, and ready at once; picks wait until the test runs them.
#pragma once

#include <cmath>
#include <functional>
#include <future>
#include <memory>
#include <vector>

#include "glint/server/frame_service.h"

namespace glint::server {

/// Paints every frame the document's diffuse colour at once; picks wait until the test runs them.
class PaintingQueue final : public RenderQueue {
 public:
  std::future<Result<renderer::Frame>> draw(std::shared_ptr<const Document> doc,
                                            renderer::RenderRequest request) override {
    ++draws;
    requests.push_back(request);
    if (duringDraw) duringDraw();
    renderer::Frame frame;
    frame.width = request.width;
    frame.height = request.height;
    const Rgb c = doc->scene.diffuse;
    for (int i = 0; i < frame.width * frame.height; ++i)
      for (double channel : {c.r, c.g, c.b, 1.0})
        frame.rgba8.push_back(static_cast<std::uint8_t>(std::lround(channel * 255)));
    std::promise<Result<renderer::Frame>> promise;
    promise.set_value(std::move(frame));
    return promise.get_future();
  }
  /// Runs inside each draw (a test looks at what is true while frames are drawn).
  std::function<void()> duringDraw;
  void pickLater(std::function<void(const Picker&)> job) override {
    picks.push_back(std::move(job));
  }
  /// Runs the queued picks as the render thread would; each answers a hit whose intensity is
  /// the pixel's x, so the test can tell which request it answers.
  int runPicks() {
    std::vector<std::function<void(const Picker&)>> jobs = std::move(picks);
    picks.clear();
    for (auto& job : jobs)
      job([](const Document&, const protocol::ViewMessage&, int x, int) {
        protocol::PickResultMessage result;
        result.hit.emplace().intensity = x;
        return result;
      });
    return static_cast<int>(jobs.size());
  }

  int draws = 0;
  std::vector<renderer::RenderRequest> requests;  ///< every draw's, in the order drawn
  std::vector<std::function<void(const Picker&)>> picks;
};

}  // namespace glint::server
