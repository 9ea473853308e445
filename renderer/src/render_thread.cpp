#include "glint/renderer/render_thread.h"

#include <cstdio>

namespace glint::renderer {

Result<std::unique_ptr<RenderThread>> RenderThread::start() {
  std::unique_ptr<RenderThread> t(new RenderThread());
  std::promise<Result<bool>> started;
  std::future<Result<bool>> ready = started.get_future();
  t->thread_ = std::thread([self = t.get(), &started] { self->run(started); });
  Result<bool> ok = ready.get();
  if (!ok) {
    t->thread_.join();
    return ok.problems();
  }
  return t;
}

void RenderThread::run(std::promise<Result<bool>>& started) {
  {
    auto created = Renderer::create();  // the context is created, and stays, on this thread
    if (!created) {
      started.set_value(created.problems());
      return;
    }
    renderer_ = std::move(created.value());
  }
  started.set_value(true);
  for (;;) {
    std::function<void(Renderer&)> job;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !jobs_.empty(); });
      if (jobs_.empty()) break;  // stopping, and everything queued is done
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    // submit's jobs are packaged tasks (their exceptions reach the caller's future); anything
    // else thrown here must not end the thread every frame and still depends on.
    try {
      job(*renderer_);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "glint: a render job failed: %s\n", e.what());
    } catch (...) {
      std::fprintf(stderr, "glint: a render job failed\n");
    }
  }
  renderer_.reset();  // GL objects and the context die on the thread that made them
}

void RenderThread::enqueue(std::function<void(Renderer&)> job) {
  {
    std::lock_guard lock(mutex_);
    jobs_.push_back(std::move(job));
  }
  wake_.notify_one();
}

std::size_t RenderThread::queued() const {
  std::lock_guard lock(mutex_);
  return jobs_.size();
}

RenderThread::~RenderThread() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_one();
  if (thread_.joinable()) thread_.join();
}

}  // namespace glint::renderer
