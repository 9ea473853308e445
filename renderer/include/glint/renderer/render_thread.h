// One GL context on one thread: a RenderThread creates its Renderer on a thread of its own and
// runs every job there, in order. Other threads only enqueue jobs and wait for their futures;
// no GL call ever happens on them. The server renders through one of these.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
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
    using R = std::invoke_result_t<F, Renderer&>;
    auto task = std::make_shared<std::packaged_task<R(Renderer&)>>(std::move(job));
    std::future<R> result = task->get_future();
    enqueue([task](Renderer& r) { (*task)(r); });
    return result;
  }

  /// Jobs waiting (not counting the one running).
  std::size_t queued() const;
  /// The id of the render thread (tests check that jobs run there).
  std::thread::id threadId() const { return thread_.get_id(); }

 private:
  RenderThread() = default;
  void enqueue(std::function<void(Renderer&)> job);
  void run(std::promise<Result<bool>>& started);

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void(Renderer&)>> jobs_;
  bool stopping_ = false;
  std::unique_ptr<Renderer> renderer_;
  std::thread thread_;
};

}  // namespace glint::renderer
