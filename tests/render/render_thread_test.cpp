// The render thread: jobs from any thread run in order on the one thread that owns the context.
#include <atomic>
#include <future>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "glint/core/examples.h"
#include "glint/renderer/render_thread.h"

namespace glint::renderer {
namespace {

TEST(RenderThread, RunsEveryJobOnItsOwnThreadInOrder) {
  auto started = RenderThread::start();
  ASSERT_TRUE(started.ok()) << started.error();
  RenderThread& rt = *started.value();
  const Document doc = makeDefaultDocument();
  ASSERT_TRUE(rt.submit([&](Renderer& r) { return r.setDocument(doc).ok(); }).get());

  std::atomic<int> next{0};
  std::vector<std::thread> clients;
  std::atomic<int> wrongThread{0}, badFrames{0};
  for (int c = 0; c < 4; ++c)
    clients.emplace_back([&] {
      for (int i = 0; i < 5; ++i) {
        auto frame = rt.submit([&](Renderer& r) {
                         if (std::this_thread::get_id() != rt.threadId()) ++wrongThread;
                         ++next;
                         RenderRequest q;
                         q.width = q.height = 32;
                         return r.render(q);
                       }).get();
        if (!frame.ok() || frame->rgba8.size() != 32u * 32 * 4) ++badFrames;
      }
    });
  for (auto& t : clients) t.join();
  EXPECT_EQ(next.load(), 20);
  EXPECT_EQ(wrongThread.load(), 0);
  EXPECT_EQ(badFrames.load(), 0);
  EXPECT_NE(rt.threadId(), std::this_thread::get_id());
}

TEST(RenderThread, ExceptionsReachTheCaller) {
  auto started = RenderThread::start();
  ASSERT_TRUE(started.ok());
  auto f = started.value()->submit([](Renderer&) -> int { throw std::runtime_error("boom"); });
  EXPECT_THROW(f.get(), std::runtime_error);
  // The thread survives a failed job.
  EXPECT_EQ(started.value()->submit([](Renderer&) { return 7; }).get(), 7);
}

/// Holds the render thread inside a job until released, so a test can queue behind it.
struct Gate {
  std::promise<void> entered, release;
  std::shared_future<void> released = release.get_future().share();
};

TEST(RenderThread, LiveJobsGoBeforeStillsAndStillsTakeTurnsByOwner) {
  auto started = RenderThread::start();
  ASSERT_TRUE(started.ok()) << started.error();
  RenderThread& rt = *started.value();
  Gate gate;
  auto blocker = rt.submit([&](Renderer&) {
    gate.entered.set_value();
    gate.released.wait();
    return 0;
  });
  gate.entered.get_future().wait();
  // Queued while the thread is busy: a flood of stills by A, one by B, then two live jobs.
  std::mutex orderMutex;
  std::vector<std::string> order;
  auto record = [&](std::string what) {
    return [&, what](Renderer&) {
      std::lock_guard lock(orderMutex);
      order.push_back(what);
      return 0;
    };
  };
  std::vector<std::future<int>> done;
  for (int i = 0; i < 3; ++i) done.push_back(rt.submitStill(record("A" + std::to_string(i)), "a"));
  done.push_back(rt.submitStill(record("B0"), "b"));
  done.push_back(rt.submit(record("L0")));
  done.push_back(rt.submit(record("L1")));
  EXPECT_EQ(rt.queued(), 6u);
  gate.release.set_value();
  blocker.get();
  for (auto& f : done) f.get();
  // Live first, in order; then the owners alternate (B is not stuck behind A's flood).
  const std::vector<std::string> expected{"L0", "L1", "A0", "B0", "A1", "A2"};
  EXPECT_EQ(order, expected);
}

TEST(RenderThread, StillsWaitForTheirShareWhileLiveWorkIsActive) {
  auto started = RenderThread::start();
  ASSERT_TRUE(started.ok()) << started.error();
  RenderThread& rt = *started.value();
  // No saved-up credit and a tiny share: a first still spends the share (5 ms of render time
  // that would take hours to earn back), so while live work is active the next still waits for
  // it to stop (1 s without a live job); a live job queued meanwhile runs first.
  rt.setShare({1e-6, std::chrono::milliseconds(0)});
  rt.submit([](Renderer&) { return 0; }).get();  // live work is now active
  rt.submitStill(
        [](Renderer&) {
          std::this_thread::sleep_for(std::chrono::milliseconds(5));
          return 0;
        },
        "a")
      .get();
  rt.submit([](Renderer&) { return 0; }).get();
  std::atomic<bool> stillRan{false};
  auto still = rt.submitStill(
      [&](Renderer&) {
        stillRan = true;
        return 0;
      },
      "a");
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_FALSE(stillRan.load()) << "a still ran while live work was active and its share spent";
  bool stillBeforeLive = true;
  rt.submit([&](Renderer&) {
      stillBeforeLive = stillRan.load();
      return 0;
    }).get();
  EXPECT_FALSE(stillBeforeLive);
  // Once live work stops, the still runs: the lane never starves for good.
  EXPECT_EQ(still.wait_for(std::chrono::seconds(10)), std::future_status::ready);
  EXPECT_TRUE(stillRan.load());
}

}  // namespace
}  // namespace glint::renderer
