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

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <mutex>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

namespace glint::server {

class TaskRunner {
 public:
  virtual ~TaskRunner() = default;
  /// Queues `task`; returns at once. Tasks posted after the runner stopped never run.
  virtual void post(std::function<void()> task) = 0;
};

/// How a thread competes for the cores.
enum class ThreadPriority {
  Normal,
  /// Linux's SCHED_IDLE (sched(7)): the thread runs on a core no other thread wants, and any
  /// other thread that wakes takes the core from it at once (nice 10 only lowers its share: a
  /// frame's draw still waited a scheduler slice behind it). Nice 19 where the policy is refused.
  /// For work nobody watches while it runs: an import's decode, the actors' heavy lane, REST
  /// stills' encodes.
  Background,
};

/// Puts the calling thread at `priority` (Linux keeps it per thread; an unprivileged thread can
/// lower itself, never raise itself again).
void setThisThreadPriority(ThreadPriority priority);

/// Frames first. While the frame service draws and encodes (it holds a Scope), background work
/// that reaches a yield point waits, up to `most` at a time so that it always gets on. Priorities
/// alone do not do it: with two cores, a draw beside an import's decode took about 25% longer
/// even with the decode at SCHED_IDLE (both threads stream through memory and caches), which
/// moved another document's op-to-frame p95 by about 30% (docs/performance.md).
class ForegroundGate {
 public:
  class Scope {
   public:
    explicit Scope(ForegroundGate* gate);
    ~Scope();
    Scope(const Scope&) = delete;
    Scope& operator=(const Scope&) = delete;

   private:
    ForegroundGate* gate_;
  };
  /// Marks foreground work in progress while the Scope lives (nested and concurrent ones count).
  [[nodiscard]] Scope enter() { return Scope(this); }
  /// Returns once no foreground work is in progress, or after `most`.
  void yield(std::chrono::milliseconds most = std::chrono::milliseconds(50)) const;
  /// Whether foreground work is in progress now.
  bool busy() const;
  /// A hook that yields to `gate` (an empty one when there is no gate): what the image reader
  /// runs between strips and the store between a file's parts.
  static std::function<void()> yielder(const ForegroundGate* gate);

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable idle_;
  int active_ = 0;
};

/// Posts `job` to `runner`; its result, or its exception, arrives in the future (a broken
/// promise when the runner dropped it, stopped).
template <typename F>
auto submit(TaskRunner& runner, F job) -> std::future<std::invoke_result_t<F>> {
  auto task = std::make_shared<std::packaged_task<std::invoke_result_t<F>()>>(std::move(job));
  std::future<std::invoke_result_t<F>> result = task->get_future();
  runner.post([task] { (*task)(); });
  return result;
}

/// A fixed pool of threads at one priority.
class ComputePool final : public TaskRunner {
 public:
  /// `name` names the threads in logs ("actor", "loader"). With `yieldTo`, each thread yields to
  /// the foreground before each task.
  ComputePool(int threads, std::string name, ThreadPriority priority = ThreadPriority::Normal,
              const ForegroundGate* yieldTo = nullptr);
  /// stop().
  ~ComputePool() override;
  ComputePool(const ComputePool&) = delete;
  ComputePool& operator=(const ComputePool&) = delete;

  void post(std::function<void()> task) override;
  /// Runs what is queued, then joins the threads; tasks posted from then on are dropped (the
  /// pool stays safe to post to until it is destroyed). Call it from outside the pool.
  void stop();
  /// Tasks queued and not started.
  std::size_t queued() const;

 private:
  void run();

  const std::string name_;
  const ThreadPriority priority_;
  const ForegroundGate* yieldTo_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> tasks_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace glint::server
