// A TaskRunner for tests: tasks wait until the test runs them, on the test's own thread. With it
// an actor's ordering (what is queued, what is committed together, who hears what first) is
// tested without threads and without sleeps.
#pragma once

#include <deque>
#include <functional>
#include <mutex>

#include "glint/server/task_runner.h"

namespace glint::server {

class ManualRunner final : public TaskRunner {
 public:
  void post(std::function<void()> task) override {
    std::lock_guard lock(mutex_);
    tasks_.push_back(std::move(task));
  }
  /// Runs tasks (and the tasks they post) until none is left; returns how many ran.
  int runAll() {
    int ran = 0;
    while (runOne()) ++ran;
    return ran;
  }
  bool runOne() {
    std::function<void()> task;
    {
      std::lock_guard lock(mutex_);
      if (tasks_.empty()) return false;
      task = std::move(tasks_.front());
      tasks_.pop_front();
    }
    task();
    return true;
  }
  std::size_t pending() const {
    std::lock_guard lock(mutex_);
    return tasks_.size();
  }

 private:
  mutable std::mutex mutex_;
  std::deque<std::function<void()>> tasks_;
};

}  // namespace glint::server
