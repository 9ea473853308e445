// Sessions without sockets: a fake sink records what clients would receive.
#include "glint/server/session.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <mutex>

#include <nlohmann/json.hpp>

#include "glint/core/examples.h"
#include "glint/protocol/codec.h"
#include "recording_sink.h"

namespace glint::server {
namespace {

using nlohmann::json;

using FakeSink = RecordingSink;

class SessionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = freshTestDir("session");
    store = std::move(Store::open(dir).value());
    hub = std::make_unique<Hub>(*store, nullptr, Limits{}, "owner-token-owner-token-owner-tok");
    Result<DocumentRecord> made = hub->create("doc", makeDefaultDocument(), "doc");
    ASSERT_TRUE(made.ok()) << made.error();
    session = hub->open("doc").value();
  }

  std::string dir;
  std::unique_ptr<Store> store;
  std::unique_ptr<Hub> hub;
  std::shared_ptr<Session> session;
};

TEST_F(SessionTest, TokensGiveRoles) {
  const DocumentRecord r = session->record();
  EXPECT_EQ(session->roleFor(r.editToken, hub->ownerToken()), Role::Edit);
  EXPECT_EQ(session->roleFor(r.viewToken, hub->ownerToken()), Role::View);
  EXPECT_EQ(session->roleFor(hub->ownerToken(), hub->ownerToken()), Role::Edit);
  EXPECT_EQ(session->roleFor("guess", hub->ownerToken()), Role::None);
  EXPECT_EQ(session->roleFor("", hub->ownerToken()), Role::None);
}

TEST_F(SessionTest, OpsAreAckedWithConsecutiveVersionsAndBroadcastToTheOthers) {
  auto ann = std::make_shared<FakeSink>();
  auto bob = std::make_shared<FakeSink>();
  ASSERT_TRUE(session->join(1, "ann", Role::Edit, ann, 8).ok());
  ASSERT_TRUE(session->join(2, "bob", Role::View, bob, 8).ok());
  for (int i = 0; i < 5; ++i) {
    OpOutcome out = session->apply(1, "ann", i, Role::Edit, SetDiffuseOp{{0.1 * i, 0, 0}});
    ASSERT_TRUE(out.ok);
    EXPECT_EQ(out.version, static_cast<std::uint64_t>(i + 1));
  }
  const std::vector<json> seen = bob->ofType("op");
  ASSERT_EQ(seen.size(), 5u);
  for (std::size_t i = 0; i < seen.size(); ++i) EXPECT_EQ(seen[i]["version"], i + 1);
  EXPECT_TRUE(ann->ofType("op").empty());  // the sender gets an ack instead
  // The viewer cannot edit; nothing changes.
  OpOutcome refused = session->apply(2, "bob", 0, Role::View, SetDiffuseOp{{1, 1, 1}});
  EXPECT_FALSE(refused.ok);
  EXPECT_EQ(refused.code, "read-only");
  EXPECT_EQ(session->snapshot()->version, 5u);
  // Every committed op is in the store's log, in order.
  EXPECT_EQ(store->log("doc").size(), 5u);
}

TEST_F(SessionTest, UndoTakesBackOnlyTheSendersOpWhenOthersEditedElsewhere) {
  const Document before = *session->snapshot();
  ASSERT_TRUE(session->apply(1, "ann", 1, Role::Edit, brushAt(0.1, 0.1)).ok);
  const Document afterAnn = *session->snapshot();
  ASSERT_TRUE(session->apply(2, "bob", 1, Role::Edit, brushAt(0.9, 0.9)).ok);
  OpOutcome undone = session->undo(1, "ann", 2, Role::Edit, false);
  ASSERT_TRUE(undone.ok) << (undone.problems.empty() ? "" : undone.problems[0].message);
  const Document now = *session->snapshot();
  // Ann's texels are back to the original; Bob's stroke stays.
  const auto& layer = now.highlight.configs[0].color;
  EXPECT_EQ(layer.at(12, 12), before.highlight.configs[0].color.at(12, 12));
  EXPECT_NE(layer.at(115, 115), before.highlight.configs[0].color.at(115, 115));
  EXPECT_NE(afterAnn.highlight.configs[0].color.at(12, 12),
            before.highlight.configs[0].color.at(12, 12));
  // Redo brings Ann's stroke back.
  ASSERT_TRUE(session->undo(1, "ann", 3, Role::Edit, true).ok);
  EXPECT_EQ(session->snapshot()->highlight.configs[0].color.at(12, 12),
            afterAnn.highlight.configs[0].color.at(12, 12));
}

TEST_F(SessionTest, UndoIsRefusedWhenSomeoneElseOverwroteTheSameRegion) {
  ASSERT_TRUE(session->apply(1, "ann", 1, Role::Edit, brushAt(0.5, 0.5)).ok);
  ASSERT_TRUE(session->apply(2, "bob", 1, Role::Edit, brushAt(0.51, 0.5)).ok);
  const Document before = *session->snapshot();
  OpOutcome out = session->undo(1, "ann", 2, Role::Edit, false);
  EXPECT_FALSE(out.ok);
  EXPECT_EQ(out.code, "conflict");
  EXPECT_EQ(*session->snapshot(), before);
  // Bob's own undo is fine: nobody touched his region after him.
  OpOutcome bobUndo = session->undo(2, "bob", 2, Role::Edit, false);
  EXPECT_TRUE(bobUndo.ok) << bobUndo.code << ": "
                          << (bobUndo.problems.empty() ? "" : bobUndo.problems[0].toString());
  EXPECT_EQ(session->undo(2, "bob", 3, Role::Edit, false).code, "nothing-to-undo");
}

TEST_F(SessionTest, ABatchIsAllOrNothing) {
  const Document before = *session->snapshot();
  Session::BatchOutcome out =
      session->applyBatch("rest", {SetDiffuseOp{{0.5, 0.5, 0.5}}, RemoveConfigurationOp{7}});
  EXPECT_FALSE(out.ok);
  EXPECT_EQ(out.code, "invalid-op");
  ASSERT_FALSE(out.problems.empty());
  EXPECT_EQ(out.problems[0].pointer.rfind("/ops/1", 0), 0u) << out.problems[0].pointer;
  EXPECT_EQ(*session->snapshot(), before);
  EXPECT_TRUE(store->log("doc").empty());
  Session::BatchOutcome ok =
      session->applyBatch("rest", {SetDiffuseOp{{0.5, 0.5, 0.5}}, ScaleCurveOp{0, 0.8}});
  ASSERT_TRUE(ok.ok);
  EXPECT_EQ(ok.versions, (std::vector<std::uint64_t>{1, 2}));
}

// REST's If-Match: a write whose precondition names another version is refused on the actor,
// applying nothing; one that names the current version applies.
TEST_F(SessionTest, AStaleVersionPreconditionRefusesTheWholeWrite) {
  ASSERT_TRUE(session->applyBatch("rest", {SetDiffuseOp{{0.5, 0.5, 0.5}}}).ok);  // version 1
  const Document before = *session->snapshot();
  Session::BatchOutcome stale =
      session->applyBatch("rest", {ScaleCurveOp{0, 0.8}}, VersionPrecondition{{{0}}});
  EXPECT_FALSE(stale.ok);
  EXPECT_EQ(stale.code, kPreconditionFailed);
  ASSERT_FALSE(stale.problems.empty());
  EXPECT_NE(stale.problems[0].message.find("version 1"), std::string::npos);
  EXPECT_EQ(*session->snapshot(), before);
  EXPECT_EQ(session->replace(makeDefaultDocument(), "rest", VersionPrecondition{{{0, 7}}}).code,
            kPreconditionFailed);
  EXPECT_EQ(session->rename("other", VersionPrecondition{{{2}}}).code, kPreconditionFailed);
  EXPECT_EQ(session->record().name, "doc");
  EXPECT_EQ(*session->snapshot(), before);
  Session::BatchOutcome fresh =
      session->applyBatch("rest", {ScaleCurveOp{0, 0.8}}, VersionPrecondition{{{0, 1}}});
  ASSERT_TRUE(fresh.ok);
  EXPECT_EQ(fresh.versions, (std::vector<std::uint64_t>{2}));
}

// DELETE's If-Match is checked on the actor: a stale one deletes nothing; one that holds takes
// the session out of service first, so no write lands between the check and the removal.
TEST_F(SessionTest, ADeletesPreconditionIsCheckedWhereNoWriteCanComeBetween) {
  ASSERT_TRUE(session->applyBatch("rest", {SetDiffuseOp{{0.5, 0.5, 0.5}}}).ok);  // version 1
  OpOutcome refused;
  Result<bool> stale = hub->remove("doc", VersionPrecondition{{{0}}}, &refused);
  ASSERT_TRUE(stale.ok());
  EXPECT_FALSE(stale.value());
  EXPECT_EQ(refused.code, kPreconditionFailed);
  ASSERT_TRUE(store->findDocument("doc"));
  ASSERT_TRUE(session->applyBatch("rest", {ScaleCurveOp{0, 0.8}}).ok);  // still in service: 2

  // Retired: every later write is refused, and the document stays at the version checked.
  ASSERT_TRUE(session->retireForDeletion(VersionPrecondition{{{2}}}).ok);
  Session::BatchOutcome late = session->applyBatch("rest", {ScaleCurveOp{0, 0.8}});
  EXPECT_FALSE(late.ok);
  EXPECT_EQ(late.code, kMoved);
  EXPECT_EQ(session->snapshot()->version, 2u);
  EXPECT_EQ(store->log("doc").size(), 2u);

  // A holding precondition deletes.
  OpOutcome none;
  Result<bool> removed = hub->remove("doc", VersionPrecondition{{{2}}}, &none);
  ASSERT_TRUE(removed.ok());
  EXPECT_TRUE(none.code.empty());
  EXPECT_FALSE(store->findDocument("doc"));
}

// A render job's end is told to the clients that joined with the token that submitted it, and
// to nobody else (a job's id is that token's).
TEST_F(SessionTest, AJobsEndReachesOnlyTheClientsOfItsToken) {
  auto viewer = std::make_shared<FakeSink>();
  auto editor = std::make_shared<FakeSink>();
  auto unknown = std::make_shared<FakeSink>();
  ASSERT_TRUE(session->join(1, "vi", Role::View, viewer, 8, Grant::View).ok());
  ASSERT_TRUE(session->join(2, "ed", Role::Edit, editor, 8, Grant::Edit).ok());
  ASSERT_TRUE(session->join(3, "un", Role::View, unknown, 8).ok());
  const DocumentRecord r = session->record();
  ASSERT_EQ(session->grantFor(r.viewToken, hub->ownerToken()), Grant::View);
  session->postJobFinished(session->grantFor(r.viewToken, hub->ownerToken()),
                           {"job-1", "done", 200});
  session->postJobFinished(Grant::None, {"job-2", "failed", 404});
  ASSERT_EQ(viewer->ofType("job-finished").size(), 1u);
  EXPECT_EQ(viewer->ofType("job-finished")[0]["id"], "job-1");
  EXPECT_EQ(viewer->ofType("job-finished")[0]["status"], "done");
  EXPECT_EQ(viewer->ofType("job-finished")[0]["http_status"], 200);
  EXPECT_TRUE(editor->ofType("job-finished").empty());
  EXPECT_TRUE(unknown->ofType("job-finished").empty());
  EXPECT_EQ(hub->liveSession("doc"), session);
  EXPECT_EQ(hub->liveSession("nobody"), nullptr);
}

// The list's name and the document's own name are one: a rename changes both (and survives a
// reload), a replacement's name renames the record.
TEST_F(SessionTest, TheListsNameAndTheDocumentsNameNeverDiffer) {
  auto ann = std::make_shared<FakeSink>();
  ASSERT_TRUE(session->join(1, "ann", Role::Edit, ann, 8).ok());
  ASSERT_TRUE(session->rename("renamed").ok);
  EXPECT_EQ(session->record().name, "renamed");
  EXPECT_EQ(session->snapshot()->name, "renamed");
  EXPECT_EQ(session->snapshot()->version, 0u);  // no new version
  ASSERT_EQ(ann->ofType("renamed").size(), 1u);
  EXPECT_EQ(ann->ofType("renamed")[0]["name"], "renamed");
  {
    Hub again(*store, nullptr, Limits{}, hub->ownerToken());
    EXPECT_EQ(again.open("doc").value()->snapshot()->name, "renamed");
  }
  Document replacement = makeDefaultDocument();
  replacement.name = "from the body";
  ASSERT_TRUE(session->replace(replacement, "rest").ok);
  EXPECT_EQ(session->record().name, "from the body");
  EXPECT_EQ(store->findDocument("doc")->name, "from the body");
}

// An effect sets plain data exactly as the document holds it: keys are stored normalised, so the
// effects of set-key-direction and of add-configuration with a source carry the stored key.
TEST_F(SessionTest, EffectsCarryKeysAsStored) {
  OpOutcome turned = session->apply(1, "ann", 1, Role::Edit, SetKeyDirectionOp{0, {0, 3, 4}});
  ASSERT_TRUE(turned.ok);
  const auto* key = std::get_if<SetKeyDirectionOp>(&*turned.effect);
  ASSERT_NE(key, nullptr);
  EXPECT_EQ(key->key, session->snapshot()->highlight.configs[0].key);
  EXPECT_DOUBLE_EQ(key->key.y, 0.6);
  AddConfigurationOp add;
  add.source = session->snapshot()->highlight.configs[0];
  add.source->key = {2, 0, 2};
  OpOutcome added = session->apply(1, "ann", 2, Role::Edit, add);
  ASSERT_TRUE(added.ok) << (added.problems.empty() ? "" : added.problems[0].toString());
  const auto* made = std::get_if<AddConfigurationOp>(&*added.effect);
  ASSERT_NE(made, nullptr);
  ASSERT_TRUE(made->source);
  const auto& configs = session->snapshot()->highlight.configs;
  EXPECT_EQ(made->index, static_cast<int>(configs.size()) - 1);
  EXPECT_EQ(made->source->key, configs.back().key);
  EXPECT_DOUBLE_EQ(made->source->key.x, std::sqrt(0.5));
}

TEST_F(SessionTest, ReloadingFromTheStoreRestoresTheDocumentAndTheUndoLists) {
  SketchFitOp sketch;
  for (int i = 0; i < 40; ++i) {
    const double a = 2 * kPi * i / 40;
    sketch.points.push_back({0.3 * std::cos(a), 0.2 * std::sin(a)});
  }
  ASSERT_TRUE(session->apply(1, "ann", 1, Role::Edit, sketch).ok);
  ASSERT_TRUE(session->apply(1, "ann", 2, Role::Edit, brushAt(0.3, 0.3)).ok);
  ASSERT_TRUE(session->apply(2, "bob", 1, Role::Edit, SetDiffuseOp{{0.2, 0.3, 0.4}}).ok);
  ASSERT_TRUE(session->undo(2, "bob", 2, Role::Edit, false).ok);
  const Document live = *session->snapshot();
  // A second hub on the same store: as after a restart.
  Hub again(*store, nullptr, Limits{}, hub->ownerToken());
  std::shared_ptr<Session> restored = again.open("doc").value();
  EXPECT_EQ(*restored->snapshot(), live);
  // Ann's last op (the brush) is still hers to undo; Bob's undo can be redone.
  EXPECT_TRUE(restored->undo(1, "ann", 3, Role::Edit, false).ok);
  EXPECT_TRUE(restored->undo(2, "bob", 3, Role::Edit, true).ok);
  EXPECT_EQ(restored->snapshot()->scene.diffuse, Rgb(0.2, 0.3, 0.4));
  // History: the document at version 1 is the one after the sketch alone.
  Result<Document> atOne = again.documentAt("doc", 1);
  ASSERT_TRUE(atOne.ok()) << atOne.error();
  EXPECT_EQ(atOne->highlight.configs[0].points, live.highlight.configs[0].points);
  EXPECT_EQ(atOne->version, 1u);
  EXPECT_FALSE(again.documentAt("doc", 99).ok());
}

// Drags (issue 13): the ops a pointer drag streams, one undo step.
EditControlPointOp pointAt(int index, double radius, double tangent = 0) {
  return EditControlPointOp{0, index, radius, tangent, tangent};
}

TEST_F(SessionTest, ADragsOpsAreOneUndoStepAndOneRedoStep) {
  ASSERT_TRUE(session->apply(1, "ann", 1, Role::Edit, pointAt(2, 0.35)).ok);  // before the drag
  const Document before = *session->snapshot();
  for (int i = 0; i < 6; ++i)
    ASSERT_TRUE(session
                    ->apply(1, "ann", 2 + i, Role::Edit, pointAt(2, 0.4 + 0.05 * i, 0.1 * i),
                            std::string("d-1"))
                    .ok);
  const Document after = *session->snapshot();
  EXPECT_EQ(after.version, before.version + 6);  // every step is a version of its own
  OpOutcome undone = session->undo(1, "ann", 10, Role::Edit, false);
  ASSERT_TRUE(undone.ok) << undone.code;
  EXPECT_EQ(session->snapshot()->highlight.configs[0].points, before.highlight.configs[0].points);
  // The edit before the drag is the next undo step; redo brings the whole drag back.
  ASSERT_TRUE(session->undo(1, "ann", 11, Role::Edit, true).ok);
  EXPECT_EQ(session->snapshot()->highlight.configs[0].points, after.highlight.configs[0].points);
  ASSERT_TRUE(session->undo(1, "ann", 12, Role::Edit, false).ok);
  ASSERT_TRUE(session->undo(1, "ann", 13, Role::Edit, false).ok);
  EXPECT_EQ(session->snapshot()->highlight.configs[0].points[2].radius,
            makeDefaultDocument().highlight.configs[0].points[2].radius);
  EXPECT_EQ(session->undo(1, "ann", 14, Role::Edit, false).code, "nothing-to-undo");
}

TEST_F(SessionTest, ADragIsOneStepOnlyWhileItsFirstInversePutsEverythingBack) {
  const Document start = *session->snapshot();
  // Two drags one after the other (two ids) are two steps; a drag that moves to another point
  // under the same id starts a step of its own, and so does a plain op between.
  ASSERT_TRUE(session->apply(1, "ann", 1, Role::Edit, pointAt(1, 0.5), std::string("a")).ok);
  ASSERT_TRUE(session->apply(1, "ann", 2, Role::Edit, pointAt(1, 0.6), std::string("a")).ok);
  const Document afterA = *session->snapshot();
  ASSERT_TRUE(session->apply(1, "ann", 3, Role::Edit, pointAt(1, 0.7), std::string("b")).ok);
  const Document afterB = *session->snapshot();
  ASSERT_TRUE(session->apply(1, "ann", 4, Role::Edit, pointAt(3, 0.7), std::string("b")).ok);
  // Scale-curve's inverse sets every curve: a scale drag folds into one step.
  ASSERT_TRUE(session->apply(1, "ann", 5, Role::Edit, ScaleCurveOp{0, 1.1}, std::string("s")).ok);
  const Document beforeScale = *session->snapshot();
  const Document beforeScaleCopy = beforeScale;
  ASSERT_TRUE(session->apply(1, "ann", 6, Role::Edit, ScaleCurveOp{0, 1.1}, std::string("s")).ok);
  ASSERT_TRUE(session->apply(1, "ann", 7, Role::Edit, ScaleCurveOp{0, 0.8}, std::string("s")).ok);
  ASSERT_TRUE(session->undo(1, "ann", 8, Role::Edit, false).ok);  // the scale drag
  ASSERT_TRUE(session->undo(1, "ann", 9, Role::Edit, false).ok);  // point 3 (drag b, again)
  EXPECT_NE(session->snapshot()->highlight.configs[0].points,
            beforeScaleCopy.highlight.configs[0].points);
  EXPECT_EQ(session->snapshot()->highlight.configs[0].points, afterB.highlight.configs[0].points);
  ASSERT_TRUE(session->undo(1, "ann", 10, Role::Edit, false).ok);  // drag b on point 1
  EXPECT_EQ(session->snapshot()->highlight.configs[0].points, afterA.highlight.configs[0].points);
  ASSERT_TRUE(session->undo(1, "ann", 11, Role::Edit, false).ok);  // drag a
  EXPECT_EQ(session->snapshot()->highlight.configs[0].points, start.highlight.configs[0].points);
  EXPECT_EQ(session->undo(1, "ann", 12, Role::Edit, false).code, "nothing-to-undo");
}

TEST_F(SessionTest, SomeoneElsesEditInTheMiddleOfADragSplitsItAndAnUndoHandsThePartBack) {
  const Document start = *session->snapshot();
  ASSERT_TRUE(session->apply(1, "ann", 1, Role::Edit, pointAt(1, 0.5), std::string("d")).ok);
  ASSERT_TRUE(session->apply(1, "ann", 2, Role::Edit, pointAt(1, 0.55), std::string("d")).ok);
  // Bob paints (another part): the drag goes on as one step.
  ASSERT_TRUE(session->apply(2, "bob", 1, Role::Edit, brushAt(0.5, 0.5)).ok);
  ASSERT_TRUE(session->apply(1, "ann", 3, Role::Edit, pointAt(1, 0.6), std::string("d")).ok);
  // Bob edits the curves: Ann's next step cannot fold into the steps before his edit.
  ASSERT_TRUE(session->apply(2, "bob", 2, Role::Edit, pointAt(5, 0.3)).ok);
  const Document afterBob = *session->snapshot();
  ASSERT_TRUE(session->apply(1, "ann", 4, Role::Edit, pointAt(1, 0.7), std::string("d")).ok);
  ASSERT_TRUE(session->apply(1, "ann", 5, Role::Edit, pointAt(1, 0.75), std::string("d")).ok);
  // Ann's first undo takes back the steps after Bob's edit only.
  ASSERT_TRUE(session->undo(1, "ann", 6, Role::Edit, false).ok);
  EXPECT_EQ(session->snapshot()->highlight.configs[0].points, afterBob.highlight.configs[0].points);
  // Her next meets Bob's change of the curves: refused, nothing changes.
  const Document now = *session->snapshot();
  OpOutcome refused = session->undo(1, "ann", 7, Role::Edit, false);
  EXPECT_EQ(refused.code, "conflict");
  EXPECT_EQ(*session->snapshot(), now);
  // Bob undoes his edit; his part is then Ann's again, and her drag (all three steps) undoes.
  ASSERT_TRUE(session->undo(2, "bob", 3, Role::Edit, false).ok);
  OpOutcome again = session->undo(1, "ann", 8, Role::Edit, false);
  ASSERT_TRUE(again.ok) << again.code;
  EXPECT_EQ(session->snapshot()->highlight.configs[0].points, start.highlight.configs[0].points);
  // Bob's brush is his to undo still.
  EXPECT_TRUE(session->undo(2, "bob", 4, Role::Edit, false).ok);
}

TEST_F(SessionTest, AnUndoneDragHandsItsPartBackToWhomItOverwrote) {
  ASSERT_TRUE(session->apply(2, "bob", 1, Role::Edit, pointAt(1, 0.3)).ok);
  const Document afterBob = *session->snapshot();
  for (int i = 0; i < 4; ++i)
    ASSERT_TRUE(
        session->apply(1, "ann", 1 + i, Role::Edit, pointAt(1, 0.4 + 0.1 * i), std::string("d"))
            .ok);
  EXPECT_EQ(session->undo(2, "bob", 2, Role::Edit, false).code, "conflict");
  ASSERT_TRUE(session->undo(1, "ann", 5, Role::Edit, false).ok);
  EXPECT_EQ(session->snapshot()->highlight.configs[0].points, afterBob.highlight.configs[0].points);
  // Every step of Ann's drag is gone from what Bob's undo meets.
  OpOutcome bob = session->undo(2, "bob", 3, Role::Edit, false);
  EXPECT_TRUE(bob.ok) << bob.code << ": " << (bob.problems.empty() ? "" : bob.problems[0].message);
}

GradientOp gradientTo(double endY) {
  GradientOp op;
  op.start = {0.1, 0.1};
  op.end = {0.9, endY};
  op.stops = {{0, {1, 0, 0}}, {1, {0, 0, 1}}};
  return op;
}

TEST_F(SessionTest, AGradientHandlesDragIsOneUndoStep) {
  ASSERT_TRUE(session->apply(1, "ann", 1, Role::Edit, gradientTo(0.9)).ok);  // placed
  const Document placed = *session->snapshot();
  for (int i = 0; i < 5; ++i)
    ASSERT_TRUE(
        session->apply(1, "ann", 2 + i, Role::Edit, gradientTo(0.8 - 0.1 * i), std::string("g"))
            .ok);
  EXPECT_NE(session->snapshot()->highlight.configs[0].color, placed.highlight.configs[0].color);
  ASSERT_TRUE(session->undo(1, "ann", 7, Role::Edit, false).ok);
  EXPECT_EQ(session->snapshot()->highlight.configs[0].color, placed.highlight.configs[0].color);
  ASSERT_TRUE(session->undo(1, "ann", 8, Role::Edit, false).ok);  // the placing
  EXPECT_EQ(session->snapshot()->highlight.configs[0].color,
            makeDefaultDocument().highlight.configs[0].color);
  // A brush stroke of the same drag on another layer is not put back by the gradient's
  // inverse: a step of its own.
  ASSERT_TRUE(session->apply(1, "ann", 9, Role::Edit, gradientTo(0.5), std::string("h")).ok);
  BrushStrokeOp other = brushAt(0.5, 0.5);
  other.layer = LayerKind::Intensity;
  ASSERT_TRUE(session->apply(1, "ann", 10, Role::Edit, other, std::string("h")).ok);
  ASSERT_TRUE(session->undo(1, "ann", 11, Role::Edit, false).ok);
  EXPECT_NE(session->snapshot()->highlight.configs[0].color,
            makeDefaultDocument().highlight.configs[0].color);
  EXPECT_EQ(session->snapshot()->highlight.configs[0].intensity,
            makeDefaultDocument().highlight.configs[0].intensity);
}

// A translucent gradient's handle dragged: each step is drawn over the layer as it was before
// the drag (the drag moves one gradient), so the layer after N steps is the last step's
// gradient over that layer, not N gradients piled up, also after someone else's edit of another
// layer; one undo puts the layer back.
TEST_F(SessionTest, ATranslucentGradientsDragMovesOneGradientInsteadOfPilingThemUp) {
  ASSERT_TRUE(session->apply(1, "ann", 1, Role::Edit, brushAt(0.3, 0.4)).ok);  // something under it
  const Document under = *session->snapshot();
  auto translucent = [](double endY) {
    GradientOp op = gradientTo(endY);
    op.opacity = 0.4;
    return op;
  };
  auto alone = [&](const Document& base, const GradientOp& op) {
    Document d = base;
    EXPECT_TRUE(applyOp(d, op));
    return d.highlight.configs[0].color;
  };
  std::int64_t seq = 2;
  for (int i = 0; i < 4; ++i)
    ASSERT_TRUE(
        session->apply(1, "ann", seq++, Role::Edit, translucent(0.9 - 0.1 * i), std::string("t"))
            .ok);
  EXPECT_EQ(session->snapshot()->highlight.configs[0].color, alone(under, translucent(0.6)));
  // Bob paints the intensity layer meanwhile: the drag goes on over Ann's layer as before.
  BrushStrokeOp bobs = brushAt(0.7, 0.7);
  bobs.layer = LayerKind::Intensity;
  ASSERT_TRUE(session->apply(2, "bob", 1, Role::Edit, bobs).ok);
  ASSERT_TRUE(session->apply(1, "ann", seq++, Role::Edit, translucent(0.4), std::string("t")).ok);
  EXPECT_EQ(session->snapshot()->highlight.configs[0].color, alone(under, translucent(0.4)));
  // One undo puts back the layer as it was before the drag, also after a reload.
  Hub again(*store, nullptr, Limits{}, hub->ownerToken());
  std::shared_ptr<Session> restored = again.open("doc").value();
  ASSERT_TRUE(restored->undo(1, "ann", seq++, Role::Edit, false).ok);
  EXPECT_EQ(restored->snapshot()->highlight.configs[0].color, under.highlight.configs[0].color);
  // A gradient placed outside a drag blends over what is there, as always.
  ASSERT_TRUE(restored->apply(1, "ann", seq++, Role::Edit, translucent(0.5)).ok);
  const Document once = *restored->snapshot();
  ASSERT_TRUE(restored->apply(1, "ann", seq++, Role::Edit, translucent(0.5)).ok);
  EXPECT_EQ(restored->snapshot()->highlight.configs[0].color, alone(once, translucent(0.5)));
}

// A client mirrors the document by applying each ack's effect (the studio does): through a
// gradient drag, whose later steps are drawn over the layer as it was before the drag, the
// mirror must stay the document, also when a step changes fewer tiles than the step before (an
// opacity of 0 leaves the layer as it was before the drag: every tile the drag had changed
// goes back, though the step itself changes none).
TEST_F(SessionTest, AGradientDragsEffectsKeepAMirrorEqualToTheDocument) {
  ASSERT_TRUE(session->apply(1, "ann", 1, Role::Edit, brushAt(0.3, 0.4)).ok);
  Document mirror = *session->snapshot();
  const Document under = mirror;
  std::int64_t seq = 2;
  for (double opacity : {1.0, 0.4, 0.0, 0.7, 0.0}) {
    SCOPED_TRACE(opacity);
    GradientOp op = gradientTo(0.9 - 0.2 * opacity);
    op.opacity = opacity;
    const OpOutcome out = session->apply(1, "ann", seq++, Role::Edit, op, std::string("t"));
    ASSERT_TRUE(out.ok) << out.code;
    ASSERT_TRUE(out.effect.has_value());
    ASSERT_TRUE(applyOp(mirror, *out.effect).ok());
    EXPECT_EQ(mirror.highlight.configs[0].color, session->snapshot()->highlight.configs[0].color);
    if (opacity == 0.0) {
      EXPECT_EQ(session->snapshot()->highlight.configs[0].color, under.highlight.configs[0].color);
    }
  }
  // The whole drag is one undo step back to the layer under it.
  ASSERT_TRUE(session->undo(1, "ann", seq++, Role::Edit, false).ok);
  EXPECT_EQ(session->snapshot()->highlight.configs[0].color, under.highlight.configs[0].color);
}

// A key dragged over the light widget's hemisphere: its set-key-direction ops are one undo
// step, redone as one; a step of the drag after someone else moved the key is a step of its own.
TEST_F(SessionTest, AKeysDirectionDraggedIsOneUndoStep) {
  const Vec3 start = session->snapshot()->highlight.configs[0].key;
  for (int i = 0; i < 5; ++i)
    ASSERT_TRUE(session
                    ->apply(1, "ann", 1 + i, Role::Edit,
                            SetKeyDirectionOp{0, glm::normalize(Vec3(0.1 * (i + 1), 0.05, 1))},
                            std::string("k"))
                    .ok);
  const Vec3 dragged = session->snapshot()->highlight.configs[0].key;
  EXPECT_NE(dragged, start);
  OpOutcome undone = session->undo(1, "ann", 6, Role::Edit, false);
  ASSERT_TRUE(undone.ok) << undone.code;
  EXPECT_EQ(session->snapshot()->highlight.configs[0].key, start);
  EXPECT_EQ(session->undo(1, "ann", 7, Role::Edit, false).code, "nothing-to-undo");
  // Redo brings the whole drag back: the key where the drag left it.
  ASSERT_TRUE(session->undo(1, "ann", 8, Role::Edit, true).ok);
  EXPECT_EQ(session->snapshot()->highlight.configs[0].key, dragged);
  // Bob moves the key; Ann's next step of a drag with the same id is a step of its own.
  const Vec3 bobs = glm::normalize(Vec3(0, 0.3, 1));
  ASSERT_TRUE(session->apply(2, "bob", 1, Role::Edit, SetKeyDirectionOp{0, bobs}).ok);
  ASSERT_TRUE(session
                  ->apply(1, "ann", 9, Role::Edit,
                          SetKeyDirectionOp{0, glm::normalize(Vec3(-0.2, 0, 1))}, std::string("k"))
                  .ok);
  ASSERT_TRUE(session->undo(1, "ann", 10, Role::Edit, false).ok);
  EXPECT_EQ(session->snapshot()->highlight.configs[0].key, bobs);
}

// A radial gradient's end dragged outwards: each step changes tiles the first did not (outside
// its radius the layer is the last stop's colour), and the drag is still one step, live and
// after a reload (the undo composes the tiles from the drag's rows).
TEST_F(SessionTest, AGrowingPaintDragIsOneUndoStepLiveAndAfterAReload) {
  auto radial = [](double radius) {
    GradientOp op;
    op.kind = GradientKind::Radial;
    op.start = {0.5, 0.5};
    op.end = {0.5 + radius, 0.5};
    op.stops = {{0, {1, 0, 0}}, {1, {0, 0, 1}}};
    return op;
  };
  ASSERT_TRUE(session->apply(1, "ann", 1, Role::Edit, radial(0.05)).ok);
  const Document placed = *session->snapshot();
  for (int i = 1; i <= 4; ++i)
    ASSERT_TRUE(
        session->apply(1, "ann", 1 + i, Role::Edit, radial(0.05 + 0.08 * i), std::string("g")).ok);
  const Document dragged = *session->snapshot();
  ASSERT_TRUE(session->undo(1, "ann", 6, Role::Edit, false).ok);
  EXPECT_EQ(session->snapshot()->highlight.configs[0].color, placed.highlight.configs[0].color);
  ASSERT_TRUE(session->undo(1, "ann", 7, Role::Edit, true).ok);
  EXPECT_EQ(session->snapshot()->highlight.configs[0].color, dragged.highlight.configs[0].color);
  // Dragged again (a new drag), then a reload: the new drag is one step.
  for (int i = 1; i <= 4; ++i)
    ASSERT_TRUE(
        session->apply(1, "ann", 7 + i, Role::Edit, radial(0.1 + 0.07 * i), std::string("k")).ok);
  Hub again(*store, nullptr, Limits{}, hub->ownerToken());
  std::shared_ptr<Session> restored = again.open("doc").value();
  ASSERT_TRUE(restored->undo(1, "ann", 12, Role::Edit, false).ok);
  EXPECT_EQ(restored->snapshot()->highlight.configs[0].color, dragged.highlight.configs[0].color);
}

TEST_F(SessionTest, ADragStaysOneUndoStepAfterAReload) {
  const Document start = *session->snapshot();
  for (int i = 0; i < 5; ++i)
    ASSERT_TRUE(
        session->apply(1, "ann", 1 + i, Role::Edit, pointAt(4, 0.4 + 0.1 * i), std::string("d"))
            .ok);
  Hub again(*store, nullptr, Limits{}, hub->ownerToken());
  std::shared_ptr<Session> restored = again.open("doc").value();
  ASSERT_TRUE(restored->undo(1, "ann", 6, Role::Edit, false).ok);
  EXPECT_EQ(restored->snapshot()->highlight.configs[0].points, start.highlight.configs[0].points);
  EXPECT_EQ(restored->undo(1, "ann", 7, Role::Edit, false).code, "nothing-to-undo");
}

TEST_F(SessionTest, ADocumentTakesAtMostItsClientLimit) {
  ASSERT_TRUE(session->join(1, "a", Role::View, std::make_shared<FakeSink>(), 2).ok());
  ASSERT_TRUE(session->join(2, "b", Role::View, std::make_shared<FakeSink>(), 2).ok());
  EXPECT_FALSE(session->join(3, "c", Role::View, std::make_shared<FakeSink>(), 2).ok());
  session->leave(1);
  EXPECT_TRUE(session->join(3, "c", Role::View, std::make_shared<FakeSink>(), 2).ok());
}

// Presenter mode (issue 15): an editor presents and everyone hears it; a joiner's welcome names
// the presenter; a viewer may not present, nor a second editor while one does; stopping, or
// leaving, ends the presentation for everyone.
TEST_F(SessionTest, AnEditorPresentsEveryoneHearsItAndAJoinersWelcomeNamesThePresenter) {
  auto ann = std::make_shared<FakeSink>();
  auto bob = std::make_shared<FakeSink>();
  auto cy = std::make_shared<FakeSink>();
  ASSERT_TRUE(session->join(1, "ann", Role::Edit, ann, 8).ok());
  ASSERT_TRUE(session->join(2, "bob", Role::Edit, bob, 8).ok());
  ASSERT_TRUE(session->join(3, "cy", Role::View, cy, 8).ok());
  EXPECT_FALSE(cy->ofType("welcome").at(0).contains("presenter"));

  session->postPresent(3, true);  // a viewer
  ASSERT_EQ(cy->ofType("error").size(), 1u);
  EXPECT_EQ(cy->ofType("error")[0]["code"], "read-only");
  EXPECT_EQ(cy->ofType("error")[0]["pointer"], "/on");
  EXPECT_TRUE(ann->ofType("presenter").empty());

  session->postPresent(1, true);
  for (const auto& sink : {ann, bob, cy}) {
    ASSERT_EQ(sink->ofType("presenter").size(), 1u);
    EXPECT_EQ(sink->ofType("presenter")[0]["client"], 1);
  }
  session->postPresent(1, true);  // presenting already: nothing new
  EXPECT_EQ(bob->ofType("presenter").size(), 1u);
  session->postPresent(2, true);  // one at a time
  ASSERT_EQ(bob->ofType("error").size(), 1u);
  EXPECT_EQ(bob->ofType("error")[0]["code"], "conflict");
  EXPECT_EQ(bob->ofType("error")[0]["pointer"], "/on");
  session->postPresent(2, false);  // bob does not present: nothing to stop
  EXPECT_EQ(cy->ofType("presenter").size(), 1u);

  auto dee = std::make_shared<FakeSink>();
  ASSERT_TRUE(session->join(4, "dee", Role::View, dee, 8).ok());
  EXPECT_EQ(dee->ofType("welcome").at(0)["presenter"], 1);

  session->postPresent(1, false);
  for (const auto& sink : {ann, bob, cy, dee}) {
    ASSERT_FALSE(sink->ofType("presenter").empty());
    EXPECT_FALSE(sink->ofType("presenter").back().contains("client"));
  }
  // Bob presents now, then leaves: the presentation ends with him.
  session->postPresent(2, true);
  EXPECT_EQ(cy->ofType("presenter").back()["client"], 2);
  session->leave(2);
  EXPECT_FALSE(cy->ofType("presenter").back().contains("client"));
  auto eve = std::make_shared<FakeSink>();
  ASSERT_TRUE(session->join(5, "eve", Role::View, eve, 8).ok());
  EXPECT_FALSE(eve->ofType("welcome").at(0).contains("presenter"));
}

TEST_F(SessionTest, SnapshotsCountVersionsSinceTheLastOneOnDiskNotSinceLoad) {
  // A server restarted every 150 ops must still write a snapshot every 200 versions, or a load
  // replays the whole log.
  std::uint64_t version = 0;
  for (int restart = 0; restart < 3; ++restart) {
    for (int i = 0; i < 150; ++i)
      version = session->apply(-1, "rest", i, Role::Edit, SetDiffuseOp{{0.001 * i, 0, 0}}).version;
    session.reset();
    hub = std::make_unique<Hub>(*store, nullptr, Limits{}, "owner-token-owner-token-owner-tok");
    session = hub->open("doc").value();
  }
  ASSERT_EQ(version, 450u);
  const std::optional<Snapshot> newest = store->latestSnapshot("doc", UINT64_MAX);
  ASSERT_TRUE(newest.has_value());
  EXPECT_EQ(newest->version, 400u);
}

TEST_F(SessionTest, PaintInversesKeepOnlyTheTilesTheOpChanged) {
  // A linear gradient over a 16-texel-wide strip of the layer changes no tile outside it: the
  // inverse (and so the log, the undo list and the effect) holds those tiles, not the layer.
  // Layer space: the layer is [0, 1] wide. Left of start the gradient is its first stop, which is
  // the value the layer already holds, so only the tiles right of x = 0.9 change.
  SetLayerOp uniform{0, LayerKind::Intensity, 1, 1, {0.5f}};
  ASSERT_TRUE(session->apply(-1, "rest", 0, Role::Edit, uniform).ok);
  const Document before = *session->snapshot();
  const double held = 0.5;
  GradientOp gradient;
  gradient.config = 0;
  gradient.layer = LayerKind::Intensity;
  gradient.start = {0.9, 0};
  gradient.end = {1.0, 0};
  gradient.stops = {{0, {held, held, held}}, {1, {0.25, 0.25, 0.25}}};
  OpOutcome out = session->apply(-1, "rest", 1, Role::Edit, gradient);
  ASSERT_TRUE(out.ok) << (out.problems.empty() ? out.code : out.problems.front().message);
  // A filter that changes nothing stores no tile at all.
  OpOutcome same = session->apply(-1, "rest", 3, Role::Edit, FilterOp{0, FilterKind::Gain, 1.0});
  ASSERT_TRUE(same.ok);
  EXPECT_TRUE(std::get<RestoreTilesOp>(*same.effect).tiles.empty());
  ASSERT_TRUE(session->undo(-1, "rest", 4, Role::Edit, false).ok);  // an empty restore
  const std::vector<LogEntry> log = store->log("doc", 0, 2);
  ASSERT_FALSE(log.empty());
  const json inverse = json::parse(log.back().inverse);
  const int side = makeDefaultDocument().highlight.layerSize / kTileSize;
  const std::size_t all = static_cast<std::size_t>(side) * side;
  EXPECT_LT(inverse["tiles"].size(), all);
  ASSERT_TRUE(out.effect.has_value());
  EXPECT_EQ(std::get<RestoreTilesOp>(*out.effect).tiles.size(), inverse["tiles"].size());
  EXPECT_GT(inverse["tiles"].size(), 0u);
  // Undo restores exactly what was there.
  ASSERT_TRUE(session->undo(-1, "rest", 2, Role::Edit, false).ok);
  EXPECT_EQ(session->snapshot()->highlight.configs[0].intensity,
            before.highlight.configs[0].intensity);
}

// ---- named versions and restoring one (issue 15) ---------------------------------------------

TEST_F(SessionTest, NamingAVersionIsStoredAndHeardByEveryClientWithoutAVersion) {
  auto ann = std::make_shared<FakeSink>();
  auto bob = std::make_shared<FakeSink>();
  ASSERT_TRUE(session->join(1, "ann", Role::Edit, ann, 8).ok());
  ASSERT_TRUE(session->join(2, "bob", Role::View, bob, 8).ok());
  ASSERT_TRUE(session->apply(1, "ann", 1, Role::Edit, SetDiffuseOp{{0.5, 0, 0}}).ok);
  NameOutcome named = session->nameVersion("approved for shot 12", 1, Author{"t-1", "pipeline"});
  ASSERT_TRUE(named.ok) << named.code;
  EXPECT_EQ(named.named.version, 1u);
  EXPECT_EQ(session->snapshot()->version, 1u);  // no version made
  for (auto* sink : {ann.get(), bob.get()}) {
    const std::vector<json> heard = sink->ofType("version-named");
    ASSERT_EQ(heard.size(), 1u);
    EXPECT_EQ(heard[0]["name"], "approved for shot 12");
    EXPECT_EQ(heard[0]["version"], 1);
    EXPECT_EQ(heard[0]["author"], "t-1");
    EXPECT_EQ(heard[0]["author_name"], "pipeline");
  }
  // Unset version: the one now.
  EXPECT_EQ(session->nameVersion("now", std::nullopt, "ann").named.version, 1u);
  EXPECT_EQ(store->namedVersions("doc").size(), 2u);
  ASSERT_TRUE(session->unnameVersion("now").ok);
  ASSERT_EQ(bob->ofType("version-unnamed").size(), 1u);
  EXPECT_EQ(bob->ofType("version-unnamed")[0]["version"], 1);
  EXPECT_EQ(store->namedVersions("doc").size(), 1u);
}

TEST_F(SessionTest, BadNamesAndMissingVersionsAreRefusedAndStoreNothing) {
  auto bob = std::make_shared<FakeSink>();
  ASSERT_TRUE(session->join(2, "bob", Role::View, bob, 8).ok());
  ASSERT_TRUE(session->nameVersion("taken", 0, "ann").ok);
  struct Case {
    std::string name;
    std::optional<std::uint64_t> version;
    std::string code, pointer;
  };
  const std::vector<Case> cases = {
      {"", 0, "bad-message", "/name"},
      {std::string(protocol::limits::kMaxVersionNameBytes + 1, 'n'), 0, "bad-message", "/name"},
      {"tab\there", 0, "bad-message", "/name"},
      {" padded", 0, "bad-message", "/name"},
      {"12", 0, "bad-message", "/name"},
      {"future", 1, "not-found", "/version"},
      {"taken", 0, kNameTaken, "/name"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    NameOutcome out = session->nameVersion(c.name, c.version, "ann");
    EXPECT_FALSE(out.ok);
    EXPECT_EQ(out.code, c.code);
    ASSERT_FALSE(out.problems.empty());
    EXPECT_EQ(out.problems[0].pointer, c.pointer);
  }
  EXPECT_EQ(session->nameVersion("taken", 0, "ann").problems[0].message.find("version 0"), 0u);
  // The longest name there may be is one.
  EXPECT_TRUE(
      session->nameVersion(std::string(protocol::limits::kMaxVersionNameBytes, 'n'), 0, "ann").ok);
  EXPECT_EQ(session->unnameVersion("nobody").code, kNotFound);
  EXPECT_EQ(session->nameVersion("stale", 0, "ann", VersionPrecondition{{{7}}}).code,
            kPreconditionFailed);
  EXPECT_EQ(store->namedVersions("doc").size(), 2u);
  EXPECT_EQ(bob->ofType("version-named").size(), 2u);
  // A document holds at most kMaxNamedVersions names.
  for (std::size_t i = store->namedVersions("doc").size(); i < protocol::limits::kMaxNamedVersions;
       ++i)
    ASSERT_TRUE(store->addNamedVersion("doc", {"n" + std::to_string(i), 0, "a", "a", 0}).value());
  NameOutcome full = session->nameVersion("one more", 0, "ann");
  EXPECT_EQ(full.code, "too-large");
  EXPECT_EQ(full.problems.at(0).pointer, "/name");
  EXPECT_EQ(store->namedVersions("doc").size(), protocol::limits::kMaxNamedVersions);
  ASSERT_TRUE(session->unnameVersion("n10").ok);
  EXPECT_TRUE(session->nameVersion("one more", 0, "ann").ok);
}

TEST_F(SessionTest, RestoringAVersionIsOneOpItsAuthorUndoes) {
  auto ann = std::make_shared<FakeSink>();
  ASSERT_TRUE(session->join(1, "ann", Role::Edit, ann, 8).ok());
  const Document v0 = *session->snapshot();
  ASSERT_TRUE(session->apply(1, "ann", 1, Role::Edit, brushAt(0.5, 0.5)).ok);
  ASSERT_TRUE(session->apply(1, "ann", 2, Role::Edit, SetBackgroundOp{{1, 1, 1}}).ok);
  const Document v2 = *session->snapshot();
  Result<Document> at0 = hub->documentAt("doc", 0);
  ASSERT_TRUE(at0.ok());
  Session::BatchOutcome restored =
      session->applyBatch("rest", {SetDocumentOp{at0->description, at0->scene, at0->highlight}});
  ASSERT_TRUE(restored.ok) << restored.code;
  EXPECT_EQ(restored.versions, std::vector<std::uint64_t>{3});
  Document now = *session->snapshot();
  EXPECT_EQ(now.version, 3u);
  EXPECT_TRUE(now.highlight == v0.highlight && now.scene == v0.scene);
  // Everyone else hears it as an op whose effect is the set-document itself.
  const std::vector<json> ops = ann->ofType("op");
  ASSERT_FALSE(ops.empty());
  EXPECT_EQ(ops.back()["effect"]["kind"], "set-document");
  EXPECT_EQ(ops.back()["version"], 3);
  // Its author undoes it in one step, back to version 2's content; ann's own older op now meets
  // the restore (it touched everything) and is refused as a conflict.
  EXPECT_EQ(session->undo(1, "ann", 3, Role::Edit, false).code, "conflict");
  OpOutcome undone = session->undo(-1, "rest", -1, Role::Edit, false);
  ASSERT_TRUE(undone.ok) << undone.code;
  now = *session->snapshot();
  EXPECT_EQ(now.version, 4u);
  EXPECT_TRUE(now.highlight == v2.highlight && now.scene == v2.scene);
  // Reloaded from the store, the log replays to the same document.
  Result<Document> reloaded = hub->documentAt("doc", 4);
  ASSERT_TRUE(reloaded.ok());
  EXPECT_TRUE(reloaded->highlight == v2.highlight && reloaded->scene == v2.scene);
  Result<Document> atRestore = hub->documentAt("doc", 3);
  ASSERT_TRUE(atRestore.ok());
  EXPECT_TRUE(atRestore->highlight == v0.highlight);
}

// A client's restore is an op of its own author: acknowledged by seq, heard by the others, and
// undone by that author's next undo.
TEST_F(SessionTest, AClientsRestoreIsAckedHeardAndUndoneByItsAuthor) {
  auto ann = std::make_shared<FakeSink>();
  auto bob = std::make_shared<FakeSink>();
  auto cy = std::make_shared<FakeSink>();
  ASSERT_TRUE(session->join(1, Author{"a-ann", "ann"}, Role::Edit, ann, 8).ok());
  ASSERT_TRUE(session->join(2, Author{"a-bob", "bob"}, Role::Edit, bob, 8).ok());
  ASSERT_TRUE(session->join(3, Author{"a-cy", "cy"}, Role::View, cy, 8).ok());
  const Document v0 = *session->snapshot();
  ASSERT_TRUE(session->apply(2, Author{"a-bob", "bob"}, 1, Role::Edit, brushAt(0.5, 0.5)).ok);
  const Document v1 = *session->snapshot();
  session->postRestore(1, 7, 0);
  session->call([] {});
  const std::vector<json> acks = ann->ofType("ack");
  ASSERT_EQ(acks.size(), 1u);
  EXPECT_EQ(acks[0]["seq"], 7);
  EXPECT_EQ(acks[0]["version"], 2);
  EXPECT_EQ(acks[0]["effect"]["kind"], "set-document");
  ASSERT_EQ(bob->ofType("op").size(), 1u);
  EXPECT_EQ(bob->ofType("op")[0]["author_id"], "a-ann");
  EXPECT_TRUE(session->snapshot()->highlight == v0.highlight);
  // Refused, changing nothing: a version to come, a viewer's restore.
  session->postRestore(1, 8, 3);
  session->postRestore(3, 1, 0);
  session->call([] {});
  ASSERT_EQ(ann->ofType("reject").size(), 1u);
  EXPECT_EQ(ann->ofType("reject")[0]["code"], "not-found");
  EXPECT_EQ(ann->ofType("reject")[0]["pointer"], "/version");
  ASSERT_EQ(cy->ofType("reject").size(), 1u);
  EXPECT_EQ(cy->ofType("reject")[0]["code"], "read-only");
  EXPECT_EQ(session->snapshot()->version, 2u);
  // Ann's undo takes the restore back: bob's stroke is there again.
  OpOutcome undone = session->undo(1, Author{"a-ann", "ann"}, 9, Role::Edit, false);
  ASSERT_TRUE(undone.ok) << undone.code;
  EXPECT_EQ(session->snapshot()->version, 3u);
  EXPECT_TRUE(session->snapshot()->highlight == v1.highlight);
  // And her redo restores again.
  ASSERT_TRUE(session->undo(1, Author{"a-ann", "ann"}, 10, Role::Edit, true).ok);
  EXPECT_TRUE(session->snapshot()->highlight == v0.highlight);
}

// ---- comments (issue 15) -----------------------------------------------------------------------

protocol::CommentPin pinAt(Vec3 light) {
  protocol::CommentPin pin;
  pin.light = light;
  pin.camera = Camera{0.5, 0.25, 2.5, 35};
  pin.point = protocol::SurfacePoint{{0, 0, 1}, {0, 0, 1}};
  return pin;
}

// A view-only reviewer comments over the socket; everyone hears the comment, with the author
// the server knows (not a name the message gave), on the version it was written on; replies
// and resolving reach everyone as the whole comment; none of it makes a version.
TEST_F(SessionTest, AViewerCommentsAndEveryoneHearsTheThread) {
  auto ann = std::make_shared<FakeSink>();
  auto cy = std::make_shared<FakeSink>();
  ASSERT_TRUE(session->join(1, Author{"a-ann", "ann"}, Role::Edit, ann, 8).ok());
  ASSERT_TRUE(session->join(3, Author{"a-cy", "cy"}, Role::View, cy, 8).ok());
  ASSERT_TRUE(
      session->apply(1, Author{"a-ann", "ann"}, 1, Role::Edit, SetDiffuseOp{{0.5, 0, 0}}).ok);
  session->postComment(3, {4, "too hot at the rim", pinAt({0, 1, 1})});
  session->call([] {});
  for (auto* sink : {ann.get(), cy.get()}) {
    const std::vector<json> heard = sink->ofType("comment-added");
    ASSERT_EQ(heard.size(), 1u);
    EXPECT_EQ(heard[0]["comment"]["author"], "a-cy");
    EXPECT_EQ(heard[0]["comment"]["author_name"], "cy");
    EXPECT_EQ(heard[0]["comment"]["version"], 1);
    EXPECT_EQ(heard[0]["comment"]["text"], "too hot at the rim");
    EXPECT_EQ(heard[0]["comment"]["pin"]["light"], json({0.0, 1.0, 1.0}));
    EXPECT_EQ(heard[0]["comment"]["pin"]["camera"]["yaw"], 0.5);
    EXPECT_EQ(heard[0]["comment"]["resolved"], false);
  }
  EXPECT_TRUE(cy->ofType("reject").empty());
  // The writer's copy answers its request by seq; nobody else's carries one.
  EXPECT_EQ(cy->ofType("comment-added")[0]["seq"], 4);
  EXPECT_FALSE(ann->ofType("comment-added")[0].contains("seq"));
  const std::int64_t id = cy->ofType("comment-added")[0]["comment"]["id"].get<std::int64_t>();
  session->postReply(1, {5, id, "softer in the next version"});
  session->postResolve(3, {5, id, true});
  session->call([] {});
  const std::vector<json> updates = ann->ofType("comment-updated");
  ASSERT_EQ(updates.size(), 2u);
  EXPECT_EQ(updates[0]["comment"]["replies"].size(), 1u);
  EXPECT_EQ(updates[0]["comment"]["replies"][0]["author"], "a-ann");
  EXPECT_EQ(updates[1]["comment"]["resolved"], true);
  EXPECT_EQ(updates[1]["comment"]["resolution"]["author"], "a-cy");
  EXPECT_EQ(updates[1]["comment"]["replies"].size(), 1u);
  EXPECT_EQ(updates[0]["seq"], 5);  // ann's own reply
  EXPECT_FALSE(updates[1].contains("seq"));
  EXPECT_EQ(cy->ofType("comment-updated")[1]["seq"], 5);  // cy's own resolve
  EXPECT_EQ(session->snapshot()->version, 1u);            // comments make no version
  // Stored as heard.
  const std::vector<StoredComment> stored = store->comments("doc");
  ASSERT_EQ(stored.size(), 1u);
  EXPECT_EQ(protocol::encodeComment(commentOf(stored[0])), updates[1]["comment"]);
  // Reopened over REST's path, by a token.
  CommentOutcome reopened = session->resolveComment(Author{"t-1", "pipeline"}, id, false);
  ASSERT_TRUE(reopened.ok) << reopened.code;
  EXPECT_FALSE(reopened.comment.resolved);
  EXPECT_EQ(reopened.comment.resolution->author, "t-1");
  EXPECT_EQ(cy->ofType("comment-updated").size(), 3u);
  // A viewer deletes their own comment over the socket, never another's.
  const std::int64_t anns =
      session->addComment(Author{"a-ann", "ann"}, "ann's", pinAt({0, 0, 1})).comment.id;
  session->postDeleteComment(3, {9, anns});
  session->postDeleteComment(3, {10, id});
  session->call([] {});
  ASSERT_EQ(cy->ofType("reject").size(), 1u);
  EXPECT_EQ(cy->ofType("reject")[0]["seq"], 9);
  EXPECT_EQ(cy->ofType("reject")[0]["code"], "forbidden");
  ASSERT_EQ(cy->ofType("comment-deleted").size(), 1u);
  EXPECT_EQ(cy->ofType("comment-deleted")[0]["id"], id);
  EXPECT_EQ(cy->ofType("comment-deleted")[0]["seq"], 10);
  EXPECT_FALSE(ann->ofType("comment-deleted")[0].contains("seq"));
  EXPECT_EQ(store->commentCount("doc"), 1u);
}

// Bad input, a missing comment, a full thread or document: refused by pointer, nothing stored,
// nothing heard; only the author (or an editor) deletes a comment.
TEST_F(SessionTest, CommentRefusalsStoreNothingAndOnlyTheAuthorOrAnEditorDeletes) {
  auto ann = std::make_shared<FakeSink>();
  auto cy = std::make_shared<FakeSink>();
  ASSERT_TRUE(session->join(1, Author{"a-ann", "ann"}, Role::Edit, ann, 8).ok());
  ASSERT_TRUE(session->join(3, Author{"a-cy", "cy"}, Role::View, cy, 8).ok());
  const Author dee{"a-dee", "dee"};
  EXPECT_EQ(session->addComment(dee, " ", pinAt({0, 0, 1})).code, "bad-message");
  EXPECT_EQ(session->addComment(dee, " ", pinAt({0, 0, 1})).problems.at(0).pointer, "/text");
  EXPECT_EQ(session->replyToComment(dee, 99, "x").code, kNotFound);
  EXPECT_EQ(session->replyToComment(dee, 99, "x").problems.at(0).pointer, "/comment");
  EXPECT_EQ(session->resolveComment(dee, 99, true).code, kNotFound);
  EXPECT_EQ(session->deleteComment(dee, Role::Edit, 99).code, kNotFound);
  session->postReply(3, {8, 99, "x"});
  session->call([] {});
  ASSERT_EQ(cy->ofType("reject").size(), 1u);
  EXPECT_EQ(cy->ofType("reject")[0]["seq"], 8);
  EXPECT_EQ(cy->ofType("reject")[0]["code"], kNotFound);
  EXPECT_EQ(cy->ofType("reject")[0]["pointer"], "/comment");
  EXPECT_TRUE(store->comments("doc").empty());
  EXPECT_TRUE(ann->ofType("comment-added").empty());
  EXPECT_TRUE(ann->ofType("comment-updated").empty());

  // Only its author, or an editor, deletes a comment.
  const std::int64_t cys =
      session->addComment(Author{"a-cy", "cy"}, "mine", pinAt({0, 0, 1})).comment.id;
  CommentOutcome notYours = session->deleteComment(dee, Role::View, cys);
  EXPECT_EQ(notYours.code, "forbidden");
  EXPECT_EQ(notYours.problems.at(0).pointer, "/comment");
  EXPECT_EQ(store->commentCount("doc"), 1u);
  EXPECT_TRUE(session->deleteComment(Author{"a-cy", "cy"}, Role::View, cys).ok);
  ASSERT_EQ(ann->ofType("comment-deleted").size(), 1u);
  EXPECT_EQ(ann->ofType("comment-deleted")[0]["id"], cys);
  const std::int64_t other = session->addComment(dee, "dee's", pinAt({0, 0, 1})).comment.id;
  EXPECT_TRUE(session->deleteComment(Author{"a-ann", "ann"}, Role::Edit, other).ok);
  EXPECT_EQ(store->commentCount("doc"), 0u);

  // The thread's budget, checked before the write.
  const std::int64_t full = session->addComment(dee, "long thread", pinAt({0, 0, 1})).comment.id;
  for (std::size_t i = 0; i < protocol::limits::kMaxCommentReplies; ++i)
    ASSERT_TRUE(store->addCommentReply("doc", full, {"a-1", "x", 0, "r"}).value());
  CommentOutcome tooMany = session->replyToComment(dee, full, "one more");
  EXPECT_EQ(tooMany.code, "too-large");
  EXPECT_EQ(tooMany.problems.at(0).pointer, "/replies");
  EXPECT_EQ(store->comment("doc", full)->replies.size(), protocol::limits::kMaxCommentReplies);
  // And the document's.
  for (std::size_t i = store->commentCount("doc"); i < protocol::limits::kMaxComments; ++i) {
    StoredComment c;
    c.author = "a-1";
    c.text = "c";
    c.pin = "{}";
    ASSERT_TRUE(store->addComment("doc", c).ok());
  }
  CommentOutcome tooManyComments = session->addComment(dee, "one more", pinAt({0, 0, 1}));
  EXPECT_EQ(tooManyComments.code, "too-large");
  EXPECT_EQ(tooManyComments.problems.at(0).pointer, "/comment");
  EXPECT_EQ(store->commentCount("doc"), protocol::limits::kMaxComments);
}

}  // namespace
}  // namespace glint::server
