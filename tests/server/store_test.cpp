#include "glint/server/store.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "test_dirs.h"
#include "test_stores.h"

namespace glint::server {
namespace {

std::string freshDir(const std::string& name) {
  return freshTestDir("store-" + name);
}

DocumentRecord record(const std::string& id) {
  return {id, "name " + id, "edit-" + id, "view-" + id, 0, 0, 0};
}

LogEntry entry(std::uint64_t version, const std::string& op) {
  LogEntry e;
  e.version = version;
  e.author = "ann";
  e.clientSeq = static_cast<std::int64_t>(version);
  e.op = op;
  e.inverse = "{}";
  return e;
}

using StoreSuite = StoreTest;

TEST_P(StoreSuite, KeepsDocumentsLogsAndSnapshotsAcrossReopening) {
  const std::string dir = freshLocation("reopen");
  {
    auto store = Store::open(dir);
    ASSERT_TRUE(store.ok()) << store.error();
    ASSERT_TRUE(store.value()->createDocument(record("a"), R"({"v":1})").ok());
    ASSERT_TRUE(store.value()->appendLog("a", {entry(1, "one"), entry(2, "two")}).ok());
    ASSERT_TRUE(store.value()->writeSnapshot("a", {2, "snap2"}).ok());
    ASSERT_TRUE(store.value()->appendLog("a", {entry(3, "three")}).ok());
  }
  auto store = Store::open(dir);
  ASSERT_TRUE(store.ok());
  std::optional<DocumentRecord> a = store.value()->findDocument("a");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->version, 3u);
  EXPECT_EQ(a->editToken, "edit-a");
  const std::vector<LogEntry> log = store.value()->log("a");
  ASSERT_EQ(log.size(), 3u);
  EXPECT_EQ(log[2].op, "three");
  EXPECT_EQ(log[1].clientSeq, 2);
  EXPECT_EQ(store.value()->log("a", 1, 2).size(), 1u);
  EXPECT_EQ(store.value()->latestSnapshot("a")->document, "snap2");
  EXPECT_EQ(store.value()->latestSnapshot("a", 1)->version, 0u);
  EXPECT_EQ(store.value()->integrityCheck(), "ok");
}

TEST_P(StoreSuite, ABatchWithATakenVersionCommitsNothing) {
  auto store = Store::open(freshLocation("batch"));
  ASSERT_TRUE(store.ok());
  ASSERT_TRUE(store.value()->createDocument(record("a"), "{}").ok());
  ASSERT_TRUE(store.value()->appendLog("a", {entry(1, "one")}).ok());
  // Version 1 is taken: the whole batch rolls back, version 2 included.
  EXPECT_FALSE(store.value()->appendLog("a", {entry(2, "two"), entry(1, "again")}).ok());
  EXPECT_EQ(store.value()->log("a").size(), 1u);
  EXPECT_EQ(store.value()->findDocument("a")->version, 1u);
  // An unknown document takes no ops.
  EXPECT_FALSE(store.value()->appendLog("nobody", {entry(1, "x")}).ok());
}

TEST_P(StoreSuite, DeletingADocumentTakesItsLogAndImages) {
  auto store = Store::open(freshLocation("delete"));
  ASSERT_TRUE(store.ok());
  ASSERT_TRUE(store.value()->createDocument(record("a"), "{}").ok());
  ASSERT_TRUE(store.value()->appendLog("a", {entry(1, "one")}).ok());
  const std::vector<std::uint8_t> bytes{1, 2, 3};
  Result<std::int64_t> image = store.value()->putImage("a", "color", "png", bytes);
  ASSERT_TRUE(image.ok());
  EXPECT_EQ(store.value()->image(image.value())->bytes, bytes);
  Result<std::int64_t> unread = store.value()->putImage("a", "color", "png", bytes);
  ASSERT_TRUE(unread.ok());
  ASSERT_TRUE(store.value()->deleteImage(unread.value()).ok());
  EXPECT_FALSE(store.value()->image(unread.value()));
  ASSERT_TRUE(store.value()->deleteDocument("a").ok());
  EXPECT_FALSE(store.value()->findDocument("a"));
  EXPECT_TRUE(store.value()->log("a").empty());
  EXPECT_FALSE(store.value()->image(image.value()));
}

// A file larger than a part (1 MiB) is written a part per transaction and read back whole.
TEST_P(StoreSuite, ALargeFileIsKeptInPartsAndReadBackWhole) {
  std::vector<std::uint8_t> file((5u << 20) + 12345);
  for (std::size_t i = 0; i < file.size(); ++i) file[i] = static_cast<std::uint8_t>(i * 131 + 7);
  auto store = openFresh("parts");
  ASSERT_TRUE(store);
  ASSERT_TRUE(store->createDocument(record("a"), "{}").ok());
  Result<std::int64_t> put = store->putImage("a", "mesh", "obj", file);
  ASSERT_TRUE(put.ok()) << put.error();
  std::optional<StoredImage> back = store->image(put.value());
  ASSERT_TRUE(back);
  EXPECT_EQ(back->bytes, file);
  EXPECT_EQ(store->imageIdsOfFormat("obj"), std::vector<std::int64_t>{put.value()});
  EXPECT_EQ(store->integrityCheck(), "ok");
}

// A file whose parts were never finished (a stop between them) is not there, and is gone after
// a reopen.
TEST(SqliteStore, AFileLeftUnfinishedIsGoneAfterAReopen) {
  const std::string dir = freshDir("parts");
  std::vector<std::uint8_t> file((5u << 20) + 12345);
  for (std::size_t i = 0; i < file.size(); ++i) file[i] = static_cast<std::uint8_t>(i * 131 + 7);
  std::int64_t id = 0;
  {
    auto store = Store::open(dir);
    ASSERT_TRUE(store.ok());
    ASSERT_TRUE(store.value()->createDocument(record("a"), "{}").ok());
    Result<std::int64_t> put = store.value()->putImage("a", "mesh", "obj", file);
    ASSERT_TRUE(put.ok()) << put.error();
    id = put.value();
    std::optional<StoredImage> back = store.value()->image(id);
    ASSERT_TRUE(back);
    EXPECT_EQ(back->bytes, file);
    EXPECT_EQ(store.value()->imageIdsOfFormat("obj"), std::vector<std::int64_t>{id});
  }
  {
    // As a stop between two parts leaves it: the row says -1 parts.
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open((std::filesystem::path(dir) / "glint.db").c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, "UPDATE images SET parts = -1", nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  auto store = Store::open(dir);
  ASSERT_TRUE(store.ok());
  EXPECT_FALSE(store.value()->image(id));
  EXPECT_TRUE(store.value()->imageIdsOfFormat("obj").empty());
  EXPECT_EQ(store.value()->integrityCheck(), "ok");
}

// Commits leave the WAL to the checkpointer: SQLite's own automatic checkpoint ran inside the
// commit that pushed the WAL past 1,000 pages, under the store's lock, so that a small op of
// another document waited while an import's 18 MB were copied into the database and synced.
// With checkpoints off, a 24 MB file stays in the WAL until checkpointNow.
TEST(Store, ACommitNeverCheckpoints) {
  const std::string dir = freshDir("checkpoint");
  auto store =
      Store::open(dir, StoreOptions{.backgroundCheckpoints = false, .beforeCheckpoint = {}});
  ASSERT_TRUE(store.ok());
  ASSERT_TRUE(store.value()->createDocument(record("a"), "{}").ok());
  const std::filesystem::path db = std::filesystem::path(dir) / "glint.db";
  const auto before = std::filesystem::file_size(db);
  const std::vector<std::uint8_t> file(24u << 20, 7);
  ASSERT_TRUE(store.value()->putImage("a", "color", "png", file).ok());
  ASSERT_TRUE(store.value()->appendLog("a", {entry(1, "one")}).ok());
  EXPECT_LT(std::filesystem::file_size(db), before + (1u << 20)) << "a commit checkpointed";
  ASSERT_TRUE(store.value()->checkpointNow().ok());
  EXPECT_GE(std::filesystem::file_size(db), before + file.size());
}

// The server's store checkpoints in the background: the file reaches the database by itself.
TEST(Store, TheWalIsCheckpointedInTheBackground) {
  const std::string dir = freshDir("background");
  auto store = Store::open(dir);
  ASSERT_TRUE(store.ok());
  ASSERT_TRUE(store.value()->createDocument(record("a"), "{}").ok());
  const std::filesystem::path db = std::filesystem::path(dir) / "glint.db";
  const std::vector<std::uint8_t> file(24u << 20, 7);
  ASSERT_TRUE(store.value()->putImage("a", "color", "png", file).ok());
  for (int i = 0; i < 600 && std::filesystem::file_size(db) < file.size(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_GE(std::filesystem::file_size(db), file.size());
}

// ---- leases and fences (store.h, "Ownership") ----

// The first holder gets epoch 1; a second holder is told who holds it and until when; the
// holder renews at the same epoch.
TEST_P(StoreSuite, ALeaseHasOneHolderAtATime) {
  auto store = openFresh("lease-one");
  ASSERT_TRUE(store);
  ASSERT_TRUE(store->createDocument(record("a"), "{}").ok());
  Result<LeaseState> first = store->acquireLease("a", "node-1/x", "http://one", 10'000);
  ASSERT_TRUE(first.ok()) << first.error();
  EXPECT_TRUE(first->held);
  EXPECT_EQ(first->epoch, 1u);
  Result<LeaseState> second = store->acquireLease("a", "node-2/y", "http://two", 10'000);
  ASSERT_TRUE(second.ok());
  EXPECT_FALSE(second->held);
  EXPECT_EQ(second->holder, "node-1/x");
  EXPECT_EQ(second->url, "http://one");
  EXPECT_GT(second->expiresInMs, 5'000);
  EXPECT_LE(second->expiresInMs, 10'000);
  Result<LeaseState> again = store->acquireLease("a", "node-1/x", "http://one", 10'000);
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again->held);
  EXPECT_EQ(again->epoch, 1u);
  EXPECT_TRUE(store->renewLease("a", {"node-1/x", 1}, 10'000).value());
  EXPECT_FALSE(store->renewLease("a", {"node-2/y", 1}, 10'000).value());
  Result<LeaseState> none = store->acquireLease("nobody", "node-1/x", "http://one", 10'000);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error(), "not-found");
}

// An expired lease goes to the next holder at the next epoch; from then on the old holder's
// writes and renewals are refused, whatever they carry, and its writes leave nothing behind.
TEST_P(StoreSuite, AStaleHolderCanNeverWriteAgain) {
  auto store = openFresh("lease-fence");
  ASSERT_TRUE(store);
  ASSERT_TRUE(store->createDocument(record("a"), "{}").ok());
  Result<LeaseState> old = store->acquireLease("a", "node-1/x", "http://one", 150);
  ASSERT_TRUE(old.ok() && old->held);
  const Fence oldFence{"node-1/x", old->epoch};
  ASSERT_TRUE(store->appendLog("a", {entry(1, "one")}, oldFence).ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  Result<LeaseState> taken = store->acquireLease("a", "node-2/y", "http://two", 10'000);
  ASSERT_TRUE(taken.ok());
  ASSERT_TRUE(taken->held);
  EXPECT_EQ(taken->epoch, old->epoch + 1);
  const Fence newFence{"node-2/y", taken->epoch};

  Result<bool> stale = store->appendLog("a", {entry(2, "stale")}, oldFence);
  ASSERT_FALSE(stale.ok());
  EXPECT_TRUE(wasFenced(stale.problems())) << stale.error();
  EXPECT_FALSE(store->writeSnapshot("a", {1, "stale snapshot"}, oldFence).ok());
  EXPECT_FALSE(store->renewLease("a", oldFence, 10'000).value());
  // The old holder cannot take it back while the new one holds it.
  EXPECT_FALSE(store->acquireLease("a", "node-1/x", "http://one", 10'000)->held);
  // An epoch from the future, or the right epoch under another name, passes no better.
  EXPECT_FALSE(store->appendLog("a", {entry(2, "x")}, {"node-2/y", taken->epoch + 1}).ok());
  EXPECT_FALSE(store->appendLog("a", {entry(2, "x")}, {"node-1/x", taken->epoch}).ok());

  ASSERT_TRUE(store->appendLog("a", {entry(2, "two")}, newFence).ok());
  const std::vector<LogEntry> log = store->log("a");
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log[1].op, "two");
  EXPECT_EQ(store->findDocument("a")->version, 2u);
  EXPECT_EQ(store->latestSnapshot("a")->version, 0u);
}

// A released lease is taken at once, at the next epoch; its old holder's fence no longer passes.
TEST_P(StoreSuite, AReleasedLeaseIsTakenWithoutWaiting) {
  auto store = openFresh("lease-release");
  ASSERT_TRUE(store);
  ASSERT_TRUE(store->createDocument(record("a"), "{}").ok());
  Result<LeaseState> first = store->acquireLease("a", "node-1/x", "http://one", 60'000);
  ASSERT_TRUE(first.ok() && first->held);
  ASSERT_TRUE(store->releaseLease("a", {"node-1/x", first->epoch}).ok());
  EXPECT_LE(store->lease("a")->expiresInMs, 0);
  Result<LeaseState> second = store->acquireLease("a", "node-2/y", "http://two", 60'000);
  ASSERT_TRUE(second.ok());
  EXPECT_TRUE(second->held);
  EXPECT_EQ(second->epoch, first->epoch + 1);
  EXPECT_FALSE(store->appendLog("a", {entry(1, "x")}, {"node-1/x", first->epoch}).ok());
  // Deleting the document takes its lease too.
  ASSERT_TRUE(store->deleteDocument("a").ok());
  EXPECT_FALSE(store->lease("a"));
}

// Two stores on one database (two nodes): many rounds of a takeover racing the old holder's
// commits; every commit the old holder got a yes for is in the log, the versions are
// consecutive, and no commit after the takeover was accepted from the old holder.
TEST_P(StoreSuite, ATakeoverRacingACommitLosesNoAcknowledgedWrite) {
  const std::string location = freshLocation("lease-race");
  auto one = openAt(location);
  ASSERT_TRUE(one);
  auto two = openAt(location);
  ASSERT_TRUE(two);
  ASSERT_TRUE(one->createDocument(record("a"), "{}").ok());
  std::uint64_t version = 0;
  for (int round = 0; round < 20; ++round) {
    Store& holder = round % 2 ? *two : *one;
    Store& taker = round % 2 ? *one : *two;
    const std::string holderName = round % 2 ? "two" : "one";
    const std::string takerName = round % 2 ? "one" : "two";
    Result<LeaseState> held = holder.acquireLease("a", holderName, "", 40);
    ASSERT_TRUE(held.ok() && held->held) << round;
    std::atomic<bool> stop{false};
    std::atomic<std::uint64_t> acked{version};
    std::thread writer([&] {
      const Fence fence{holderName, held->epoch};
      for (std::uint64_t v = version + 1; !stop; ++v) {
        if (!holder.appendLog("a", {entry(v, "v" + std::to_string(v))}, fence).ok()) break;
        acked = v;
        // A breath between commits: SQLite's lock is not fair between connections, and a
        // writer that takes it back at once would starve the taker's busy handler.
        std::this_thread::sleep_for(std::chrono::microseconds(300));
      }
    });
    bool tookIt = false;
    std::string problem;
    while (!tookIt && problem.empty()) {
      Result<LeaseState> taken = taker.acquireLease("a", takerName, "", 60'000);
      if (!taken.ok()) problem = taken.error();
      tookIt = taken.ok() && taken->held;
      if (!tookIt) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (!tookIt) {
      stop = true;
      writer.join();
      FAIL() << "round " << round << ": " << problem;
    }
    const std::uint64_t atTakeover = taker.findDocument("a")->version;
    stop = true;
    writer.join();
    EXPECT_EQ(acked.load(), atTakeover) << "round " << round;
    version = atTakeover;
    ASSERT_TRUE(taker.releaseLease("a", {takerName, taker.lease("a")->epoch}).ok());
  }
  const std::vector<LogEntry> log = one->log("a", 0, UINT64_MAX, SIZE_MAX, LogColumns::Metadata);
  ASSERT_EQ(log.size(), version);
  for (std::size_t i = 0; i < log.size(); ++i) EXPECT_EQ(log[i].version, i + 1);
  EXPECT_GT(version, 20u);
}

TEST_P(StoreSuite, ASettingIsWrittenOnceAndReadByEveryone) {
  auto store = openFresh("settings");
  ASSERT_TRUE(store);
  EXPECT_EQ(store->setting("owner-token", "first").value(), "first");
  EXPECT_EQ(store->setting("owner-token", "second").value(), "first");
}

// ---- named versions (issue 15) ---------------------------------------------------------------

NamedVersion named(const std::string& name, std::uint64_t version) {
  return {name, version, "t-0123456789abcdef", "pipeline", 0};
}

// Names are kept across a reopen, unique per document (a taken name stores nothing), listed by
// version then name, and go with their document.
TEST_P(StoreSuite, WebhooksAreKeptPerDocumentAndGoWithIt) {
  const std::string location = freshLocation("webhooks");
  std::int64_t first = 0;
  {
    auto store = openAt(location);
    ASSERT_TRUE(store);
    ASSERT_TRUE(store->createDocument(record("a"), "{}").ok());
    ASSERT_TRUE(store->createDocument(record("b"), "{}").ok());
    Result<std::int64_t> added = store->addWebhook(
        "a", {0, "a", "http://127.0.0.1:9/hook", {"version-named", "comment-resolved"}, "s1", 0});
    ASSERT_TRUE(added.ok());
    first = added.value();
    ASSERT_TRUE(
        store->addWebhook("a", {0, "a", "https://ci.example/x", {"version-named"}, "s2", 5}).ok());
    ASSERT_TRUE(
        store->addWebhook("b", {0, "b", "https://ci.example/b", {"comment-resolved"}, "s3", 5})
            .ok());
    // No such document: a problem, nothing stored.
    EXPECT_FALSE(
        store->addWebhook("nobody", {0, "nobody", "http://x/", {"version-named"}, "s", 0}).ok());
    EXPECT_TRUE(store->webhooks("nobody").empty());
  }
  auto store = openAt(location);
  ASSERT_TRUE(store);
  const std::vector<Webhook> hooks = store->webhooks("a");
  ASSERT_EQ(hooks.size(), 2u);
  EXPECT_EQ(hooks[0].id, first);
  EXPECT_EQ(hooks[0].docId, "a");
  EXPECT_EQ(hooks[0].url, "http://127.0.0.1:9/hook");
  EXPECT_EQ(hooks[0].events, (std::vector<std::string>{"version-named", "comment-resolved"}));
  EXPECT_EQ(hooks[0].secret, "s1");
  EXPECT_GT(hooks[0].createdMs, 1'600'000'000'000);  // written as now
  EXPECT_EQ(hooks[1].createdMs, 5);
  EXPECT_FALSE(store->deleteWebhook("b", first).value());  // another document's
  EXPECT_TRUE(store->deleteWebhook("a", first).value());
  EXPECT_FALSE(store->deleteWebhook("a", first).value());
  EXPECT_EQ(store->webhooks("a").size(), 1u);
  ASSERT_TRUE(store->deleteDocument("a").ok());
  EXPECT_TRUE(store->webhooks("a").empty());
  EXPECT_EQ(store->webhooks("b").size(), 1u);
  EXPECT_EQ(store->integrityCheck(), "ok");
}

TEST_P(StoreSuite, NamedVersionsAreKeptUniquePerDocumentAndGoWithIt) {
  const std::string location = freshLocation("named");
  {
    auto store = openAt(location);
    ASSERT_TRUE(store);
    ASSERT_TRUE(store->createDocument(record("a"), "{}").ok());
    ASSERT_TRUE(store->createDocument(record("b"), "{}").ok());
    ASSERT_TRUE(store->appendLog("a", {entry(1, "one"), entry(2, "two")}).ok());
    EXPECT_TRUE(store->addNamedVersion("a", named("approved for shot 12", 2)).value());
    // Taken: refused, and the first one stays as it was.
    EXPECT_FALSE(store->addNamedVersion("a", named("approved for shot 12", 1)).value());
    // Another document may use the same name; one version may carry several names.
    EXPECT_TRUE(store->addNamedVersion("b", named("approved for shot 12", 0)).value());
    EXPECT_TRUE(store->addNamedVersion("a", named("Zebra", 1)).value());
    EXPECT_TRUE(store->addNamedVersion("a", named("first", 1)).value());
    EXPECT_TRUE(store->addNamedVersion("a", named("\u00e9t\u00e9 / v2", 2)).value());
    // No such document: a problem, nothing stored.
    EXPECT_FALSE(store->addNamedVersion("nobody", named("x", 0)).ok());
    EXPECT_TRUE(store->namedVersions("nobody").empty());
  }
  auto store = openAt(location);
  ASSERT_TRUE(store);
  const std::vector<NamedVersion> all = store->namedVersions("a");
  std::vector<std::pair<std::uint64_t, std::string>> order;
  for (const NamedVersion& n : all) order.emplace_back(n.version, n.name);
  // By version, then by name in byte order (upper case before lower, ASCII before UTF-8).
  EXPECT_EQ(
      order,
      (std::vector<std::pair<std::uint64_t, std::string>>{
          {1, "Zebra"}, {1, "first"}, {2, "approved for shot 12"}, {2, "\u00e9t\u00e9 / v2"}}));
  std::optional<NamedVersion> approved = store->namedVersion("a", "approved for shot 12");
  ASSERT_TRUE(approved);
  EXPECT_EQ(approved->version, 2u);
  EXPECT_EQ(approved->author, "t-0123456789abcdef");
  EXPECT_EQ(approved->authorName, "pipeline");
  EXPECT_GT(approved->timeMs, 1'600'000'000'000);  // written as now
  EXPECT_FALSE(store->namedVersion("a", "approved"));
  EXPECT_EQ(store->namedVersion("b", "approved for shot 12")->version, 0u);

  EXPECT_TRUE(store->deleteNamedVersion("a", "Zebra").value());
  EXPECT_FALSE(store->deleteNamedVersion("a", "Zebra").value());
  EXPECT_EQ(store->namedVersions("a").size(), 3u);
  ASSERT_TRUE(store->deleteDocument("a").ok());
  EXPECT_TRUE(store->namedVersions("a").empty());
  EXPECT_FALSE(store->namedVersion("a", "first"));
  EXPECT_EQ(store->namedVersions("b").size(), 1u);
  EXPECT_EQ(store->integrityCheck(), "ok");
}

// Naming is a write of the document: a holder whose lease was taken over can do neither.
TEST_P(StoreSuite, AStaleHolderCanNeitherNameNorUnnameAVersion) {
  auto store = openFresh("named-fence");
  ASSERT_TRUE(store);
  ASSERT_TRUE(store->createDocument(record("a"), "{}").ok());
  Result<LeaseState> old = store->acquireLease("a", "node-1/x", "http://one", 150);
  ASSERT_TRUE(old.ok() && old->held);
  const Fence oldFence{"node-1/x", old->epoch};
  ASSERT_TRUE(store->addNamedVersion("a", named("kept", 0), oldFence).value());
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  Result<LeaseState> taken = store->acquireLease("a", "node-2/y", "http://two", 10'000);
  ASSERT_TRUE(taken.ok() && taken->held);
  Result<bool> stale = store->addNamedVersion("a", named("stale", 0), oldFence);
  ASSERT_FALSE(stale.ok());
  EXPECT_TRUE(wasFenced(stale.problems())) << stale.error();
  Result<bool> unnamed = store->deleteNamedVersion("a", "kept", oldFence);
  ASSERT_FALSE(unnamed.ok());
  EXPECT_TRUE(wasFenced(unnamed.problems())) << unnamed.error();
  EXPECT_EQ(store->namedVersions("a"),
            std::vector<NamedVersion>{*store->namedVersion("a", "kept")});
  EXPECT_TRUE(store->addNamedVersion("a", named("fresh", 0), {"node-2/y", taken->epoch}).value());
  EXPECT_EQ(store->namedVersions("a").size(), 2u);
}

// ---- comments (issue 15) -----------------------------------------------------------------------

StoredComment comment(const std::string& text, std::uint64_t version) {
  StoredComment c;
  c.version = version;
  c.author = "a-0123456789abcdef";
  c.authorName = "Ann";
  c.text = text;
  c.pin = R"({"camera":{"distance":3.0,"fovY":40.0,"pitch":0.1,"yaw":0.2},"light":[0.0,1.0,1.0]})";
  return c;
}

// Comments and their threads are kept across a reopen as written (the pin byte for byte),
// numbered by the store, listed oldest first per document; replying to, resolving or deleting
// another document's comment changes nothing; deleting a comment takes its thread, deleting the
// document takes its comments.
TEST_P(StoreSuite, CommentsAndThreadsAreKeptPerDocumentAndGoWithIt) {
  const std::string location = freshLocation("comments");
  std::int64_t first = 0;
  std::int64_t second = 0;
  std::int64_t onB = 0;
  {
    auto store = openAt(location);
    ASSERT_TRUE(store);
    ASSERT_TRUE(store->createDocument(record("a"), "{}").ok());
    ASSERT_TRUE(store->createDocument(record("b"), "{}").ok());
    first = store->addComment("a", comment("too sharp here", 3)).value();
    StoredComment withThread = comment("\u00e9t\u00e9: warmer?", 4);
    withThread.replies = {{"a-1", "Bob", 5, "agreed"}, {"t-2", "ci", 6, "done in v5"}};
    second = store->addComment("a", withThread).value();
    onB = store->addComment("b", comment("on b", 0)).value();
    EXPECT_GT(second, first);
    // No such document: a problem, nothing stored.
    EXPECT_FALSE(store->addComment("nobody", comment("x", 0)).ok());
    EXPECT_TRUE(store->comments("nobody").empty());
    EXPECT_TRUE(store->addCommentReply("a", first, {"a-1", "Bob", 0, "softer?"}).value());
    // Another document's comment, or none: false, nothing stored.
    EXPECT_FALSE(store->addCommentReply("b", first, {"a-1", "Bob", 0, "misfiled"}).value());
    EXPECT_FALSE(store->addCommentReply("a", 999999, {"a-1", "Bob", 0, "nowhere"}).value());
    EXPECT_TRUE(store->setCommentResolved("a", first, true, "a-1", "Bob", 0).value());
    EXPECT_FALSE(store->setCommentResolved("b", first, false, "a-1", "Bob", 0).value());
  }
  auto store = openAt(location);
  ASSERT_TRUE(store);
  const std::vector<StoredComment> all = store->comments("a");
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(store->commentCount("a"), 2u);
  EXPECT_EQ(all[0].id, first);
  EXPECT_EQ(all[0].text, "too sharp here");
  EXPECT_EQ(all[0].version, 3u);
  EXPECT_EQ(all[0].author, "a-0123456789abcdef");
  EXPECT_EQ(all[0].authorName, "Ann");
  EXPECT_GT(all[0].timeMs, 1'600'000'000'000);  // written as now
  EXPECT_EQ(all[0].pin, comment("", 0).pin);
  EXPECT_TRUE(all[0].resolved);
  EXPECT_EQ(all[0].resolvedBy, "a-1");
  EXPECT_EQ(all[0].resolvedByName, "Bob");
  EXPECT_GT(all[0].resolvedMs, 1'600'000'000'000);
  ASSERT_EQ(all[0].replies.size(), 1u);
  EXPECT_EQ(all[0].replies[0].text, "softer?");
  EXPECT_EQ(all[1].id, second);
  EXPECT_FALSE(all[1].resolved);
  EXPECT_EQ(all[1].resolvedBy, "");
  EXPECT_EQ(all[1].replies, (std::vector<StoredReply>{{"a-1", "Bob", 5, "agreed"},
                                                      {"t-2", "ci", 6, "done in v5"}}));
  EXPECT_EQ(store->comment("a", second), all[1]);
  EXPECT_FALSE(store->comment("b", second));  // the id is a's
  // Reopened: who and when are the reopener's.
  EXPECT_TRUE(store->setCommentResolved("a", first, false, "t-9", "pipeline", 77).value());
  EXPECT_FALSE(store->comment("a", first)->resolved);
  EXPECT_EQ(store->comment("a", first)->resolvedBy, "t-9");
  EXPECT_EQ(store->comment("a", first)->resolvedMs, 77);

  EXPECT_FALSE(store->deleteComment("b", second).value());
  EXPECT_TRUE(store->deleteComment("a", second).value());
  EXPECT_FALSE(store->deleteComment("a", second).value());
  EXPECT_FALSE(store->comment("a", second));
  EXPECT_EQ(store->comments("a").size(), 1u);
  ASSERT_TRUE(store->deleteDocument("a").ok());
  EXPECT_TRUE(store->comments("a").empty());
  EXPECT_EQ(store->commentCount("a"), 0u);
  EXPECT_EQ(store->comments("b").size(), 1u);
  EXPECT_EQ(store->comment("b", onB)->text, "on b");
  EXPECT_EQ(store->integrityCheck(), "ok");
}

// Commenting is a write of the document: a holder whose lease was taken over can do none of it.
TEST_P(StoreSuite, AStaleHolderCanNeitherCommentReplyResolveNorDelete) {
  auto store = openFresh("comment-fence");
  ASSERT_TRUE(store);
  ASSERT_TRUE(store->createDocument(record("a"), "{}").ok());
  Result<LeaseState> old = store->acquireLease("a", "node-1/x", "http://one", 150);
  ASSERT_TRUE(old.ok() && old->held);
  const Fence oldFence{"node-1/x", old->epoch};
  const std::int64_t kept = store->addComment("a", comment("kept", 0), oldFence).value();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  Result<LeaseState> taken = store->acquireLease("a", "node-2/y", "http://two", 10'000);
  ASSERT_TRUE(taken.ok() && taken->held);
  Result<std::int64_t> stale = store->addComment("a", comment("stale", 0), oldFence);
  ASSERT_FALSE(stale.ok());
  EXPECT_TRUE(wasFenced(stale.problems())) << stale.error();
  Result<bool> reply = store->addCommentReply("a", kept, {"a-1", "Bob", 0, "x"}, oldFence);
  ASSERT_FALSE(reply.ok());
  EXPECT_TRUE(wasFenced(reply.problems())) << reply.error();
  Result<bool> resolved = store->setCommentResolved("a", kept, true, "a-1", "Bob", 0, oldFence);
  ASSERT_FALSE(resolved.ok());
  EXPECT_TRUE(wasFenced(resolved.problems())) << resolved.error();
  Result<bool> deleted = store->deleteComment("a", kept, oldFence);
  ASSERT_FALSE(deleted.ok());
  EXPECT_TRUE(wasFenced(deleted.problems())) << deleted.error();
  const std::vector<StoredComment> left = store->comments("a");
  ASSERT_EQ(left.size(), 1u);
  EXPECT_EQ(left[0].text, "kept");
  EXPECT_FALSE(left[0].resolved);
  EXPECT_TRUE(left[0].replies.empty());
  EXPECT_TRUE(store->deleteComment("a", kept, {"node-2/y", taken->epoch}).value());
}

/// Runs `sql` on the database a store at `location` opens (SQLite: its glint.db).
void runSql(Backend backend, const std::string& location, const std::string& sql) {
  if (backend == Backend::Sqlite) {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open((std::filesystem::path(location) / "glint.db").c_str(), &db), SQLITE_OK);
    EXPECT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK)
        << sqlite3_errmsg(db);
    sqlite3_close(db);
    return;
  }
  PGconn* conn = PQconnectdb(location.c_str());
  ASSERT_EQ(PQstatus(conn), CONNECTION_OK) << PQerrorMessage(conn);
  PGresult* r = PQexec(conn, sql.c_str());
  EXPECT_EQ(PQresultStatus(r), PGRES_COMMAND_OK) << PQerrorMessage(conn);
  PQclear(r);
  PQfinish(conn);
}

// A database from before named versions (SQLite schema 4; PostgreSQL migration 1) opens, gains
// the table and keeps its rows.
TEST_P(StoreSuite, AnOlderSchemaGainsNamedVersions) {
  const std::string location = freshLocation("schema-before-names");
  {
    auto store = openAt(location);
    ASSERT_TRUE(store);
    ASSERT_TRUE(store->createDocument(record("a"), "{}").ok());
    ASSERT_TRUE(store->appendLog("a", {entry(1, "one")}).ok());
  }
  // As Glint before named versions (and comments and webhooks, which came after them) left it.
  runSql(GetParam(), location,
         GetParam() == Backend::Sqlite
             ? "DROP TABLE webhooks; DROP TABLE comment_replies; DROP TABLE comments; "
               "DROP TABLE named_versions; PRAGMA user_version = 4;"
             : "DROP TABLE webhooks; DROP TABLE comment_replies; DROP TABLE comments; "
               "DROP TABLE named_versions; DELETE FROM schema_migrations WHERE version >= 2;");
  auto store = openAt(location);
  ASSERT_TRUE(store);
  EXPECT_EQ(store->log("a").size(), 1u);
  EXPECT_TRUE(store->namedVersions("a").empty());
  EXPECT_TRUE(store->addNamedVersion("a", named("one", 1)).value());
  EXPECT_EQ(store->namedVersion("a", "one")->version, 1u);
  EXPECT_EQ(store->integrityCheck(), "ok");
}

TEST_P(StoreSuite, AnOlderSchemaGainsComments) {
  const std::string location = freshLocation("schema-before-comments");
  {
    auto store = openAt(location);
    ASSERT_TRUE(store);
    ASSERT_TRUE(store->createDocument(record("a"), "{}").ok());
    ASSERT_TRUE(store->addNamedVersion("a", named("kept", 0)).value());
  }
  // As Glint before comments (and webhooks, which came after them) left it.
  runSql(GetParam(), location,
         GetParam() == Backend::Sqlite
             ? "DROP TABLE webhooks; DROP TABLE comment_replies; DROP TABLE comments; "
               "PRAGMA user_version = 5;"
             : "DROP TABLE webhooks; DROP TABLE comment_replies; DROP TABLE comments; "
               "DELETE FROM schema_migrations WHERE version >= 3;");
  auto store = openAt(location);
  ASSERT_TRUE(store);
  EXPECT_EQ(store->namedVersions("a").size(), 1u);
  EXPECT_TRUE(store->comments("a").empty());
  const std::int64_t id = store->addComment("a", comment("first", 0)).value();
  EXPECT_TRUE(store->addCommentReply("a", id, {"a-1", "Bob", 0, "second"}).value());
  EXPECT_EQ(store->comment("a", id)->replies.size(), 1u);
  EXPECT_EQ(store->integrityCheck(), "ok");
}

TEST_P(StoreSuite, AnOlderSchemaGainsWebhooks) {
  const std::string location = freshLocation("schema-before-webhooks");
  {
    auto store = openAt(location);
    ASSERT_TRUE(store);
    ASSERT_TRUE(store->createDocument(record("a"), "{}").ok());
    ASSERT_TRUE(store->addNamedVersion("a", named("kept", 0)).value());
  }
  // As Glint before webhooks left it.
  runSql(GetParam(), location,
         GetParam() == Backend::Sqlite
             ? "DROP TABLE webhooks; PRAGMA user_version = 6;"
             : "DROP TABLE webhooks; DELETE FROM schema_migrations WHERE version = 4;");
  auto store = openAt(location);
  ASSERT_TRUE(store);
  EXPECT_EQ(store->namedVersions("a").size(), 1u);
  EXPECT_TRUE(store->webhooks("a").empty());
  ASSERT_TRUE(
      store->addWebhook("a", {0, "a", "http://127.0.0.1:9/", {"version-named"}, "s", 0}).ok());
  EXPECT_EQ(store->webhooks("a").size(), 1u);
  EXPECT_EQ(store->integrityCheck(), "ok");
}

GLINT_ON_BOTH_STORES(StoreSuite);

}  // namespace
}  // namespace glint::server
