#include "glint/server/task_runner.h"

#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "unexpected.h"

namespace glint::server {

void setThisThreadPriority(ThreadPriority priority) {
  if (priority == ThreadPriority::Normal) return;
  sched_param param{};
  param.sched_priority = 0;
  if (sched_setscheduler(0, SCHED_IDLE, &param) != 0)
    setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 19);
}

ForegroundGate::Scope::Scope(ForegroundGate* gate) : gate_(gate) {
  std::lock_guard lock(gate_->mutex_);
  ++gate_->active_;
}

ForegroundGate::Scope::~Scope() {
  {
    std::lock_guard lock(gate_->mutex_);
    if (--gate_->active_ > 0) return;
  }
  gate_->idle_.notify_all();
}

bool ForegroundGate::busy() const {
  std::lock_guard lock(mutex_);
  return active_ > 0;
}

std::function<void()> ForegroundGate::yielder(const ForegroundGate* gate) {
  if (!gate) return {};
  return [gate] { gate->yield(); };
}

void ForegroundGate::yield(std::chrono::milliseconds most) const {
  std::unique_lock lock(mutex_);
  idle_.wait_for(lock, most, [this] { return active_ == 0; });
}

ComputePool::ComputePool(int threads, std::string name, ThreadPriority priority,
                         const ForegroundGate* yieldTo)
    : name_(std::move(name)), priority_(priority), yieldTo_(yieldTo) {
  for (int i = 0; i < std::max(1, threads); ++i) threads_.emplace_back([this] { run(); });
}

ComputePool::~ComputePool() {
  stop();
}

void ComputePool::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : threads_)
    if (t.joinable()) t.join();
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
  setThisThreadPriority(priority_);
  for (;;) {
    std::function<void()> task;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !tasks_.empty(); });
      if (tasks_.empty()) return;  // stopping, and everything queued has run
      task = std::move(tasks_.front());
      tasks_.pop_front();
    }
    if (yieldTo_) yieldTo_->yield();
    try {
      task();
    } catch (...) {
      logUnexpected(("a task of the " + name_ + " pool").c_str());
    }
  }
}

}  // namespace glint::server
