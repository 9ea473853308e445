// Where document actors run: a TaskRunner takes tasks from any thread and runs each once, on
// threads of its own. The server runs every document actor on one small pool (ComputePool) and
// loads documents on another, so that no WebSocket or REST I/O thread ever waits for a fit, a
// commit or a load. Tests run actors on a ManualRunner (tests/server/manual_runner.h) and decide
// when tasks run: no threads, no sleeps.
//
// A pool runs tasks in any order and in parallel; an actor (Session) serialises its own tasks
// with a mailbox, as an Asio strand does, so one document never runs on two threads at once
// while different documents run side by side.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace glint::server {

class TaskRunner {
 public:
  virtual ~TaskRunner() = default;
  /// Queues `task`; returns at once. Tasks posted after the runner stopped never run.
  virtual void post(std::function<void()> task) = 0;
};

/// A fixed pool of threads, each at the given nice increment (0: as the process).
class ComputePool final : public TaskRunner {
 public:
  /// `name` names the threads in logs ("actor", "loader").
  ComputePool(int threads, std::string name, int niceIncrement = 0);
  /// Runs what is queued, then joins the threads.
  ~ComputePool() override;
  ComputePool(const ComputePool&) = delete;
  ComputePool& operator=(const ComputePool&) = delete;

  void post(std::function<void()> task) override;
  /// Tasks queued and not started.
  std::size_t queued() const;

 private:
  void run();

  const std::string name_;
  const int nice_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> tasks_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace glint::server
