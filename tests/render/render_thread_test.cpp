// The render thread: jobs from any thread run in order on the one thread that owns the context.
#include <atomic>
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

}  // namespace
}  // namespace glint::renderer
