// The render jobs' table (server/src/render_jobs.h): bounded in count per token, in finished
// jobs and in the bytes of their answers, whatever is submitted.
#include <gtest/gtest.h>

#include "render_jobs.h"

namespace glint::server {
namespace {

std::shared_ptr<const std::string> bytes(std::size_t n) {
  return std::make_shared<const std::string>(n, 'x');
}

TEST(RenderJobs, ATokenHasAtMostFourUnfinished) {
  RenderJobs jobs;
  for (int i = 0; i < RenderJobs::kMaxUnfinishedPerToken; ++i)
    ASSERT_TRUE(jobs.add("a" + std::to_string(i), "/t", "token", 0));
  EXPECT_FALSE(jobs.add("a9", "/t", "token", 0));
  EXPECT_TRUE(jobs.add("b0", "/t", "other", 0));  // another token's own four
  jobs.finish("a0", 200, "image/png", {}, bytes(10), 1);
  EXPECT_TRUE(jobs.add("a9", "/t", "token", 0));  // a finished one frees a place
  EXPECT_EQ(jobs.find("a0")->state, RenderJob::State::Done);
  jobs.finish("a1", 404, "application/json", {}, bytes(10), 1);
  EXPECT_EQ(jobs.find("a1")->state, RenderJob::State::Failed);
}

TEST(RenderJobs, FinishedJobsAreBoundedInCount) {
  RenderJobs jobs;
  for (std::size_t i = 0; i < RenderJobs::kMaxKept + 10; ++i) {
    const std::string id = "c" + std::to_string(i);
    ASSERT_TRUE(jobs.add(id, "/t", "t" + std::to_string(i), 0));
    jobs.finish(id, 200, "image/png", {}, bytes(100), 1);
  }
  EXPECT_FALSE(jobs.find("c0"));  // the oldest went
  EXPECT_TRUE(jobs.find("c" + std::to_string(RenderJobs::kMaxKept + 9)));
  EXPECT_EQ(jobs.keptBytes(), RenderJobs::kMaxKept * 100);
}

TEST(RenderJobs, LargeAnswersAreBoundedInBytes) {
  // The bytes bound, not the count, evicts; the newest stays whatever its size.
  constexpr std::size_t kBound = 3000;
  RenderJobs jobs(kBound);
  const std::size_t big = kBound / 3;
  for (int i = 0; i < 5; ++i) {
    const std::string id = "d" + std::to_string(i);
    ASSERT_TRUE(jobs.add(id, "/t", "u" + std::to_string(i), 0));
    jobs.finish(id, 200, "image/webp", {}, bytes(big), 1);
    EXPECT_LE(jobs.keptBytes(), kBound);
  }
  EXPECT_FALSE(jobs.find("d0"));
  EXPECT_TRUE(jobs.find("d4"));
  ASSERT_TRUE(jobs.add("e", "/t", "v", 0));
  jobs.finish("e", 200, "image/webp", {}, bytes(kBound + 1), 1);
  EXPECT_TRUE(jobs.find("e"));
  EXPECT_EQ(jobs.keptBytes(), kBound + 1);
}

}  // namespace
}  // namespace glint::server
