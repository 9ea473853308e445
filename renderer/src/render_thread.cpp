#include "glint/renderer/render_thread.h"

#include <algorithm>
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
    Job job;
    bool still = false;
    {
      std::unique_lock lock(mutex_);
      for (;;) {
        Clock::time_point wakeAt = Clock::time_point::max();
        if (std::optional<Job> next = takeLocked(Clock::now(), wakeAt, still)) {
          job = std::move(*next);
          break;
        }
        if (stopping_ && jobs_.empty() && stillCount_ == 0) {
          lock.unlock();
          renderer_.reset();  // GL objects and the context die on the thread that made them
          return;
        }
        if (wakeAt == Clock::time_point::max())
          wake_.wait(lock);
        else
          wake_.wait_until(lock, wakeAt);
      }
    }
    const Clock::time_point began = Clock::now();
    // submit's jobs are packaged tasks (their exceptions reach the caller's future); anything
    // else thrown here must not end the thread every frame and still depends on.
    try {
      job(*renderer_);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "glint: a render job failed: %s\n", e.what());
    } catch (...) {
      std::fprintf(stderr, "glint: a render job failed\n");
    }
    const Clock::time_point ended = Clock::now();
    std::lock_guard lock(mutex_);
    if (still) {
      creditLocked(ended);
      stillCredit_ -= std::chrono::duration<double>(ended - began).count();
    } else {
      lastLive_ = ended;
    }
  }
}

double RenderThread::creditLocked(Clock::time_point now) {
  const double elapsed = std::chrono::duration<double>(now - creditAt_).count();
  creditAt_ = now;
  const double cap = std::chrono::duration<double>(share_.maxCredit).count();
  stillCredit_ = std::min(cap, stillCredit_ + elapsed * share_.stillShare);
  return stillCredit_;
}

std::optional<RenderThread::Job> RenderThread::takeLocked(Clock::time_point now,
                                                          Clock::time_point& wakeAt, bool& still) {
  if (!jobs_.empty()) {
    Job job = std::move(jobs_.front());
    jobs_.pop_front();
    still = false;
    return job;
  }
  if (stillCount_ == 0) return std::nullopt;
  const bool liveActive = now - lastLive_ < std::chrono::seconds(1);
  const double credit = creditLocked(now);
  if (liveActive && credit < 0 && !stopping_) {
    // Wait until the credit is paid back, or live work stops (a new job wakes us sooner).
    const auto repaid = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(-credit / share_.stillShare));
    wakeAt = std::min(now + repaid, lastLive_ + std::chrono::seconds(1));
    return std::nullopt;
  }
  if (!liveActive) stillCredit_ = std::max(stillCredit_, 0.0);  // idle time owes nothing
  // The next owner after the last one served, in name order, wrapping around.
  auto it = stills_.upper_bound(lastStillOwner_);
  if (it == stills_.end()) it = stills_.begin();
  Job job = std::move(it->second.front());
  it->second.pop_front();
  lastStillOwner_ = it->first;
  if (it->second.empty()) stills_.erase(it);
  --stillCount_;
  still = true;
  return job;
}

void RenderThread::setShare(RenderShare share) {
  std::lock_guard lock(mutex_);
  share_ = share;
}

void RenderThread::enqueue(Job job, std::optional<std::string> stillOwner) {
  {
    std::lock_guard lock(mutex_);
    if (stillOwner) {
      stills_[*stillOwner].push_back(std::move(job));
      ++stillCount_;
    } else {
      jobs_.push_back(std::move(job));
    }
  }
  wake_.notify_one();
}

std::size_t RenderThread::queued() const {
  std::lock_guard lock(mutex_);
  return jobs_.size() + stillCount_;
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
