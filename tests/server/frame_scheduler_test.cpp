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

// The view a stream lists first is the one its artist looks at: it is drawn and sent first,
// even when the other is smaller; listing them in the other order draws nothing by itself and
// turns the order round from the next change on.
TEST_F(FrameSchedulerTest, TheViewListedFirstIsDrawnAndSentFirstAndReorderingAloneDrawsNothing) {
  protocol::ViewMessage both = modelView(64);
  both.views = {protocol::ViewKind::Model, protocol::ViewKind::Plane};
  both.planeSize = 16;  // the plane view is the smaller picture
  auto sink = watcher(1, documentAt(0, {0.2, 0.4, 0.6}), both);
  ASSERT_EQ(frames.serveDue(t0), 2);
  ASSERT_EQ(queue.requests.size(), 2u);
  EXPECT_EQ(queue.requests[0].view, renderer::ViewCode::Model) << "the 3D view, listed first";
  ASSERT_EQ(sink->frames.size(), 2u);
  EXPECT_EQ(sink->frames[0].view, 0);
  EXPECT_EQ(sink->frames[1].view, 1);
  protocol::ViewMessage planeFirst = both;
  planeFirst.views = {protocol::ViewKind::Plane, protocol::ViewKind::Model};
  frames.setView(1, planeFirst);
  EXPECT_EQ(frames.serveDue(t0), 0) << "only the order changed: nothing to draw";
  frames.onDocumentEvent("d", events::DocumentCommitted{documentAt(1, {0.9, 0.1, 0.1}), true});
  ASSERT_EQ(frames.serveDue(t0), 2);
  ASSERT_EQ(queue.requests.size(), 4u);
  EXPECT_EQ(queue.requests[2].view, renderer::ViewCode::Plane) << "the plane view, listed first";
  ASSERT_EQ(sink->frames.size(), 4u);
  EXPECT_EQ(sink->frames[2].view, 1);
  EXPECT_EQ(sink->frames[3].view, 0);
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

// ---- the quality ladder (frame_service.h) ------------------------------------------------------

std::uint16_t frameWidth(const SentFrame& f) {
  return static_cast<std::uint16_t>(f.bytes[24] | f.bytes[25] << 8);
}
/// The ladder rung of a frame: flags bits 1-2 hold divisor - 1.
int frameDivisor(const SentFrame& f) {
  return ((f.bytes[3] >> 1) & 3) + 1;
}

/// The service measures frame costs on a clock of the test's, which each draw advances by
/// `drawCost`: a slow or a fast render queue without sleeps.
class QualityLadderTest : public ::testing::Test {
 protected:
  QualityLadderTest() : frames(queue, optionsWithClock(), FrameService::Threading::Manual) {
    queue.duringDraw = [this] { measured += drawCost; };
  }
  FrameOptions optionsWithClock() {
    FrameOptions options;
    options.clock = [this] { return measured; };
    return options;
  }
  std::shared_ptr<RecordingSink> watcher(std::int64_t id, const protocol::ViewMessage& view) {
    auto sink = std::make_shared<RecordingSink>();
    frames.onDocumentEvent("d", events::ClientJoined{id, sink, doc0});
    frames.setView(id, view);
    return sink;
  }
  /// The light moves a step for client `id` (only the light: a movement); one round is served.
  void moveLight(std::int64_t id, protocol::ViewMessage& view) {
    ++step;
    view.light = Vec3(std::cos(0.05 * step), std::sin(0.05 * step), 1);
    frames.setView(id, view);
    frames.serveDue(now += std::chrono::milliseconds(16));
  }

  const std::shared_ptr<const Document> doc0 = documentAt(0, {0.2, 0.4, 0.6});
  PaintingQueue queue;
  Clock::time_point measured = Clock::now();
  Clock::duration drawCost = std::chrono::milliseconds(1);
  FrameService frames;
  Clock::time_point now = Clock::now();
  int step = 0;
};

TEST_F(QualityLadderTest, ASlowStreamStepsDownWhileTheLightMovesAndAFastOneClimbsBackSlowly) {
  protocol::ViewMessage view = modelView(120);
  auto sink = watcher(1, view);
  frames.serveDue(now);
  ASSERT_EQ(sink->frames.size(), 1u);
  EXPECT_EQ(frameWidth(sink->frames[0]), 120) << "a new view is not a movement: full size";

  drawCost = std::chrono::milliseconds(40);  // well over the 16.7 ms target at any size
  for (int i = 0; i < 4; ++i) moveLight(1, view);
  // Each frame is a sample: the ladder comes down at once, from 1 to the rung predicted to
  // fit (2), and since the fake cost does not shrink with the pixels, on to the last one (4).
  ASSERT_EQ(sink->frames.size(), 5u);
  EXPECT_EQ(frameDivisor(sink->frames[1]), 1) << "the first moving frame is at the rung held";
  EXPECT_EQ(frameDivisor(sink->frames[2]), 2);
  EXPECT_EQ(frameWidth(sink->frames[2]), 60);
  EXPECT_EQ(frameDivisor(sink->frames[3]), 4);
  EXPECT_EQ(frameWidth(sink->frames[3]), 30);
  EXPECT_EQ(frameDivisor(sink->frames[4]), 4);

  // A fast queue: the ladder climbs one rung per 8 frames, never skipping one, never down.
  drawCost = std::chrono::milliseconds(1);
  std::vector<int> divisors;
  for (int i = 0; i < 40; ++i) {
    moveLight(1, view);
    divisors.push_back(frameDivisor(sink->frames.back()));
  }
  EXPECT_EQ(divisors[0], 4);
  EXPECT_EQ(divisors[QualityLadder::kUpAfter - 1], 4) << "up slowly: not before 8 samples";
  for (std::size_t i = 1; i < divisors.size(); ++i) {
    EXPECT_LE(divisors[i], divisors[i - 1]) << "frame " << i << " went down on a fast queue";
    EXPECT_GE(divisors[i], divisors[i - 1] - 1) << "frame " << i << " skipped a rung going up";
  }
  EXPECT_EQ(divisors.back(), 1) << "back at full resolution";
  EXPECT_EQ(frameWidth(sink->frames.back()), 120);
}

TEST_F(QualityLadderTest, TheFrameAfterTheMovementRestsIsDrawnAgainAtFullSizeAndColourExact) {
  protocol::ViewMessage view = modelView(120);
  auto sink = watcher(1, view);
  frames.serveDue(now);
  drawCost = std::chrono::milliseconds(40);
  for (int i = 0; i < 3; ++i) moveLight(1, view);
  ASSERT_GT(frameDivisor(sink->frames.back()), 1);
  const int draws = queue.draws;
  const std::size_t sent = sink->frames.size();
  EXPECT_EQ(frames.serveDue(now + FrameOptions{}.restDelay / 2), 0) << "not at rest yet";
  EXPECT_EQ(frames.serveDue(now + FrameOptions{}.restDelay * 2), 1);
  ASSERT_EQ(sink->frames.size(), sent + 1);
  const SentFrame& rest = sink->frames.back();
  EXPECT_TRUE(exactFrame(rest));
  EXPECT_EQ(frameDivisor(rest), 1);
  EXPECT_EQ(frameWidth(rest), 120);
  EXPECT_EQ(firstPixel(rest), (std::array<int, 3>{51, 102, 153})) << "colour-exact";
  EXPECT_EQ(queue.draws, draws + 1) << "drawn again: the reduced picture is not re-encoded";
  EXPECT_EQ(frames.serveDue(now + FrameOptions{}.restDelay * 4), 0) << "sent once";

  // With quality "lossy" the resting frame is full size too, and lossy.
  view.quality = protocol::FrameQuality::Lossy;
  frames.setView(1, view);
  frames.serveDue(now += FrameOptions{}.restDelay * 8);
  for (int i = 0; i < 3; ++i) moveLight(1, view);
  ASSERT_GT(frameDivisor(sink->frames.back()), 1);
  EXPECT_EQ(frames.serveDue(now + FrameOptions{}.restDelay * 2), 1);
  EXPECT_FALSE(exactFrame(sink->frames.back()));
  EXPECT_EQ(frameWidth(sink->frames.back()), 120);
}

TEST_F(QualityLadderTest, WithTheLadderOffOrQualityExactAMovingStreamIsNeverReduced) {
  drawCost = std::chrono::milliseconds(40);
  protocol::ViewMessage off = modelView(120);
  off.ladder = false;
  protocol::ViewMessage exact = modelView(100);
  exact.quality = protocol::FrameQuality::Exact;
  auto a = watcher(1, off);
  auto b = watcher(2, exact);
  frames.serveDue(now);
  for (int i = 0; i < 20; ++i) {
    moveLight(1, off);
    moveLight(2, exact);
  }
  ASSERT_EQ(a->frames.size(), 21u);
  ASSERT_EQ(b->frames.size(), 21u);
  for (const SentFrame& f : a->frames) EXPECT_EQ(frameWidth(f), 120);
  for (const SentFrame& f : b->frames) EXPECT_EQ(frameWidth(f), 100);
  EXPECT_EQ(frames.stats().reduced, 0u);
}

TEST_F(QualityLadderTest, ADragsStepsAreAMovementAndOtherEditsAndViewChangesAreNot) {
  protocol::ViewMessage view = modelView(120);
  auto sink = watcher(1, view);
  frames.serveDue(now);
  drawCost = std::chrono::milliseconds(40);
  std::uint64_t version = 0;
  auto commit = [&](bool dragging) {
    frames.onDocumentEvent(
        "d", events::DocumentCommitted{documentAt(++version, {0.9, 0.1, 0.1}), true, dragging});
    frames.serveDue(now += std::chrono::milliseconds(16));
    return frameDivisor(sink->frames.back());
  };
  EXPECT_EQ(commit(false), 1);
  EXPECT_EQ(commit(false), 1) << "an edit that is no drag is drawn at full size, however slow";
  EXPECT_EQ(commit(true), 1) << "the ladder's rung: no movement measured yet";
  EXPECT_EQ(commit(true), 2) << "a drag's steps take the ladder";
  EXPECT_EQ(commit(false), 1);
  // A resize is a new view, drawn at full size, and so is a move that comes with one.
  view.width = 90;
  view.light = Vec3(0, 1, 1);
  frames.setView(1, view);
  frames.serveDue(now += std::chrono::milliseconds(16));
  EXPECT_EQ(frameDivisor(sink->frames.back()), 1);
  EXPECT_EQ(frameWidth(sink->frames.back()), 90);
  moveLight(1, view);
  EXPECT_GT(frameDivisor(sink->frames.back()), 1) << "the next move only moves";
}

// The session says which versions a drag's steps made (an op message's `drag` id): through a
// real actor, a drag's ops are drawn on the ladder and an op without a drag at full size.
TEST_F(QualityLadderTest, ASessionsDragStepsReachTheFramesAsAMovement) {
  const std::string dir = freshTestDir("ladder");
  {
    std::unique_ptr<Store> store = std::move(Store::open(dir).value());
    ManualRunner actors;
    Hub hub(*store, &frames, Limits{}, "owner-token-owner-token-owner-tok", &actors);
    ASSERT_TRUE(hub.create("d", makeDefaultDocument(), "d").ok());
    actors.runAll();
    std::shared_ptr<Session> session = hub.open("d").value();
    auto sink = std::make_shared<RecordingSink>();
    Session::JoinRequest request;
    request.clientId = 1;
    request.author = "ann";
    request.role = Role::Edit;
    request.sink = sink;
    session->postJoin(std::move(request), [](Result<bool>) {});
    actors.runAll();
    frames.setView(1, modelView(120));
    frames.serveDue(now);
    ASSERT_EQ(sink->frames.size(), 1u);
    drawCost = std::chrono::milliseconds(40);
    auto edit = [&](std::int64_t seq, std::optional<std::string> drag) {
      session->postOp(1, seq, SetDiffuseOp{{0.1 * static_cast<double>(seq), 0.2, 0.3}}, drag);
      actors.runAll();
      frames.serveDue(now += std::chrono::milliseconds(16));
      return frameDivisor(sink->frames.back());
    };
    EXPECT_EQ(edit(1, "d-test-1"), 1) << "the rung held: nothing measured yet";
    EXPECT_EQ(edit(2, "d-test-1"), 2) << "a drag's steps take the ladder";
    EXPECT_EQ(edit(3, "d-test-1"), 4);
    EXPECT_EQ(edit(4, std::nullopt), 1) << "an op that is no drag's is drawn at full size";
    session->postLeave(1);
    actors.runAll();
  }
  std::filesystem::remove_all(dir);
}

TEST_F(QualityLadderTest, StreamsShowingTheSameMovingViewShareEachReducedDraw) {
  protocol::ViewMessage view = modelView(120);
  auto a = watcher(1, view);
  auto b = watcher(2, view);
  auto follower = watcher(3, modelView(64));
  frames.onDocumentEvent("d", events::FollowChanged{3, 1});
  frames.serveDue(now);
  drawCost = std::chrono::milliseconds(40);
  for (int i = 0; i < 5; ++i) {
    const int draws = queue.draws;
    ++step;
    view.light = Vec3(std::cos(0.05 * step), std::sin(0.05 * step), 1);
    frames.setView(1, view);
    frames.setView(2, view);
    frames.serveDue(now += std::chrono::milliseconds(16));
    EXPECT_EQ(queue.draws, draws + 1) << "one draw for the three watchers";
    ASSERT_EQ(a->frames.back().bytes, b->frames.back().bytes);
    ASSERT_EQ(a->frames.back().bytes, follower->frames.back().bytes);
  }
  EXPECT_GT(frameDivisor(b->frames.back()), 1);
}

// The ladder alone: where the rung above does not fit but the rung held costs under half the
// target (the case the probe is for), it probes up and comes down again, each time waiting
// twice as long as before: it does not flap.
TEST(QualityLadder, AProbeThatFailsWaitsTwiceAsLongBeforeTheNext) {
  using std::chrono::microseconds;
  QualityLadder ladder(microseconds(16000));
  auto costAt = [](int divisor) { return microseconds(divisor == 1 ? 20000 : 6000); };
  ladder.record(1, costAt(1));
  ASSERT_EQ(ladder.divisor(), 2);
  std::vector<int> probesAt;
  for (int i = 0; i < 2000; ++i) {
    const int before = ladder.divisor();
    ladder.record(before, costAt(before));
    if (before == 2 && ladder.divisor() == 1) probesAt.push_back(i);
  }
  ASSERT_GE(probesAt.size(), 4u);
  EXPECT_EQ(probesAt[0], QualityLadder::kFirstProbeAfter - 1);
  EXPECT_EQ(probesAt[1] - probesAt[0], 1 + 2 * QualityLadder::kFirstProbeAfter);
  EXPECT_EQ(probesAt[2] - probesAt[1], 1 + 4 * QualityLadder::kFirstProbeAfter);
  for (std::size_t i = 2; i < probesAt.size(); ++i)
    EXPECT_GE(probesAt[i] - probesAt[i - 1], probesAt[i - 1] - probesAt[i - 2]);
  EXPECT_LE(probesAt.size(), 8u) << "2000 frames: a probe after 24, 48, 96, 192, then every 384";
  // Where the rung above fits by its pixels, the climb needs no probe.
  QualityLadder fits(microseconds(16000));
  fits.record(1, microseconds(40000));
  fits.record(fits.divisor(), microseconds(40000));
  ASSERT_EQ(fits.divisor(), 4);
  for (int i = 0; i < QualityLadder::kUpAfter; ++i) fits.record(4, microseconds(3000));
  EXPECT_EQ(fits.divisor(), 3);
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
