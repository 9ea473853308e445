// The frame service's scheduling, without a GL context and without threads or sleeps: the
// render queue is a fake that paints each frame one solid colour (the document's diffuse), and
// the service runs in Threading::Manual, one round per serveDue at a time the test picks. What
// is checked is what the service decides: what is drawn (only what changed, only for someone who
// can take it, once for streams that show the same thing), what waits (frames of a version being
// committed), what is dropped (a failed commit's), who receives each frame (followers, as the
// document's session said), and how picks are bounded. The frames' pixels against the real
// renderer: frame_service_test.cpp.
#include "glint/server/frame_service.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <thread>
#include <vector>

#include "glint/core/examples.h"
#include "glint/renderer/frame_encoder.h"
#include "glint/server/session.h"
#include "manual_runner.h"
#include "painting_queue.h"
#include "recording_sink.h"

namespace glint::server {
namespace {

using Clock = std::chrono::steady_clock;

protocol::ViewMessage modelView(int side = 16) {
  protocol::ViewMessage view;
  view.views = {protocol::ViewKind::Model};
  view.width = view.height = side;
  view.quality = protocol::FrameQuality::Auto;  // lossy while it changes, exact at rest
  return view;
}

std::shared_ptr<const Document> documentAt(std::uint64_t version, Rgb diffuse) {
  Document doc = makeDefaultDocument();
  doc.version = version;
  doc.scene.diffuse = diffuse;
  return std::make_shared<const Document>(std::move(doc));
}

/// The first pixel of a frame message, decoded.
std::array<int, 3> firstPixel(const SentFrame& f) {
  auto image =
      renderer::decodeWebp(std::span<const std::uint8_t>(f.bytes).subspan(kFrameHeaderBytes));
  EXPECT_TRUE(image.ok()) << image.error();
  if (!image.ok()) return {-1, -1, -1};
  return {image->pixels[0], image->pixels[1], image->pixels[2]};
}

/// Lossy WebP moves a solid colour by a few levels; the colours told apart here differ by 150+.
bool nearColour(std::array<int, 3> pixel, std::array<int, 3> expected) {
  for (int i = 0; i < 3; ++i)
    if (std::abs(pixel[i] - expected[i]) > 8) return false;
  return true;
}

bool exactFrame(const SentFrame& f) {
  return f.bytes.size() > 3 && f.bytes[3] == 1;
}

class FrameSchedulerTest : public ::testing::Test {
 protected:
  FrameSchedulerTest() : frames(queue, {}, FrameService::Threading::Manual) {}

  /// Client `id` joins document "d" at `doc` and shows a view.
  std::shared_ptr<RecordingSink> watcher(std::int64_t id,
                                         const std::shared_ptr<const Document>& doc,
                                         const protocol::ViewMessage& view = modelView()) {
    auto sink = std::make_shared<RecordingSink>();
    frames.onDocumentEvent("d", events::ClientJoined{id, sink, doc});
    frames.setView(id, view);
    return sink;
  }

  PaintingQueue queue;
  FrameService frames;
  const Clock::time_point t0 = Clock::now();
};

TEST_F(FrameSchedulerTest, AFrameIsDrawnOnlyWhenSomethingVisibleChangedAndSomeoneCanTakeIt) {
  const auto doc0 = documentAt(0, {0.2, 0.4, 0.6});
  auto sink = std::make_shared<RecordingSink>();
  frames.onDocumentEvent("d", events::ClientJoined{1, sink, doc0});
  EXPECT_EQ(frames.serveDue(t0), 0) << "no view yet: nothing to draw";
  frames.setView(1, modelView());
  EXPECT_EQ(frames.serveDue(t0), 1);
  ASSERT_EQ(sink->framesOf(0).size(), 1u);
  EXPECT_EQ(frames.serveDue(t0), 0) << "nothing changed: nothing drawn";
  frames.setView(1, modelView());  // the same view again
  EXPECT_EQ(frames.serveDue(t0), 0);
  frames.onDocumentEvent("d", events::DocumentCommitted{doc0, false});  // a rename
  EXPECT_EQ(frames.serveDue(t0), 0);
  EXPECT_EQ(queue.draws, 1);

  // The sink's frame slot is taken (its socket has not sent the last one): nothing is drawn for
  // it, however often the document changes; once the slot frees, only the newest is drawn.
  sink->slotBusy = true;
  frames.onDocumentEvent("d", events::DocumentCommitted{documentAt(1, {0.9, 0.1, 0.1}), true});
  frames.onDocumentEvent("d", events::DocumentCommitted{documentAt(2, {0.1, 0.9, 0.1}), true});
  EXPECT_EQ(frames.serveDue(t0), 0);
  sink->slotBusy = false;
  frames.wake();
  EXPECT_EQ(frames.serveDue(t0), 1);
  EXPECT_TRUE(sink->framesOf(1).empty());
  ASSERT_EQ(sink->framesOf(2).size(), 1u);
  EXPECT_EQ(queue.draws, 2);
}

TEST_F(FrameSchedulerTest, AViewAtRestGetsOneColourExactFrameAfterTheRestDelay) {
  const auto doc0 = documentAt(0, {0.2, 0.4, 0.6});
  auto sink = watcher(1, doc0);
  frames.serveDue(t0);
  ASSERT_EQ(sink->frames.size(), 1u);
  EXPECT_FALSE(exactFrame(sink->frames[0]));
  EXPECT_EQ(frames.serveDue(t0 + FrameOptions{}.restDelay / 2), 0) << "not at rest yet";
  EXPECT_EQ(frames.serveDue(t0 + FrameOptions{}.restDelay * 2), 1);
  ASSERT_EQ(sink->frames.size(), 2u);
  EXPECT_TRUE(exactFrame(sink->frames[1]));
  EXPECT_EQ(firstPixel(sink->frames[1]), (std::array<int, 3>{51, 102, 153}));
  EXPECT_EQ(queue.draws, 1) << "the resting frame re-encodes the last picture; no draw";
  EXPECT_EQ(frames.serveDue(t0 + FrameOptions{}.restDelay * 4), 0) << "sent once";
}

TEST_F(FrameSchedulerTest, StreamsShowingTheSameViewShareOneDraw) {
  const auto doc0 = documentAt(0, {0.2, 0.4, 0.6});
  auto a = watcher(1, doc0);
  auto b = watcher(2, doc0);
  auto c = watcher(3, doc0, modelView(32));  // another size: its own draw
  frames.serveDue(t0);
  EXPECT_EQ(queue.draws, 2);
  EXPECT_EQ(a->framesOf(0).size(), 1u);
  EXPECT_EQ(b->framesOf(0).size(), 1u);
  EXPECT_EQ(c->framesOf(0).size(), 1u);
}

TEST_F(FrameSchedulerTest, FramesOfAVersionBeingCommittedWaitAndAFailedCommitsAreNeverSent) {
  const auto doc0 = documentAt(0, {0.2, 0.4, 0.6});
  auto sink = watcher(1, doc0);
  frames.serveDue(t0);
  ASSERT_EQ(sink->frames.size(), 1u);

  // Drawn while its commit runs, and held.
  const auto doc1 = documentAt(1, {0.9, 0.1, 0.1});
  frames.onDocumentEvent("d", events::DocumentPending{doc1});
  EXPECT_EQ(frames.serveDue(t0), 1);
  EXPECT_EQ(frames.stats().held, 1u);
  EXPECT_TRUE(sink->framesOf(1).empty());
  frames.onDocumentEvent("d", events::DocumentCommitted{doc1, true});
  ASSERT_EQ(sink->framesOf(1).size(), 1u) << "the held frame goes when the commit is announced";
  EXPECT_EQ(frames.serveDue(t0), 0) << "and is not drawn again";

  // A commit that fails: the session announces the version before it again.
  const auto failed = documentAt(2, {0.1, 0.9, 0.1});
  frames.onDocumentEvent("d", events::DocumentPending{failed});
  frames.serveDue(t0);
  frames.onDocumentEvent("d", events::DocumentCommitted{doc1, true});
  EXPECT_EQ(frames.stats().dropped, 1u);
  EXPECT_TRUE(sink->framesOf(2).empty());
  // Its version number comes back with another document: drawn afresh, not the held picture.
  const auto doc2 = documentAt(2, {0.1, 0.1, 0.9});
  frames.onDocumentEvent("d", events::DocumentCommitted{doc2, true});
  frames.serveDue(t0);
  const std::vector<SentFrame> sent = sink->framesOf(2);
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_TRUE(nearColour(firstPixel(sent[0]), {26, 26, 230})) << "not the new document's colour";
}

TEST_F(FrameSchedulerTest, AFollowerSharesItsLeadersStreamUntilEitherLeaves) {
  const auto doc0 = documentAt(0, {0.2, 0.4, 0.6});
  auto leader = watcher(1, doc0);
  auto follower = watcher(2, doc0, modelView(32));
  frames.serveDue(t0);
  EXPECT_EQ(queue.draws, 2);
  frames.onDocumentEvent("d", events::FollowChanged{2, 1});
  EXPECT_EQ(frames.serveDue(t0), 1) << "the new watcher gets the leader's picture at once";
  EXPECT_EQ(queue.draws, 3);
  frames.onDocumentEvent("d", events::DocumentCommitted{documentAt(1, {0.9, 0.1, 0.1}), true});
  EXPECT_EQ(frames.serveDue(t0), 1) << "one draw for both";
  ASSERT_EQ(follower->framesOf(1).size(), 1u);
  EXPECT_EQ(leader->framesOf(1).size(), 1u);
  // The leader leaves: the follower is back on its own view.
  frames.onDocumentEvent("d", events::ClientLeft{1});
  frames.onDocumentEvent("d", events::DocumentCommitted{documentAt(2, {0.1, 0.9, 0.1}), true});
  frames.serveDue(t0);
  EXPECT_TRUE(leader->framesOf(2).empty());
  ASSERT_EQ(follower->framesOf(2).size(), 1u);
}

// The session is the one list of clients and followers: the frame service learns them from its
// events only, so a follow the session refuses never reaches the frames, and a client that left
// the document is gone from the frames too.
TEST_F(FrameSchedulerTest, TheSessionsEventsAreTheOnlyListOfClientsAndFollowers) {
  const std::string dir = freshTestDir("scheduler");
  {
    std::unique_ptr<Store> store = std::move(Store::open(dir).value());
    ManualRunner actors;
    Hub hub(*store, &frames, Limits{}, "owner-token-owner-token-owner-tok", &actors);
    ASSERT_TRUE(hub.create("d", makeDefaultDocument(), "d").ok());
    actors.runAll();
    std::shared_ptr<Session> session = hub.open("d").value();
    auto ann = std::make_shared<RecordingSink>();
    auto bob = std::make_shared<RecordingSink>();
    auto join = [&](std::int64_t id, const char* name, const std::shared_ptr<RecordingSink>& sink) {
      Session::JoinRequest request;
      request.clientId = id;
      request.author = name;
      request.role = Role::Edit;
      request.sink = sink;
      session->postJoin(std::move(request), [](Result<bool>) {});
    };
    join(1, "ann", ann);
    frames.setView(1, modelView());
    EXPECT_EQ(frames.serveDue(t0), 0) << "ann is not in the document until the actor runs";
    actors.runAll();
    frames.setView(1, modelView());
    EXPECT_EQ(frames.serveDue(t0), 1);
    join(2, "bob", bob);
    actors.runAll();
    frames.setView(2, modelView(32));
    frames.serveDue(t0);
    const int drawsBefore = queue.draws;

    session->postFollow(2, 99);  // nobody: the session refuses it
    actors.runAll();
    ASSERT_EQ(bob->ofType("error").size(), 1u);
    session->postFollow(2, 1);
    actors.runAll();
    frames.serveDue(t0);
    session->postOp(1, 1, SetDiffuseOp{{0.9, 0.1, 0.1}});
    actors.runAll();
    frames.serveDue(t0);
    const std::uint64_t v = session->snapshot()->version;
    ASSERT_EQ(v, 1u);
    EXPECT_EQ(bob->framesOf(v).size(), 1u);
    EXPECT_EQ(ann->framesOf(v).size(), 1u);
    EXPECT_EQ(queue.draws, drawsBefore + 2) << "bob's new leader's picture, then one per change";

    session->postLeave(1);
    actors.runAll();
    frames.setView(1, modelView(8));  // a stale view message of a client that left
    session->postOp(2, 1, SetDiffuseOp{{0.1, 0.9, 0.1}});
    actors.runAll();
    frames.serveDue(t0);
    const std::uint64_t w = session->snapshot()->version;
    ASSERT_EQ(w, 2u);
    EXPECT_TRUE(ann->framesOf(w).empty());
    EXPECT_EQ(bob->framesOf(w).size(), 1u) << "bob is back on his own view";
    session->postLeave(2);
    actors.runAll();
  }
  std::filesystem::remove_all(dir);
}

TEST_F(FrameSchedulerTest, ABurstOfPicksQueuesOnePerClientAndTheNewestIsAnswered) {
  const auto doc0 = documentAt(0, {0.2, 0.4, 0.6});
  auto sink = watcher(1, doc0);
  std::vector<protocol::PickResultMessage> answers(50);
  std::vector<bool> answered(50, false);
  for (int i = 0; i < 50; ++i)
    frames.pick(1, i % 16, 0, [&, i](protocol::PickResultMessage result) {
      answers[i] = std::move(result);
      answered[i] = true;
    });
  for (int i = 0; i < 49; ++i) {
    ASSERT_TRUE(answered[i]) << "a replaced pick is answered at once";
    EXPECT_FALSE(answers[i].hit);
    EXPECT_EQ(answers[i].reason, "a newer pick of this client replaced it");
  }
  EXPECT_FALSE(answered[49]);
  EXPECT_EQ(queue.runPicks(), 1) << "one pick waited on the render thread";
  ASSERT_TRUE(answered[49]);
  ASSERT_TRUE(answers[49].hit);
  EXPECT_EQ(answers[49].hit->intensity, 49 % 16) << "the newest pick's pixel";

  // Once taken by the render thread, a new pick queues anew (one waiting, one running at most).
  frames.pick(1, 3, 0, [](protocol::PickResultMessage) {});
  EXPECT_EQ(queue.picks.size(), 1u);
  protocol::PickResultMessage unknown;
  frames.pick(7, 0, 0, [&](protocol::PickResultMessage r) { unknown = std::move(r); });
  EXPECT_EQ(unknown.reason, "send a view message first");
  EXPECT_EQ(queue.picks.size(), 1u);
}

TEST_F(FrameSchedulerTest, AForgottenDocumentDropsItsHeldFrames) {
  const auto doc0 = documentAt(0, {0.2, 0.4, 0.6});
  auto sink = watcher(1, doc0);
  frames.serveDue(t0);
  frames.onDocumentEvent("d", events::DocumentPending{documentAt(1, {0.9, 0.1, 0.1})});
  frames.serveDue(t0);
  EXPECT_EQ(frames.stats().held, 1u);
  frames.onDocumentEvent("d", events::ClientLeft{1});
  frames.onDocumentEvent("d", events::DocumentForgotten{});
  frames.onDocumentEvent("d", events::DocumentCommitted{documentAt(1, {0.9, 0.1, 0.1}), true});
  EXPECT_TRUE(sink->framesOf(1).empty()) << "the held frame went with the document";
}

}  // namespace
}  // namespace glint::server

namespace glint::server {
namespace {

// Frames first (task_runner.h): the service holds the gate while it draws and encodes a round,
// and only then; background work that yields meanwhile waits for the round to end.
TEST(ForegroundGateTest, FramesHoldTheGateWhileTheyAreDrawn) {
  ForegroundGate gate;
  PaintingQueue queue;
  FrameService frames(queue, {}, FrameService::Threading::Manual, &gate);
  int busyDraws = 0;
  queue.duringDraw = [&] { busyDraws += gate.busy() ? 1 : 0; };
  auto sink = std::make_shared<RecordingSink>();
  frames.onDocumentEvent("d", events::ClientJoined{1, sink, documentAt(0, {0.2, 0.4, 0.6})});
  frames.setView(1, modelView());
  EXPECT_FALSE(gate.busy());
  EXPECT_EQ(frames.serveDue(Clock::now()), 1);
  EXPECT_EQ(busyDraws, 1);
  EXPECT_FALSE(gate.busy()) << "the round is over";
}

TEST(ForegroundGateTest, YieldWaitsForTheForegroundButNotForever) {
  ForegroundGate gate;
  const auto t0 = Clock::now();
  gate.yield();
  EXPECT_LT(Clock::now() - t0, std::chrono::milliseconds(40)) << "nothing in the foreground";
  std::atomic<bool> yielded{false};
  std::optional<ForegroundGate::Scope> frame;
  frame.emplace(&gate);
  std::thread background([&] {
    gate.yield(std::chrono::milliseconds(60000));
    yielded = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_FALSE(yielded) << "it went on while a frame was being drawn";
  frame.reset();
  background.join();
  EXPECT_TRUE(yielded);
  // A foreground that never ends delays background work by `most` only.
  ForegroundGate::Scope forever(&gate);
  const auto t1 = Clock::now();
  gate.yield(std::chrono::milliseconds(30));
  EXPECT_GE(Clock::now() - t1, std::chrono::milliseconds(30));
}

}  // namespace
}  // namespace glint::server
