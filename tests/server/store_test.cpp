#include "glint/server/store.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace glint::server {
namespace {

std::string freshDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("glint-store-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir.string();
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
  Result<std::int64_t> image = store.value()->putImage({0, "a", "color", "png", {1, 2, 3}});
  ASSERT_TRUE(image.ok());
  EXPECT_EQ(store.value()->image(image.value())->bytes, (std::vector<std::uint8_t>{1, 2, 3}));
  ASSERT_TRUE(store.value()->deleteDocument("a").ok());
  EXPECT_FALSE(store.value()->findDocument("a"));
  EXPECT_TRUE(store.value()->log("a").empty());
  EXPECT_FALSE(store.value()->image(image.value()));
}

}  // namespace
}  // namespace glint::server
