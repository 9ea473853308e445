// Ownership in a cluster (session.h, Hub::shareStore): two hubs on one store stand for two nodes
// on one database. A document is served by the hub that holds its lease; the other waits for a
// lease that runs out, answers kMoved for one that is renewed, reads without taking it, and a
// hub whose lease was taken lets the document go and closes its clients with 4011.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include <nlohmann/json.hpp>

#include "glint/core/examples.h"
#include "glint/server/session.h"
#include "recording_sink.h"

namespace glint::server {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

constexpr const char* kOwner = "owner-token-owner-token-owner-tok";
constexpr auto kLease = 300ms;

Ownership node(const std::string& name) {
  return {name + "/test", "http://" + name + ":8080", "ws://" + name + ":8081", kLease};
}

class OwnershipTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = freshTestDir("ownership");
    store = std::move(Store::open(dir).value());
    a = std::make_unique<Hub>(*store, nullptr, Limits{}, kOwner);
    b = std::make_unique<Hub>(*store, nullptr, Limits{}, kOwner);
    a->shareStore(node("a"));
    b->shareStore(node("b"));
    ASSERT_TRUE(a->create("doc", makeDefaultDocument(), "doc").ok());
  }

  std::shared_ptr<RecordingSink> join(Session& session, std::int64_t client) {
    auto sink = std::make_shared<RecordingSink>();
    EXPECT_TRUE(session.join(client, {"a-ann", "Ann"}, Role::Edit, sink, 8, Grant::Edit).ok());
    return sink;
  }

  std::string dir;
  std::unique_ptr<Store> store;
  std::unique_ptr<Hub> a, b;
};

TEST_F(OwnershipTest, ALiveOwnersDocumentAnswersMovedWithWhereItIs) {
  ASSERT_TRUE(a->open("doc").ok());
  std::atomic<bool> stop{false};
  std::thread renewer([&] {
    while (!stop) {
      a->renewLeases();
      std::this_thread::sleep_for(kLease / 3);
    }
  });
  const auto start = Clock::now();
  Result<std::shared_ptr<Session>> there = b->open("doc");
  const auto waited = Clock::now() - start;
  stop = true;
  renewer.join();
  ASSERT_FALSE(there.ok());
  EXPECT_EQ(there.error(), kMoved);
  EXPECT_LT(waited, kLease + 700ms);
  std::optional<OwnerAddress> owner = b->ownerOf("doc");
  ASSERT_TRUE(owner);
  EXPECT_EQ(owner->holder, "a/test");
  EXPECT_EQ(owner->restUrl, "http://a:8080");
  EXPECT_EQ(owner->wsUrl, "ws://a:8081");
}

TEST_F(OwnershipTest, ADeadOwnersDocumentIsTakenOnceItsLeaseRunsOutAndTheOldOneIsFenced) {
  Result<std::shared_ptr<Session>> first = a->open("doc");
  ASSERT_TRUE(first.ok());
  auto ann = join(*first.value(), 1);
  ASSERT_TRUE(
      first.value()->apply(1, {"a-ann", "Ann"}, 1, Role::Edit, SetDiffuseOp{{0.1, 0.2, 0.3}}).ok);
  // a stops renewing (it died, or was paused): b waits for the lease, then takes it.
  const auto start = Clock::now();
  Result<std::shared_ptr<Session>> second = b->open("doc");
  ASSERT_TRUE(second.ok()) << second.error();
  EXPECT_GE(Clock::now() - start, kLease / 2);
  EXPECT_EQ(second.value()->snapshot()->version, 1u);
  EXPECT_TRUE(second.value()
                  ->apply(-1, {"a-bob", "Bob"}, -1, Role::Edit, SetDiffuseOp{{0.4, 0.5, 0.6}})
                  .ok);

  // a wakes up and commits: refused, not acknowledged; its client is told where the document
  // went and closed; a forgets it.
  OpOutcome stale =
      first.value()->apply(1, {"a-ann", "Ann"}, 2, Role::Edit, SetDiffuseOp{{0.7, 0.8, 0.9}});
  EXPECT_FALSE(stale.ok);
  EXPECT_EQ(stale.code, kMoved);
  EXPECT_EQ(ann->closed, kDocumentMovedCloseCode);
  std::vector<nlohmann::json> moved = ann->ofType("error");
  ASSERT_FALSE(moved.empty());
  EXPECT_EQ(moved.back()["code"], kMoved);
  EXPECT_EQ(moved.back()["location"], "ws://b:8081/ws/doc");
  EXPECT_EQ(a->liveCount(), 0u);
  // Later edits on the old copy are refused at once.
  EXPECT_EQ(first.value()->apply(1, {"a-ann", "Ann"}, 3, Role::Edit, SetDiffuseOp{}).code, kMoved);
  const std::vector<LogEntry> log = store->log("doc");
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log[1].author, "a-bob");
}

TEST_F(OwnershipTest, ARenewalThatFindsTheLeaseTakenLetsTheDocumentGo) {
  Result<std::shared_ptr<Session>> first = a->open("doc");
  ASSERT_TRUE(first.ok());
  auto ann = join(*first.value(), 1);
  EXPECT_EQ(a->renewLeases(), 0);
  ASSERT_TRUE(b->open("doc").ok());  // after a's lease ran out
  EXPECT_EQ(a->renewLeases(), 1);
  EXPECT_EQ(ann->closed, kDocumentMovedCloseCode);
  EXPECT_EQ(a->liveCount(), 0u);
  EXPECT_EQ(b->renewLeases(), 0);
  EXPECT_EQ(b->liveCount(), 1u);
}

TEST_F(OwnershipTest, AnyNodeReadsWithoutTakingTheLease) {
  ASSERT_TRUE(a->open("doc").ok());
  ASSERT_TRUE(a->open("doc")
                  .value()
                  ->apply(-1, {"a-ann", "Ann"}, -1, Role::Edit, SetDiffuseOp{{0.1, 0.2, 0.3}})
                  .ok);
  const auto start = Clock::now();
  Result<std::shared_ptr<Session>> copy = b->openForReading("doc");
  ASSERT_TRUE(copy.ok());
  EXPECT_LT(Clock::now() - start, kLease / 2) << "a read waited for the lease";
  EXPECT_EQ(copy.value()->snapshot()->version, 1u);
  EXPECT_EQ(copy.value()->apply(-1, {"a-bob", "Bob"}, -1, Role::Edit, SetDiffuseOp{}).code, kMoved);
  EXPECT_EQ(b->liveCount(), 0u);
  EXPECT_EQ(store->lease("doc")->holder, "a/test");
}

TEST_F(OwnershipTest, AnEvictedOrStoppedOwnerReleasesItsLeases) {
  ASSERT_TRUE(a->open("doc").ok());
  EXPECT_EQ(a->evictIdle(0s), 1);
  EXPECT_LE(store->lease("doc")->expiresInMs, 0);
  const auto start = Clock::now();
  ASSERT_TRUE(b->open("doc").ok());
  EXPECT_LT(Clock::now() - start, kLease / 2) << "the next node waited for a released lease";
  b->releaseLeases();
  EXPECT_LE(store->lease("doc")->expiresInMs, 0);
  EXPECT_EQ(store->lease("doc")->epoch, 2u);
}

}  // namespace
}  // namespace glint::server
