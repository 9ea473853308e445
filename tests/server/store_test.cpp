#include "glint/server/store.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "test_dirs.h"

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

TEST(Store, KeepsDocumentsLogsAndSnapshotsAcrossReopening) {
  const std::string dir = freshDir("reopen");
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

TEST(Store, ABatchWithATakenVersionCommitsNothing) {
  auto store = Store::open(freshDir("batch"));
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

TEST(Store, DeletingADocumentTakesItsLogAndImages) {
  auto store = Store::open(freshDir("delete"));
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

// A file larger than a part (1 MiB) is written a part per transaction and read back whole; one
// whose parts were never finished (a stop between them) is not there, and is gone after a reopen.
TEST(Store, ALargeFileIsKeptInPartsAndReadBackWhole) {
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

}  // namespace
}  // namespace glint::server
