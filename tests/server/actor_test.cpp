// The document actor and the registry, without sockets, GL or sleeps: commands run when the
// test runs the ManualRunner, and a RecordingSink shows what each client would receive.
#include <gtest/gtest.h>

#include <filesystem>

#include <nlohmann/json.hpp>

#include "glint/core/examples.h"
#include "glint/server/session.h"
#include "manual_runner.h"
#include "recording_sink.h"

namespace glint::server {
namespace {

using nlohmann::json;

constexpr const char* kOwner = "owner-token-owner-token-owner-tok";

class ActorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = freshTestDir("actor");
    store = std::move(Store::open(dir).value());
    hub = std::make_unique<Hub>(*store, nullptr, Limits{}, kOwner, &actors, &loaders);
    ASSERT_TRUE(hub->create("doc", makeDefaultDocument(), "doc").ok());
    session = openNow("doc");
  }
  void TearDown() override {
    actors.runAll();
    session.reset();
    hub.reset();
    store.reset();
    std::filesystem::remove_all(dir);
  }

  /// Opens a document through the loader runner, running it.
  std::shared_ptr<Session> openNow(const std::string& id) {
    std::shared_ptr<Session> out;
    hub->openAsync(id, [&](Result<std::shared_ptr<Session>> s) {
      if (s) out = s.value();
    });
    loaders.runAll();
    return out;
  }

  /// Joins a client (run to completion) and returns its sink.
  std::shared_ptr<RecordingSink> joinAs(std::int64_t client, Author author,
                                        Role role = Role::Edit) {
    auto sink = std::make_shared<RecordingSink>();
    bool joined = false;
    session->postJoin({client, std::move(author), role, Grant::Edit, sink, 8, {}, std::nullopt},
                      [&](Result<bool> r) { joined = r.ok(); });
    actors.runAll();
    EXPECT_TRUE(joined);
    return sink;
  }

  ManualRunner actors, loaders;
  std::string dir;
  std::unique_ptr<Store> store;
  std::unique_ptr<Hub> hub;
  std::shared_ptr<Session> session;
};

TEST_F(ActorTest, CommandsRunOnTheActorNotOnTheCallersThread) {
  auto ann = joinAs(1, {"a-ann", "Ann"});
  const std::size_t before = ann->texts.size();
  session->postOp(1, 7, SetDiffuseOp{{0.1, 0.2, 0.3}});
  // Posting returned without doing the work: no answer, no new version yet.
  EXPECT_EQ(ann->texts.size(), before);
  EXPECT_EQ(session->snapshot()->version, 0u);
  EXPECT_GT(actors.runAll(), 0);
  const std::vector<json> acks = ann->ofType("ack");
  ASSERT_EQ(acks.size(), 1u);
  EXPECT_EQ(acks[0]["seq"], 7);
  EXPECT_EQ(session->snapshot()->version, 1u);
}

TEST_F(ActorTest, OpsQueuedTogetherAreCommittedTogetherAndAnsweredInOrder) {
  auto ann = joinAs(1, {"a-ann", "Ann"});
  auto bob = joinAs(2, {"a-bob", "Bob"});
  session->postOp(1, 1, SetDiffuseOp{{0.1, 0, 0}});
  session->postOp(1, 2, RemoveConfigurationOp{99});  // invalid: refused in its place
  session->postOp(1, 3, SetDiffuseOp{{0.3, 0, 0}});
  session->postOp(2, 1, SetDiffuseOp{{0.4, 0, 0}});
  actors.runAll();
  // Ann hears ack 1, reject 2, ack 3 in that order; Bob's op is version 3.
  std::vector<std::pair<std::string, int>> heard;
  for (const json& t : ann->texts)
    if (t["type"] == "ack" || t["type"] == "reject")
      heard.push_back({t["type"].get<std::string>(), t["seq"].get<int>()});
  const std::vector<std::pair<std::string, int>> expected = {{"ack", 1}, {"reject", 2}, {"ack", 3}};
  EXPECT_EQ(heard, expected);
  const std::vector<json> ops = ann->ofType("op");
  ASSERT_EQ(ops.size(), 1u);
  EXPECT_EQ(ops[0]["version"], 3);
  EXPECT_EQ(ops[0]["author_id"], "a-bob");
  // One log, consecutive versions, each row with its effect and its author's id and name.
  const std::vector<LogEntry> log = store->log("doc");
  ASSERT_EQ(log.size(), 3u);
  for (std::size_t i = 0; i < log.size(); ++i) {
    EXPECT_EQ(log[i].version, i + 1);
    EXPECT_FALSE(log[i].effect.empty());
  }
  EXPECT_EQ(log[2].author, "a-bob");
  EXPECT_EQ(log[2].authorName, "Bob");
}

TEST_F(ActorTest, TwoClientsWithOneNameDoNotShareAnUndoList) {
  auto first = joinAs(1, {"a-first", "Sam"});
  auto second = joinAs(2, {"a-second", "Sam"});
  session->postOp(1, 1, SetDiffuseOp{{0.5, 0.5, 0.5}});
  session->postUndo(2, 1, false);
  actors.runAll();
  const std::vector<json> rejects = second->ofType("reject");
  ASSERT_EQ(rejects.size(), 1u);
  EXPECT_EQ(rejects[0]["code"], "nothing-to-undo");
  EXPECT_EQ(session->snapshot()->scene.diffuse, Rgb(0.5, 0.5, 0.5));
  // The same author on a second connection (the same key) undoes it.
  auto again = joinAs(3, {"a-first", "Sam (laptop)"});
  session->postUndo(3, 1, false);
  actors.runAll();
  EXPECT_EQ(again->ofType("ack").size(), 1u);
  EXPECT_NE(session->snapshot()->scene.diffuse, Rgb(0.5, 0.5, 0.5));
}

TEST_F(ActorTest, AConflictIsSaidOnceAndTheNextUndoPassesOverIt) {
  auto ann = joinAs(1, {"a-ann", "Ann"});
  auto bob = joinAs(2, {"a-bob", "Bob"});
  const Document start = *session->snapshot();
  session->postOp(1, 1, brushAt(0.1, 0.1));   // v1: Ann's older op, elsewhere
  session->postOp(1, 2, brushAt(0.5, 0.5));   // v2: Ann's last op
  session->postOp(2, 1, brushAt(0.51, 0.5));  // v3: Bob paints over it
  actors.runAll();
  session->postUndo(1, 3, false);
  actors.runAll();
  std::vector<json> rejects = ann->ofType("reject");
  ASSERT_EQ(rejects.size(), 1u);
  EXPECT_EQ(rejects[0]["code"], "conflict");
  EXPECT_NE(rejects[0]["message"].get<std::string>().find("Bob"), std::string::npos);
  // The next undo passes over v2 and takes back v1.
  session->postUndo(1, 4, false);
  actors.runAll();
  const std::vector<json> acks = ann->ofType("ack");
  ASSERT_FALSE(acks.empty());
  EXPECT_EQ(acks.back()["seq"], 4);
  EXPECT_EQ(acks.back()["skipped"], json::array({2}));
  const Document now = *session->snapshot();
  EXPECT_EQ(now.highlight.configs[0].color.at(12, 12), start.highlight.configs[0].color.at(12, 12));
  // Bob's stroke (and Ann's overwritten one under it) stay.
  EXPECT_NE(now.highlight.configs[0].color, start.highlight.configs[0].color);
  // Once Bob takes his stroke back, Ann's v2 is hers to undo again.
  session->postUndo(2, 2, false);
  session->postUndo(1, 5, false);
  actors.runAll();
  EXPECT_EQ(ann->ofType("ack").back()["seq"], 5);
  EXPECT_EQ(session->snapshot()->highlight.configs[0].color, start.highlight.configs[0].color);
}

TEST_F(ActorTest, AnOlderOpUnderAPassedOverOneIsPassedOverToo) {
  auto ann = joinAs(1, {"a-ann", "Ann"});
  auto bob = joinAs(2, {"a-bob", "Bob"});
  session->postOp(1, 1, SetDiffuseOp{{0.1, 0.1, 0.1}});  // v1
  session->postOp(1, 2, brushAt(0.5, 0.5));              // v2
  session->postOp(1, 3, SetDiffuseOp{{0.2, 0.2, 0.2}});  // v3: overwritten by Bob
  session->postOp(2, 1, SetDiffuseOp{{0.9, 0.9, 0.9}});  // v4
  actors.runAll();
  session->postUndo(1, 4, false);  // conflict (v3)
  session->postUndo(1, 5, false);  // passes over v3 and undoes v2
  session->postUndo(1, 6, false);  // v1 lies under v3 (the diffuse colour): passed over too
  actors.runAll();
  const std::vector<json> acks = ann->ofType("ack");
  ASSERT_GE(acks.size(), 4u);
  EXPECT_EQ(acks[acks.size() - 1]["seq"], 5);
  const std::vector<json> rejects = ann->ofType("reject");
  ASSERT_EQ(rejects.size(), 2u);
  EXPECT_EQ(rejects[1]["seq"], 6);
  EXPECT_EQ(rejects[1]["code"], "conflict");
  EXPECT_EQ(session->snapshot()->scene.diffuse, Rgb(0.9, 0.9, 0.9));
}

TEST_F(ActorTest, SelectionIsEachClientsOwnAndCostsNoVersion) {
  auto ann = joinAs(1, {"a-ann", "Ann"});
  AddConfigurationOp side;
  side.key = {0.6, 0, 0.8};
  side.name = "side";
  session->postOp(1, 1, side);
  actors.runAll();
  ASSERT_EQ(ann->ofType("ack").size(), 1u);
  const std::uint64_t version = session->snapshot()->version;
  const int saved = session->snapshot()->highlight.selected;
  auto bob = joinAs(2, {"a-bob", "Bob"});
  protocol::PeerPresenceMessage onSecondKey;
  onSecondKey.config = 1;
  onSecondKey.tool = "brush";
  session->postPresence(2, onSecondKey);
  actors.runAll();
  // Ann sees where Bob is; the document (and so Ann's areas) did not move, no version went.
  const std::vector<json> seen = ann->ofType("presence");
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0]["config"], 1);
  EXPECT_EQ(session->snapshot()->version, version);
  EXPECT_EQ(session->snapshot()->highlight.selected, saved);
  // A newcomer starts on the saved key and sees Bob's choice in the client list.
  auto cy = joinAs(3, {"a-cy", "Cy"});
  const std::vector<json> welcome = cy->ofType("welcome");
  ASSERT_EQ(welcome.size(), 1u);
  EXPECT_EQ(welcome[0]["selected"], saved);
  bool sawBob = false;
  for (const json& c : welcome[0]["clients"])
    if (c["client"] == 2) {
      sawBob = true;
      EXPECT_EQ(c["config"], 1);
      EXPECT_EQ(c["author"], "a-bob");
    }
  EXPECT_TRUE(sawBob);
}

TEST_F(ActorTest, ANameChangeReachesEveryoneAndAttributesLaterOps) {
  auto ann = joinAs(1, {"a-ann", "Ann"});
  auto bob = joinAs(2, {"a-bob", "Bob"});
  session->postSetName(1, "Ann B.");
  session->postOp(1, 1, SetDiffuseOp{{0.3, 0.3, 0.3}});
  actors.runAll();
  ASSERT_EQ(bob->ofType("name").size(), 1u);
  EXPECT_EQ(bob->ofType("name")[0]["name"], "Ann B.");
  EXPECT_EQ(bob->ofType("op")[0]["name"], "Ann B.");
  EXPECT_EQ(store->log("doc").back().authorName, "Ann B.");
  EXPECT_EQ(store->log("doc").back().author, "a-ann");
}

// Lanes (session.h): a whole-layer op runs on the heavy pool (nice 10 in the server), the same
// actor's small ops stay in order behind it and then run on the normal pool again; another
// document's small ops never wait for it.
TEST_F(ActorTest, AHeavyOpRunsOnTheHeavyLaneInOrder) {
  ManualRunner heavy;
  Hub laned(*store, nullptr, Limits{}, kOwner, &actors, &loaders, &heavy);
  Document bigDoc = makeDefaultDocument();
  bigDoc.highlight.layerSize = 1024;
  for (Configuration& c : bigDoc.highlight.configs) {
    const Configuration sized = makeConfiguration(c.name, c.key, 1, 0.3, 1024, {1, 1, 1}, 1);
    c.color = sized.color;
    c.intensity = sized.intensity;
  }
  ASSERT_TRUE(laned.create("big", bigDoc, "big").ok());
  ASSERT_TRUE(laned.create("small", makeDefaultDocument(), "small").ok());
  std::shared_ptr<Session> big, small;
  laned.openAsync("big", [&](Result<std::shared_ptr<Session>> s) { big = s.value(); });
  laned.openAsync("small", [&](Result<std::shared_ptr<Session>> s) { small = s.value(); });
  loaders.runAll();
  ASSERT_TRUE(big && small);
  auto ann = std::make_shared<RecordingSink>();
  auto bob = std::make_shared<RecordingSink>();
  big->postJoin({1, {"a-ann", "Ann"}, Role::Edit, Grant::Edit, ann, 8, {}, std::nullopt},
                [](Result<bool>) {});
  small->postJoin({2, {"a-bob", "Bob"}, Role::Edit, Grant::Edit, bob, 8, {}, std::nullopt},
                  [](Result<bool>) {});
  actors.runAll();

  const int side = big->snapshot()->highlight.layerSize;
  SetLayerOp layer{0, LayerKind::Color, side, side,
                   std::vector<float>(static_cast<std::size_t>(side) * side * 3, 0.25f)};
  ASSERT_GE(layer.pixels.size() * sizeof(float), kHeavyPayloadBytes);
  big->postOp(1, 1, layer);
  big->postOp(1, 2, SetDiffuseOp{{0.1, 0.2, 0.3}});
  small->postOp(2, 1, SetDiffuseOp{{0.3, 0.2, 0.1}});
  // The normal pool runs the small document's op; the big one's actor waits on the heavy pool.
  EXPECT_GT(actors.runAll(), 0);
  EXPECT_EQ(small->snapshot()->version, 1u);
  EXPECT_EQ(big->snapshot()->version, 0u);
  EXPECT_EQ(heavy.pending(), 1u);
  // The heavy pool commits the layer alone, then hands the actor back for the small op.
  EXPECT_EQ(heavy.runAll(), 1);
  EXPECT_EQ(big->snapshot()->version, 1u);
  EXPECT_EQ(actors.pending(), 1u);
  actors.runAll();
  EXPECT_EQ(big->snapshot()->version, 2u);
  const std::vector<json> acks = ann->ofType("ack");
  ASSERT_EQ(acks.size(), 2u);
  EXPECT_EQ(acks[0]["seq"], 1);
  EXPECT_EQ(acks[1]["seq"], 2);
  EXPECT_EQ(heavy.pending(), 0u);
}

TEST_F(ActorTest, ConcurrentOpenersShareOneLoad) {
  ASSERT_TRUE(hub->create("other", makeDefaultDocument(), "other").ok());
  std::vector<std::shared_ptr<Session>> got;
  for (int i = 0; i < 3; ++i)
    hub->openAsync("other", [&](Result<std::shared_ptr<Session>> s) {
      ASSERT_TRUE(s.ok());
      got.push_back(s.value());
    });
  EXPECT_TRUE(got.empty());  // nothing loaded on the caller's thread
  loaders.runAll();
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0], got[1]);
  EXPECT_EQ(got[1], got[2]);
  // A document already live answers at once, on the caller's thread.
  bool atOnce = false;
  hub->openAsync("other", [&](Result<std::shared_ptr<Session>> s) { atOnce = s.ok(); });
  EXPECT_TRUE(atOnce);
  // Unknown ids answer not-found and leave nothing behind.
  bool notFound = false;
  hub->openAsync("nope", [&](Result<std::shared_ptr<Session>> s) {
    notFound = !s.ok() && s.error() == "not-found";
  });
  loaders.runAll();
  EXPECT_TRUE(notFound);
  EXPECT_EQ(hub->liveCount(), 2u);
}

TEST_F(ActorTest, IdleDocumentsLeaveMemoryAndComeBackIntact) {
  auto ann = joinAs(1, {"a-ann", "Ann"});
  session->postOp(1, 1, SetDiffuseOp{{0.25, 0.5, 0.75}});
  actors.runAll();
  const Document live = *session->snapshot();
  // With a client, or while someone holds it, it stays.
  EXPECT_EQ(hub->evictIdle(std::chrono::seconds(0)), 0);
  session->postLeave(1);
  actors.runAll();
  EXPECT_EQ(hub->evictIdle(std::chrono::hours(1)), 0);    // not idle long enough
  EXPECT_EQ(hub->evictIdle(std::chrono::seconds(0)), 0);  // the test still holds it
  std::weak_ptr<Session> weak = session;
  session.reset();
  EXPECT_EQ(hub->evictIdle(std::chrono::seconds(0)), 1);
  EXPECT_EQ(hub->liveCount(), 0u);
  EXPECT_TRUE(weak.expired());  // its memory is gone
  session = openNow("doc");
  ASSERT_TRUE(session);
  EXPECT_EQ(*session->snapshot(), live);
  // Ann's undo list came back from the log: her author id still undoes her op.
  auto again = joinAs(2, {"a-ann", "Ann"});
  session->postUndo(2, 2, false);
  actors.runAll();
  EXPECT_EQ(again->ofType("ack").size(), 1u);
}

TEST_F(ActorTest, ADeletedDocumentLeavesAtOnceAndItsClientsAreClosed) {
  auto ann = joinAs(1, {"a-ann", "Ann"});
  ASSERT_TRUE(hub->remove("doc").ok());
  actors.runAll();
  EXPECT_EQ(ann->closed, kDocumentDeletedCloseCode);
  EXPECT_EQ(hub->liveCount(), 0u);
  bool notFound = false;
  hub->openAsync("doc", [&](Result<std::shared_ptr<Session>> s) { notFound = !s.ok(); });
  loaders.runAll();
  EXPECT_TRUE(notFound);
}

}  // namespace
}  // namespace glint::server
