// The frame service with a real render thread (llvmpipe or a GPU) and recording sinks: the frames
// it sends are the renderer's pictures of the version they name, a held frame goes out exactly
// once its commit is announced, and a session whose commit fails never shows its op
// (docs/protocol.md: no client sees an op the server has not acknowledged). The scheduler's
// decisions without GL: frame_scheduler_test.cpp.
#include "glint/server/frame_service.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <thread>

#include "glint/core/examples.h"
#include "glint/renderer/frame_encoder.h"
#include "glint/renderer/render_thread.h"
#include "glint/server/session.h"
#include "recording_sink.h"

namespace glint::server {
namespace {

template <typename Pred>
bool waitFor(Pred pred, std::chrono::milliseconds timeout = std::chrono::seconds(20)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return pred();
}

protocol::ViewMessage smallModelView() {
  protocol::ViewMessage view;
  view.views = {protocol::ViewKind::Model};
  view.width = view.height = 48;
  view.quality = protocol::FrameQuality::Exact;  // lossless: the pixels can be compared
  return view;
}

class FrameServiceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto started = renderer::RenderThread::start();
    ASSERT_TRUE(started.ok()) << started.error();
    render_ = std::move(started.value());
    queue_ = std::make_unique<RenderThreadQueue>(*render_);
  }
  static void TearDownTestSuite() {
    queue_.reset();
    render_.reset();
  }

  // The picture the renderer draws of `doc` through `view`, as a lossless frame decodes.
  static std::vector<std::uint8_t> pixelsOf(const Document& doc,
                                            const protocol::ViewMessage& view) {
    auto frame = render_
                     ->submit([&](renderer::Renderer& r) -> Result<renderer::Frame> {
                       if (auto set = r.setDocument(doc); !set) return set.problems();
                       return r.render(renderRequestFor(view, protocol::ViewKind::Model));
                     })
                     .get();
    EXPECT_TRUE(frame.ok()) << frame.error();
    return frame.ok() ? frame->rgba8 : std::vector<std::uint8_t>{};
  }
  static std::vector<std::uint8_t> decoded(const SentFrame& f) {
    auto image =
        renderer::decodeWebp(std::span<const std::uint8_t>(f.bytes).subspan(kFrameHeaderBytes));
    EXPECT_TRUE(image.ok()) << image.error();
    return image.ok() ? image->pixels : std::vector<std::uint8_t>{};
  }

  // Attaches client 1 to document "d" (the default document) with the small model view and waits
  // for its first frame; returns that document.
  static std::shared_ptr<const Document> streaming(FrameService& frames,
                                                   const std::shared_ptr<RecordingSink>& sink) {
    auto doc = std::make_shared<const Document>(makeDefaultDocument());
    frames.onDocumentEvent("d", events::ClientJoined{1, sink, doc});
    frames.setView(1, smallModelView());
    EXPECT_TRUE(waitFor([&] { return !sink->framesOf(doc->version).empty(); }));
    return doc;
  }
  // `doc` at the next version with another diffuse colour.
  static Document nextVersion(const Document& doc, Rgb diffuse) {
    Document next = doc;
    next.version = doc.version + 1;
    next.scene.diffuse = diffuse;
    return next;
  }

  static std::unique_ptr<renderer::RenderThread> render_;
  static std::unique_ptr<RenderThreadQueue> queue_;
};
std::unique_ptr<renderer::RenderThread> FrameServiceTest::render_;
std::unique_ptr<RenderThreadQueue> FrameServiceTest::queue_;

TEST_F(FrameServiceTest, FramesOfAVersionBeingCommittedWaitForTheCommit) {
  FrameService frames(*queue_);
  auto sink = std::make_shared<RecordingSink>();
  const auto doc0 = streaming(frames, sink);
  ASSERT_FALSE(HasFailure()) << "no first frame";
  auto doc1 = std::make_shared<const Document>(nextVersion(*doc0, {0.8, 0.1, 0.1}));
  frames.onDocumentEvent("d", events::DocumentPending{doc1});
  // Drawn and encoded, but held: the commit is still running.
  ASSERT_TRUE(waitFor([&] { return frames.stats().held == 1; }));
  EXPECT_TRUE(sink->framesOf(doc1->version).empty());
  frames.onDocumentEvent("d", events::DocumentCommitted{doc1, true});
  const std::vector<SentFrame> sent = sink->framesOf(doc1->version);
  ASSERT_EQ(sent.size(), 1u) << "the held frame goes as soon as the commit is announced";
  EXPECT_EQ(decoded(sent[0]), pixelsOf(*doc1, smallModelView()));
  // Nothing was drawn twice for it.
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(sink->framesOf(doc1->version).size(), 1u);
  EXPECT_EQ(frames.stats().dropped, 0u);
}

// A session whose commit fails (a trigger in the database refuses the insert, as a full disk or
// an I/O error would): the op is rejected with "storage", the document is as before, no client
// hears of it or sees a picture of it, and the next op, which gets the same version number, is
// drawn from scratch.
TEST_F(FrameServiceTest, AFailedCommitIsNeverSeenAndItsVersionIsDrawnAgain) {
  const std::string dir = freshTestDir("frames");
  {
    std::unique_ptr<Store> store = std::move(Store::open(dir).value());
    FrameService frames(*queue_);
    Hub hub(*store, &frames, Limits{}, "owner-token-owner-token-owner-tok");
    ASSERT_TRUE(hub.create("doc", makeDefaultDocument(), "doc").ok());
    std::shared_ptr<Session> session = hub.open("doc").value();
    auto ann = std::make_shared<RecordingSink>();
    auto bob = std::make_shared<RecordingSink>();
    ASSERT_TRUE(session->join(1, "ann", Role::Edit, ann, 8).ok());
    ASSERT_TRUE(session->join(2, "bob", Role::View, bob, 8).ok());
    frames.setView(1, smallModelView());
    frames.setView(2, smallModelView());
    const std::uint64_t before = session->snapshot()->version;
    ASSERT_TRUE(waitFor([&] { return !bob->framesOf(before).empty(); }));

    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open((std::filesystem::path(dir) / "glint.db").c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db,
                           "CREATE TRIGGER refuse BEFORE INSERT ON ops "
                           "BEGIN SELECT RAISE(ABORT, 'injected failure'); END",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    OpOutcome failed = session->apply(1, "ann", 1, Role::Edit, SetDiffuseOp{{0.9, 0.0, 0.0}});
    EXPECT_FALSE(failed.ok);
    EXPECT_EQ(failed.code, "storage");
    EXPECT_EQ(session->snapshot()->version, before);
    EXPECT_EQ(session->snapshot()->scene.diffuse, makeDefaultDocument().scene.diffuse);
    // Give the frame service time to draw whatever it was handed (the trigger fails the commit
    // at once, often before the draw starts; the test below fails it after).
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    for (auto* sink : {ann.get(), bob.get()}) {
      EXPECT_TRUE(sink->framesOf(before + 1).empty()) << "a picture of the failed op was sent";
      EXPECT_TRUE(sink->ofType("op").empty());
      EXPECT_TRUE(sink->ofType("ack").empty());
    }

    ASSERT_EQ(sqlite3_exec(db, "DROP TRIGGER refuse", nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(db);
    OpOutcome ok = session->apply(1, "ann", 2, Role::Edit, SetDiffuseOp{{0.0, 0.0, 0.9}});
    ASSERT_TRUE(ok.ok) << ok.code;
    EXPECT_EQ(ok.version, before + 1);  // the failed op's number, used again
    for (auto* sink : {ann.get(), bob.get()}) {
      ASSERT_TRUE(waitFor([&] { return !sink->framesOf(before + 1).empty(); }));
      for (const SentFrame& f : sink->framesOf(before + 1))
        EXPECT_EQ(decoded(f), pixelsOf(*session->snapshot(), smallModelView()))
            << "a frame of version " << before + 1 << " shows another picture than its document";
    }
    EXPECT_EQ(store->log("doc").size(), 1u);
    session->leave(1);
    session->leave(2);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace glint::server
