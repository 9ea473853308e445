// One GL context on one thread: a RenderThread creates its Renderer on a thread of its own and
// runs every job there. Other threads only enqueue jobs and wait for their futures; no GL call
// ever happens on them. The server renders through one of these.
//
// Two lanes share the thread fairly. Live jobs (the frames of open views, picks) run first, in
// order. Still jobs (REST renders, which may be 2048 x 2048) queue per owner (a token) and take
// turns, round robin; while live work is active (a live job ran in the last second) they may use
// at most a share of the thread's time (RenderShare::stillShare, a budget of render milliseconds
// that refills with the clock), so a flood of stills can never take a live view's frames.
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "glint/renderer/renderer.h"

namespace glint::renderer {

class RenderThread {
 public:
  /// Starts the thread and creates the renderer on it; fails like Renderer::create.
  static Result<std::unique_ptr<RenderThread>> start();
  /// Finishes the queued jobs, then destroys the renderer on its thread and joins.
  ~RenderThread();
  RenderThread(const RenderThread&) = delete;
  RenderThread& operator=(const RenderThread&) = delete;

  /// Queues `job` to run on the render thread with the renderer; the future carries its result
  /// (or the exception it threw).
  template <typename F>
  auto submit(F job) -> std::future<std::invoke_result_t<F, Renderer&>> {
    return submitTo(std::move(job), std::nullopt);
  }
  /// The same in the still lane, in `owner`'s queue (see above).
  template <typename F>
  auto submitStill(F job, std::string owner) -> std::future<std::invoke_result_t<F, Renderer&>> {
    return submitTo(std::move(job), std::move(owner));
  }

  /// The still lane's budget while live work is active: the share of the thread's time, and how
  /// much unused time may be saved up (one still of up to this long may start at once).
  struct RenderShare {
    double stillShare = 0.03;
    std::chrono::milliseconds maxCredit{100};
  };
  void setShare(RenderShare share);

  /// Jobs waiting (not counting the one running).
  std::size_t queued() const;
  /// The id of the render thread (tests check that jobs run there).
  std::thread::id threadId() const { return thread_.get_id(); }

 private:
  RenderThread() = default;
  using Job = std::function<void(Renderer&)>;
  using Clock = std::chrono::steady_clock;

  template <typename F>
  auto submitTo(F job, std::optional<std::string> stillOwner)
      -> std::future<std::invoke_result_t<F, Renderer&>> {
    using R = std::invoke_result_t<F, Renderer&>;
    auto task = std::make_shared<std::packaged_task<R(Renderer&)>>(std::move(job));
    std::future<R> result = task->get_future();
    enqueue([task](Renderer& r) { (*task)(r); }, std::move(stillOwner));
    return result;
  }
  void enqueue(Job job, std::optional<std::string> stillOwner);
  void run(std::promise<Result<bool>>& started);
  /// The next job to run now, or none (then `wakeAt` says when a still may start).
  std::optional<Job> takeLocked(Clock::time_point now, Clock::time_point& wakeAt, bool& still);
  /// Still credit (in seconds of render time) as of `now`.
  double creditLocked(Clock::time_point now);

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Job> jobs_;  ///< the live lane
  std::map<std::string, std::deque<Job>> stills_;
  std::string lastStillOwner_;  ///< round robin: the owner after this one goes next
  std::size_t stillCount_ = 0;
  RenderShare share_;
  double stillCredit_ = 0;  ///< seconds; refills at share_.stillShare per second
  Clock::time_point creditAt_ = Clock::now();
  Clock::time_point lastLive_{};  ///< when a live job last ran
  bool stopping_ = false;
  std::unique_ptr<Renderer> renderer_;
  std::thread thread_;
};

}  // namespace glint::renderer
