#include "glint/server/task_runner.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "unexpected.h"

namespace glint::server {

ComputePool::ComputePool(int threads, std::string name, int niceIncrement)
    : name_(std::move(name)), nice_(niceIncrement) {
  for (int i = 0; i < std::max(1, threads); ++i) threads_.emplace_back([this] { run(); });
}

ComputePool::~ComputePool() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : threads_) t.join();
}

void ComputePool::post(std::function<void()> task) {
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return;
    tasks_.push_back(std::move(task));
  }
  wake_.notify_one();
}

std::size_t ComputePool::queued() const {
  std::lock_guard lock(mutex_);
  return tasks_.size();
}

void ComputePool::run() {
  // Linux's nice is per thread: only this thread is lowered.
  if (nice_ != 0) setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), nice_);
  for (;;) {
    std::function<void()> task;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !tasks_.empty(); });
      if (tasks_.empty()) return;  // stopping, and everything queued has run
      task = std::move(tasks_.front());
      tasks_.pop_front();
    }
    try {
      task();
    } catch (...) {
      logUnexpected(("a task of the " + name_ + " pool").c_str());
    }
  }
}

}  // namespace glint::server
