// Server-to-client messages (server_messages.h): every kind survives encode -> text -> decode;
// today's kinds are written exactly as the server wrote them by hand before (the studio and the
// Python tests read that form), compared as text so that an integer written as 3.0 or a double
// written as 100 would fail; and decode problems carry the pointer of what is wrong.
#include "glint/protocol/server_messages.h"

#include <algorithm>
#include <cstdint>
#include <set>
#include <string>
#include <variant>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "glint/protocol/codec.h"
#include "protocol_test_util.h"

namespace glint::protocol {
namespace {

using nlohmann::json;
using test::hasProblem;
using test::sameProblems;

Document documentAt(std::uint64_t version) {
  Document d = test::smallDocument();
  d.version = version;
  return d;
}

FitReport sampleFit() {
  FitReport r;
  r.rms = 0.0125;
  r.max = 0.03;
  r.starShaped = 1;
  r.coverage = 0.875;
  r.overlap = 0;
  r.iterations = 12;
  r.solveMs = 3.5;
  r.samples = 96;
  r.inputPoints = 40;
  r.converged = true;
  r.dropped = 2;
  r.droppedPoints = {4, 17};
  r.jitter = 0.0025;
  r.notes = {"clamped radius", "arc only"};
  return r;
}

Op sampleSketch() {
  SketchFitOp op;
  op.config = 1;
  op.points = {{0.5, 0}, {0, 0.5}, {-0.5, 0}};
  op.arc = AngleArc{0.25, 1.5};
  return op;
}

Op sampleCurves() {
  SetCurvesOp op;
  op.angles = uniformAngles(4);
  op.points = {std::vector<ControlPoint>(4, ControlPoint{0.3, 0.1, -0.1})};
  return op;
}

WelcomeMessage todaysWelcome() {
  WelcomeMessage m;
  m.client = 7;
  m.role = ClientRole::Edit;
  m.document = documentAt(3);
  m.version = 3;
  m.clients = {ClientInfo{2, "ann", ClientRole::View, 7, std::nullopt, std::nullopt},
               ClientInfo{5, "bob", ClientRole::Edit, std::nullopt, std::nullopt, std::nullopt}};
  m.limits = ServerLimits{16u << 20, 100'000, 8, 100, 200, 2048};
  return m;
}

PickHit sampleHit() {
  PickHit h;
  h.position = {0.25, -0.5, 1};
  h.normal = {0, 0, 1};
  h.tangent = {1, 0, 0};
  h.dominant = 1;
  h.weights = {0.25, 0.75};
  h.plane = {0.125, -0.375};
  h.inside = true;
  h.color = {1, 0.5, 0.25};
  h.intensity = 0.8;
  h.highlight = {0.8, 0.4, 0.2};
  return h;
}

/// One message of each kind with every optional field set, then the same kinds with none.
/// A comment with every field set: a surface point, a thread, a resolution.
Comment sampleComment() {
  Comment c;
  c.id = 42;
  c.version = 17;
  c.by = {"a-0123456789abcdef", "Ann", 1718000000123};
  c.text = "the rim light is too hot here";
  c.pin.light = {0, 1, 1};
  c.pin.camera = Camera{0.5, 0.25, 2.5, 35};
  c.pin.point = SurfacePoint{{0, 0.5, 0.8}, {0, 0.6, 0.8}};
  c.resolved = true;
  c.resolution = CommentMark{"t-fedcba9876543210", "pipeline", 1718000009000};
  c.replies = {{{"a-1111222233334444", "Bob", 1718000005000}, "softer in v18"}};
  return c;
}

std::vector<ServerMessage> fullSamples() {
  WelcomeMessage welcome = todaysWelcome();
  welcome.clients[1].author = "a-0123456789abcdef";
  welcome.clients[1].config = 2;
  welcome.author = AuthorIdentity{"a-fedcba9876543210", "k3y_-Secret"};
  welcome.selected = 1;
  welcome.presenter = 5;
  return {
      welcome,
      AckMessage{12, 4, sampleCurves(), sampleFit(), std::vector<std::uint64_t>{2, 3}},
      RejectMessage{-3, "invalid-op", "must be between 0.001 and 2", "/op/factor"},
      // Every optional field set: a seq and (a cluster's moved) a location.
      ErrorMessage{"moved", "another server holds this document; connect there", "/doc", 9,
                   std::string("ws://node-2:8081/ws/fig7-trefoil")},
      PeerOpMessage{5, "ann", std::string("a-0123456789abcdef"), 4, sampleSketch(), sampleCurves(),
                    true},
      JoinedMessage{6, "cy", ClientRole::View, std::string("a-1111222233334444")},
      LeftMessage{6, "cy", ClientRole::View},
      PeerPresenceMessage{5, "ann", "brush", Cursor{CursorArea::Model, 0.5, -0.25}, 3},
      NameMessage{5, "Ann B."},
      DocumentMessage{documentAt(9), 9, "replaced by rest"},
      RenamedMessage{"shiny"},
      PickResultMessage{4, sampleHit(), std::nullopt},
      WeightsResultMessage{8, 4, {0.5, 0.5}, 0},
      PongMessage{2.5, 1.7e12},
      VersionNamedMessage{"approved for shot 12", 17, "t-0123456789abcdef", "pipeline",
                          1718000000123},
      VersionUnnamedMessage{"approved for shot 12", 17},
      CommentAddedMessage{sampleComment(), 7},
      CommentUpdatedMessage{sampleComment(), -2},
      CommentDeletedMessage{42, 3},
      PresenterMessage{5},
      JobFinishedMessage{"Vq3mBq8r1t2p0kq0mXW7oZ0d5v1c2e3f", "done", 200},
  };
}

std::vector<ServerMessage> minimalSamples() {
  return {
      todaysWelcome(),
      AckMessage{0, 1, SetDiffuseOp{{0.5, 0.5, 0.5}}, std::nullopt, std::nullopt},
      RejectMessage{1, "conflict", "someone else changed it", ""},
      ErrorMessage{"bad-json", "invalid JSON at line 1, column 1: x", "", std::nullopt,
                   std::nullopt},
      PeerOpMessage{-1, "rest", std::nullopt, 1, SetDiffuseOp{{0, 0, 0}}, SetDiffuseOp{{0, 0, 0}},
                    false},
      JoinedMessage{1, "", ClientRole::Edit, std::nullopt},
      LeftMessage{1, "anonymous", std::nullopt},
      PeerPresenceMessage{1, "anonymous", "", std::nullopt, std::nullopt},
      NameMessage{1, "x"},
      DocumentMessage{documentAt(0), 0, ""},
      RenamedMessage{""},
      PickResultMessage{0, std::nullopt, std::nullopt},
      WeightsResultMessage{0, 0, {}, -1},
      PongMessage{0, 0},
      VersionNamedMessage{"v", 0, "", "", 0},
      VersionUnnamedMessage{"v", 0},
      CommentAddedMessage{Comment{1, 0, {}, "", {}, false, std::nullopt, {}}, std::nullopt},
      CommentUpdatedMessage{Comment{1, 0, {}, "", {}, false, std::nullopt, {}}, std::nullopt},
      CommentDeletedMessage{1, std::nullopt},
      PresenterMessage{},
      JobFinishedMessage{"j", "failed", 404},
  };
}

/// The encoded message, decoded again through protocol::parseJson, as a client would.
std::variant<ServerMessage, MessageError> throughText(const ServerMessage& m) {
  Result<json> parsed = parseJson(encodeServerMessage(m));
  EXPECT_TRUE(parsed.ok()) << parsed.error();
  if (!parsed) return MessageError{};
  return decodeServerMessage(parsed.value());
}

ServerMessage decoded(const json& j) {
  auto d = decodeServerMessage(j);
  if (const auto* e = std::get_if<MessageError>(&d)) {
    ADD_FAILURE() << j.dump() << ":" << test::show(e->problems);
    return PongMessage{};
  }
  return std::get<ServerMessage>(d);
}

MessageError errorOf(const json& j) {
  auto d = decodeServerMessage(j);
  if (!std::holds_alternative<MessageError>(d)) {
    ADD_FAILURE() << "decoded without problems: " << j.dump();
    return MessageError{};
  }
  return std::get<MessageError>(d);
}

/// What the server sends, from literal JSON: its own text form (sorted keys, as dumpJson writes
/// any object), keeping 3 and 3.0 apart.
std::string wire(const json& expected) {
  return dumpJson(expected);
}

// ---- round trips ----------------------------------------------------------------------------

TEST(ServerMessages, SamplesCoverEveryKind) {
  for (const auto& samples : {fullSamples(), minimalSamples()}) {
    std::set<std::size_t> kinds;
    for (const ServerMessage& m : samples) kinds.insert(m.index());
    EXPECT_EQ(kinds.size(), std::variant_size_v<ServerMessage>);
  }
}

TEST(ServerMessages, EveryKindRoundTripsThroughText) {
  for (const auto& samples : {fullSamples(), minimalSamples()}) {
    for (const ServerMessage& m : samples) {
      const std::string text = encodeServerMessage(m);
      auto back = throughText(m);
      if (const auto* e = std::get_if<MessageError>(&back)) {
        ADD_FAILURE() << text << ":" << test::show(e->problems);
        continue;
      }
      const ServerMessage& again = std::get<ServerMessage>(back);
      EXPECT_EQ(again.index(), m.index()) << text;
      EXPECT_TRUE(again == m) << text;
      EXPECT_EQ(encodeServerMessage(again), text);
    }
  }
}

TEST(ServerMessages, EqualityNoticesEveryKindOfDifference) {
  // The round trip relies on operator==; make sure it is not vacuous.
  const std::vector<ServerMessage> full = fullSamples();
  const std::vector<ServerMessage> minimal = minimalSamples();
  for (std::size_t i = 0; i < full.size(); ++i) EXPECT_FALSE(full[i] == minimal[i]) << i;
  AckMessage a = std::get<AckMessage>(full[1]);
  AckMessage b = a;
  EXPECT_TRUE(a == b);
  b.fit->notes.push_back("one more");
  EXPECT_FALSE(a == b);
  b = a;
  b.fit->rms = 0.5;
  EXPECT_FALSE(a == b);
  b = a;
  b.fit.reset();
  EXPECT_FALSE(a == b);
  b = a;
  b.skipped->push_back(9);
  EXPECT_FALSE(a == b);
}

TEST(ServerMessages, EveryKindHasItsWireType) {
  const std::vector<std::string> types = {"welcome",
                                          "ack",
                                          "reject",
                                          "error",
                                          "op",
                                          "joined",
                                          "left",
                                          "presence",
                                          "name",
                                          "document",
                                          "renamed",
                                          "pick",
                                          "weights",
                                          "pong",
                                          "version-named",
                                          "version-unnamed",
                                          "comment-added",
                                          "comment-updated",
                                          "comment-deleted",
                                          "presenter",
                                          "job-finished"};
  const std::vector<ServerMessage> samples = fullSamples();
  ASSERT_EQ(samples.size(), types.size());
  for (std::size_t i = 0; i < samples.size(); ++i)
    EXPECT_EQ(json::parse(encodeServerMessage(samples[i])).at("type"), types[i]);
}

// ---- today's wire format --------------------------------------------------------------------

TEST(ServerMessagesWire, WelcomeAsToday) {
  json expected = json::parse(R"({
    "type": "welcome", "protocol": 1, "client": 7, "role": "edit", "version": 3,
    "clients": [{"client": 2, "name": "ann", "role": "view", "following": 7},
                {"client": 5, "name": "bob", "role": "edit"}],
    "limits": {"max_message_bytes": 16777216, "max_stroke_points": 100000, "max_clients": 8,
               "ops_per_second": 100.0, "ops_burst": 200.0, "max_frame_side": 2048}})");
  expected["document"] = encodeDocument(documentAt(3));
  EXPECT_EQ(encodeServerMessage(todaysWelcome()), wire(expected));
}

TEST(ServerMessagesWire, WelcomeWithTheNewFields) {
  WelcomeMessage m = todaysWelcome();
  m.role = ClientRole::View;
  m.clients = {ClientInfo{2, "ann", ClientRole::Edit, std::nullopt, "a-01", 4}};
  m.author = AuthorIdentity{"a-02", "secret_key-9"};
  m.selected = 0;
  json expected = json::parse(R"({
    "type": "welcome", "protocol": 1, "client": 7, "role": "view", "version": 3,
    "clients": [{"client": 2, "name": "ann", "role": "edit", "author": "a-01", "config": 4}],
    "limits": {"max_message_bytes": 16777216, "max_stroke_points": 100000, "max_clients": 8,
               "ops_per_second": 100.0, "ops_burst": 200.0, "max_frame_side": 2048},
    "author": {"id": "a-02", "key": "secret_key-9"}, "selected": 0})");
  expected["document"] = encodeDocument(documentAt(3));
  EXPECT_EQ(encodeServerMessage(m), wire(expected));
}

TEST(ServerMessagesWire, AckAsToday) {
  json expected = json::parse(R"({"type": "ack", "seq": 12, "version": 4})");
  expected["effect"] = encodeOp(SetDiffuseOp{{1, 0.5, 0.25}});
  EXPECT_EQ(encodeServerMessage(
                AckMessage{12, 4, SetDiffuseOp{{1, 0.5, 0.25}}, std::nullopt, std::nullopt}),
            wire(expected));
  EXPECT_EQ(
      wire(expected),
      R"({"effect":{"color":[1.0,0.5,0.25],"kind":"set-diffuse"},"seq":12,"type":"ack","version":4})");
}

TEST(ServerMessagesWire, AckWithAFitReportWritesItAsEncodeFitReport) {
  const std::string text = encodeServerMessage(
      AckMessage{3, 9, sampleCurves(), sampleFit(), std::vector<std::uint64_t>{5, 7}});
  json expected = {{"type", "ack"}, {"seq", 3}, {"version", 9}};
  expected["effect"] = encodeOp(sampleCurves());
  expected["fit"] = encodeFitReport(sampleFit());
  expected["skipped"] = json::parse("[5, 7]");
  EXPECT_EQ(text, wire(expected));
  // And the fit report's form, literally (encodeFitReport's, so the CLI's names).
  EXPECT_EQ(json::parse(text).at("fit").dump(),
            json::parse(R"({"rms": 0.0125, "max": 0.03, "star_shaped": 1.0, "coverage": 0.875,
                            "overlap": 0.0, "iterations": 12, "solve_ms": 3.5, "samples": 96,
                            "input_points": 40, "converged": true, "dropped": 2,
                            "dropped_points": [4, 17], "jitter": 0.0025,
                            "notes": ["clamped radius", "arc only"]})")
                .dump());
}

TEST(ServerMessagesWire, OpAsToday) {
  json expected =
      json::parse(R"({"type": "op", "author": 5, "name": "ann", "version": 4, "undo": false})");
  expected["op"] = encodeOp(sampleSketch());
  expected["effect"] = encodeOp(sampleCurves());
  EXPECT_EQ(encodeServerMessage(
                PeerOpMessage{5, "ann", std::nullopt, 4, sampleSketch(), sampleCurves(), false}),
            wire(expected));

  // An edit over REST, with the new author id.
  expected = json::parse(R"({"type": "op", "author": -1, "name": "t-77", "author_id": "t-77",
                             "version": 5, "undo": true,
                             "op": {"kind": "set-background", "color": [0.0, 0.0, 0.0]},
                             "effect": {"kind": "set-background", "color": [0.0, 0.0, 0.0]}})");
  EXPECT_EQ(encodeServerMessage(PeerOpMessage{-1, "t-77", "t-77", 5, SetBackgroundOp{{0, 0, 0}},
                                              SetBackgroundOp{{0, 0, 0}}, true}),
            wire(expected));
}

// With the op and effect already encoded (the session's log row), the texts are spliced in: the
// same JSON as encoding the messages whole.
TEST(ServerMessagesWire, OpTextsAreSplicedIntoTheSameJson) {
  const std::string op = dumpJson(encodeOp(sampleSketch()));
  const std::string effect = dumpJson(encodeOp(sampleCurves()));
  const PeerOpMessage whole{5, "ann \"q\"", "a-1", 4, sampleSketch(), sampleCurves(), true};
  PeerOpMessage header = whole;
  header.op = {};
  header.effect = {};
  EXPECT_EQ(json::parse(encodeServerMessage(header, {op, effect})),
            json::parse(encodeServerMessage(whole)));
  const AckMessage ack{3, 9, sampleCurves(), sampleFit(), std::vector<std::uint64_t>{5}};
  AckMessage ackHeader = ack;
  ackHeader.effect = {};
  EXPECT_EQ(json::parse(encodeServerMessage(ackHeader, {op, effect})),
            json::parse(encodeServerMessage(ack)));
  // And it decodes as the message it stands for.
  const auto decoded = decodeServerMessage(json::parse(encodeServerMessage(header, {op, effect})));
  ASSERT_TRUE(std::holds_alternative<ServerMessage>(decoded));
  EXPECT_EQ(std::get<PeerOpMessage>(std::get<ServerMessage>(decoded)), whole);
}

TEST(ServerMessagesWire, RejectAndErrorAsToday) {
  EXPECT_EQ(
      encodeServerMessage(
          RejectMessage{7, "rate-limited", "more than the ops per second this server allows", ""}),
      R"({"code":"rate-limited","message":"more than the ops per second this server allows","pointer":"","seq":7,"type":"reject"})");
  EXPECT_EQ(encodeServerMessage(
                ErrorMessage{"hello-first", "send hello first", "", std::nullopt, std::nullopt}),
            R"({"code":"hello-first","message":"send hello first","pointer":"","type":"error"})");
  EXPECT_EQ(
      encodeServerMessage(
          ErrorMessage{"bad-message", "must not be the zero vector", "/light", 4, std::nullopt}),
      R"({"code":"bad-message","message":"must not be the zero vector","pointer":"/light","seq":4,"type":"error"})");
}

TEST(ServerMessagesWire, PresenceWritesAbsentCursorAndConfigAsNull) {
  EXPECT_EQ(encodeServerMessage(PeerPresenceMessage{3, "ann", "", std::nullopt, std::nullopt}),
            R"({"client":3,"config":null,"cursor":null,"name":"ann","tool":"","type":"presence"})");
  EXPECT_EQ(
      encodeServerMessage(
          PeerPresenceMessage{3, "ann", "sketch", Cursor{CursorArea::Plane, 0.5, -1}, 2}),
      R"({"client":3,"config":2,"cursor":{"area":"plane","x":0.5,"y":-1.0},"name":"ann","tool":"sketch","type":"presence"})");
}

TEST(ServerMessagesWire, JoinedLeftAndDocumentAsToday) {
  EXPECT_EQ(encodeServerMessage(JoinedMessage{4, "bob", ClientRole::View, std::nullopt}),
            R"({"client":4,"name":"bob","role":"view","type":"joined"})");
  EXPECT_EQ(encodeServerMessage(LeftMessage{4, "bob", std::nullopt}),
            R"({"client":4,"name":"bob","type":"left"})");
  json expected = json::parse(R"({"type": "document", "version": 9, "reason": "replaced by x"})");
  expected["document"] = encodeDocument(documentAt(9));
  EXPECT_EQ(encodeServerMessage(DocumentMessage{documentAt(9), 9, "replaced by x"}),
            wire(expected));
}

TEST(ServerMessagesWire, TheNewKindsAndFields) {
  EXPECT_EQ(encodeServerMessage(JoinedMessage{4, "bob", ClientRole::Edit, "a-9"}),
            R"({"author":"a-9","client":4,"name":"bob","role":"edit","type":"joined"})");
  EXPECT_EQ(encodeServerMessage(LeftMessage{4, "bob", ClientRole::Edit}),
            R"({"client":4,"name":"bob","role":"edit","type":"left"})");
  EXPECT_EQ(encodeServerMessage(NameMessage{4, "Bob"}),
            R"({"client":4,"name":"Bob","type":"name"})");
  EXPECT_EQ(encodeServerMessage(RenamedMessage{"trefoil 2"}),
            R"({"name":"trefoil 2","type":"renamed"})");
}

// Named versions (issue 15): the wire form docs/protocol.md gives.
TEST(ServerMessagesWire, VersionNamedAndUnnamed) {
  EXPECT_EQ(encodeServerMessage(VersionNamedMessage{"approved for shot 12", 17, "t-01", "ci", 5}),
            R"({"author":"t-01","author_name":"ci","name":"approved for shot 12","time_ms":5,)"
            R"("type":"version-named","version":17})");
  EXPECT_EQ(encodeServerMessage(VersionUnnamedMessage{"approved for shot 12", 17}),
            R"({"name":"approved for shot 12","type":"version-unnamed","version":17})");
  // Every field is required; a version is a document version.
  json missing = {
      {"type", "version-named"}, {"name", "x"}, {"version", 1}, {"author", "t-1"}, {"time_ms", 5}};
  EXPECT_TRUE(hasProblem(errorOf(missing).problems, {"/author_name", "is required"}));
  json negative = {{"type", "version-unnamed"}, {"name", "x"}, {"version", -1}};
  EXPECT_EQ(errorOf(negative).problems.front().pointer, "/version");
}

// Comments (issue 15): the wire form docs/protocol.md gives.
TEST(ServerMessagesWire, CommentAddedUpdatedAndDeleted) {
  Comment c;
  c.id = 7;
  c.version = 3;
  c.by = {"a-01", "Ann", 5};
  c.text = "hot";
  c.pin.plane = Vec2{0.25, -0.5};
  EXPECT_EQ(
      encodeServerMessage(CommentAddedMessage{c, std::nullopt}),
      R"({"comment":{"author":"a-01","author_name":"Ann","id":7,"pin":{"camera":{"distance":3.0,)"
      R"("fovY":40.0,"pitch":0.0,"yaw":0.0},"light":[0.0,0.0,1.0],"plane":[0.25,-0.5]},)"
      R"("replies":[],"resolved":false,"text":"hot","time_ms":5,"version":3},)"
      R"("type":"comment-added"})");
  EXPECT_EQ(encodeServerMessage(CommentDeletedMessage{7, std::nullopt}),
            R"({"id":7,"type":"comment-deleted"})");
  c.resolved = true;
  c.resolution = CommentMark{"t-02", "ci", 9};
  c.replies = {{{"a-03", "Bob", 8}, "ok"}};
  const json updated = json::parse(encodeServerMessage(CommentUpdatedMessage{c, 12}));
  EXPECT_EQ(updated["seq"], 12);  // the writer's own copy
  EXPECT_EQ(updated["comment"]["resolution"],
            (json{{"author", "t-02"}, {"author_name", "ci"}, {"time_ms", 9}}));
  EXPECT_EQ(updated["comment"]["replies"],
            (json::array(
                {{{"author", "a-03"}, {"author_name", "Bob"}, {"time_ms", 8}, {"text", "ok"}}})));
  EXPECT_EQ(encodeComment(c), updated["comment"]);
  Result<Comment> back = decodeComment(updated["comment"]);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back.value(), c);
  // Ids are positive; a comment's pin follows the pin's rules.
  json zero = {{"type", "comment-deleted"}, {"id", 0}};
  EXPECT_EQ(errorOf(zero).problems.front().pointer, "/id");
  json bad = updated["comment"];
  bad["pin"]["light"] = {0, 0, 0};
  ASSERT_FALSE(decodeComment(bad).ok());
  EXPECT_EQ(decodeComment(bad).problems().front().pointer, "/pin/light");
}

// Presenter mode (issue 15): who presents, in a broadcast and in a joiner's welcome.
TEST(ServerMessagesWire, PresenterAndTheWelcomesPresenter) {
  EXPECT_EQ(encodeServerMessage(PresenterMessage{4}), R"({"client":4,"type":"presenter"})");
  EXPECT_EQ(encodeServerMessage(PresenterMessage{}), R"({"type":"presenter"})");
  EXPECT_EQ(encodeServerMessage(JobFinishedMessage{"j1", "failed", 404}),
            R"({"http_status":404,"id":"j1","status":"failed","type":"job-finished"})");
  WelcomeMessage m = todaysWelcome();
  m.presenter = 5;
  EXPECT_EQ(json::parse(encodeServerMessage(m)).at("presenter"), 5);
  EXPECT_FALSE(json::parse(encodeServerMessage(todaysWelcome())).contains("presenter"));
  EXPECT_EQ(errorOf({{"type", "presenter"}, {"client", -1}}).problems.front().pointer, "/client");
}

TEST(ServerMessagesWire, PickAsToday) {
  EXPECT_EQ(encodeServerMessage(PickResultMessage{2, std::nullopt, std::nullopt}),
            R"({"hit":false,"seq":2,"type":"pick"})");
  EXPECT_EQ(encodeServerMessage(PickResultMessage{2, std::nullopt, "outside the view"}),
            R"({"hit":false,"reason":"outside the view","seq":2,"type":"pick"})");
  EXPECT_EQ(encodeServerMessage(PickResultMessage{2, sampleHit(), std::nullopt}),
            wire(json::parse(R"({"type": "pick", "seq": 2, "hit": true,
                "position": [0.25, -0.5, 1.0], "normal": [0.0, 0.0, 1.0],
                "tangent": [1.0, 0.0, 0.0], "dominant": 1, "weights": [0.25, 0.75],
                "plane": [0.125, -0.375], "inside": true, "color": [1.0, 0.5, 0.25],
                "intensity": 0.8, "highlight": [0.8, 0.4, 0.2]})")));
}

TEST(ServerMessagesWire, WeightsAndPongAsToday) {
  EXPECT_EQ(encodeServerMessage(WeightsResultMessage{3, 10, {0.25, 0.75}, 1}),
            R"({"dominant":1,"seq":3,"type":"weights","version":10,"weights":[0.25,0.75]})");
  EXPECT_EQ(encodeServerMessage(WeightsResultMessage{3, 10, {}, -1}),
            R"({"dominant":-1,"seq":3,"type":"weights","version":10,"weights":[]})");
  // The ping's t is read as a double, so 5 travels back as 5.0, as it always has.
  EXPECT_EQ(encodeServerMessage(PongMessage{5, 1734739200123.5}),
            R"({"server_ms":1734739200123.5,"t":5.0,"type":"pong"})");
}

TEST(ServerMessagesWire, TextThatIsNotUtf8IsRepairedNotThrown) {
  std::string text;
  EXPECT_NO_THROW(text = encodeServerMessage(NameMessage{1, "ann\xff"}));
  EXPECT_EQ(text, "{\"client\":1,\"name\":\"ann\xef\xbf\xbd\",\"type\":\"name\"}");
}

// ---- decoding -------------------------------------------------------------------------------

TEST(DecodeServerMessage, ReadsWhatTheServerWroteBeforeTheStructs) {
  // Literal messages in the hand-built form the server sent, decoded to the expected values.
  json welcome = json::parse(R"({"type": "welcome", "protocol": 1, "client": 7, "role": "edit",
      "version": 3, "clients": [{"client": 2, "name": "ann", "role": "view", "following": 7},
                                {"client": 5, "name": "bob", "role": "edit"}],
      "limits": {"max_message_bytes": 16777216, "max_stroke_points": 100000, "max_clients": 8,
                 "ops_per_second": 100.0, "ops_burst": 200.0, "max_frame_side": 2048}})");
  welcome["document"] = encodeDocument(documentAt(3));
  EXPECT_TRUE(decoded(welcome) == ServerMessage(todaysWelcome()));

  const ServerMessage presence = decoded(json::parse(
      R"({"type": "presence", "client": 3, "name": "ann", "tool": "", "cursor": null,
          "config": null})"));
  EXPECT_TRUE(presence ==
              ServerMessage(PeerPresenceMessage{3, "ann", "", std::nullopt, std::nullopt}));
  const ServerMessage pick = decoded(json::parse(R"({"type": "pick", "seq": 4, "hit": false})"));
  EXPECT_TRUE(pick == ServerMessage(PickResultMessage{4, std::nullopt, std::nullopt}));
  // Integers written as 3.0 count, as everywhere in the protocol.
  const ServerMessage left =
      decoded(json::parse(R"({"type": "left", "client": 3.0, "name": "ann"})"));
  EXPECT_TRUE(left == ServerMessage(LeftMessage{3, "ann", std::nullopt}));
}

TEST(DecodeServerMessage, AFitReportWithoutStrayPointsReads) {
  // Reports written before the fit looked for stray points (issue 11) have no dropped,
  // dropped_points or jitter: they read as none dropped and no jitter measured.
  json fit = encodeFitReport(sampleFit());
  for (const char* key : {"dropped", "dropped_points", "jitter"}) fit.erase(key);
  const json ack = {{"type", "ack"},
                    {"seq", 1},
                    {"version", 2},
                    {"effect", encodeOp(sampleCurves())},
                    {"fit", fit}};
  const ServerMessage m = decoded(ack);
  const auto* a = std::get_if<AckMessage>(&m);
  ASSERT_TRUE(a && a->fit);
  EXPECT_EQ(a->fit->dropped, 0);
  EXPECT_TRUE(a->fit->droppedPoints.empty());
  EXPECT_EQ(a->fit->jitter, 0.0);
  EXPECT_EQ(a->fit->rms, 0.0125);
  // Present, they are checked like the rest.
  fit["dropped_points"] = json::parse("[3, -1]");
  json bad = ack;
  bad["fit"] = fit;
  EXPECT_TRUE(
      sameProblems(errorOf(bad).problems,
                   {{"/fit/dropped_points/1", "must be an integer between 0 and 2147483647"}}));
}

TEST(DecodeServerMessage, TypeProblems) {
  MessageError e = errorOf(json::parse(R"({"type": "warp", "seq": 3})"));
  EXPECT_EQ(e.code, "unknown-type");
  ASSERT_EQ(e.problems.size(), 1u);
  EXPECT_EQ(e.problems[0].pointer, "/type");
  EXPECT_NE(e.problems[0].message.find("welcome, ack, reject"), std::string::npos)
      << e.problems[0].message;
  EXPECT_EQ(e.seq, 3);

  e = errorOf(json::parse(R"({"seq": 3})"));
  EXPECT_EQ(e.code, "bad-message");
  EXPECT_TRUE(sameProblems(e.problems, {{"/type", "is required"}}));

  e = errorOf(json::parse(R"({"type": 3})"));
  EXPECT_EQ(e.code, "bad-message");
  EXPECT_EQ(e.problems.at(0).pointer, "/type");

  e = errorOf(json::parse("[1]"));
  EXPECT_TRUE(sameProblems(e.problems, {{"", "must be an object"}}));
}

TEST(DecodeServerMessage, FieldProblemsNameTheirPointer) {
  MessageError e = errorOf(json::parse(R"({"type": "reject", "seq": 5, "code": "x",
                                           "message": 3, "extra": 1})"));
  EXPECT_EQ(e.code, "bad-message");
  EXPECT_EQ(e.seq, 5);
  EXPECT_TRUE(sameProblems(e.problems, {{"/message", "must be a string"},
                                        {"/pointer", "is required"},
                                        {"/extra", "unknown field"}}));

  e = errorOf(json::parse(
      R"({"type": "ack", "seq": 1, "version": -2,
          "effect": {"kind": "set-diffuse", "color": [1, 0]}, "skipped": [1, "two"]})"));
  EXPECT_TRUE(sameProblems(e.problems,
                           {{"/version", "must be an integer between 0 and 9007199254740991"},
                            {"/effect/color", "must be an array of 3 numbers"},
                            {"/skipped/1", "must be an integer between 0 and 9007199254740991"}}));

  json fit = encodeFitReport(sampleFit());
  fit["iterations"] = 1.5;
  fit.erase("notes");
  json ack = {{"type", "ack"},
              {"seq", 1},
              {"version", 2},
              {"effect", encodeOp(sampleCurves())},
              {"fit", fit}};
  e = errorOf(ack);
  EXPECT_TRUE(
      sameProblems(e.problems, {{"/fit/iterations", "must be an integer between 0 and 2147483647"},
                                {"/fit/notes", "is required"}}));

  e = errorOf(json::parse(R"({"type": "op", "author": -2, "name": "x", "version": 1,
                              "op": {"kind": "warp"}, "undo": "no"})"));
  EXPECT_TRUE(
      hasProblem(e.problems, {"/author", "must be an integer between -1 and 9007199254740991"}));
  EXPECT_TRUE(hasProblem(e.problems, {"/effect", "is required"}));
  EXPECT_TRUE(hasProblem(e.problems, {"/undo", "must be true or false"}));
  EXPECT_TRUE(std::any_of(e.problems.begin(), e.problems.end(), [](const Problem& p) {
    return p.pointer == "/op/kind";
  })) << test::show(e.problems);

  e = errorOf(json::parse(R"({"type": "presence", "client": 1, "name": "a", "tool": "",
                              "cursor": {"area": "side", "x": 0, "y": 0}, "config": 16})"));
  EXPECT_TRUE(sameProblems(e.problems, {{"/cursor/area", "must be one of: plane, model"},
                                        {"/config", "must be an integer between 0 and 15"}}));
  // null is a value only where a field says so: a presence must still carry both fields.
  e = errorOf(json::parse(R"({"type": "presence", "client": 1, "name": "a", "tool": null})"));
  EXPECT_TRUE(sameProblems(
      e.problems,
      {{"/tool", "must be a string"}, {"/cursor", "is required"}, {"/config", "is required"}}));
}

TEST(DecodeServerMessage, NestedProblemsNameTheirPointer) {
  json welcome = json::parse(encodeServerMessage(todaysWelcome()));
  welcome["clients"][1]["role"] = "owner";
  welcome["clients"][0]["following"] = -1;
  welcome["limits"].erase("ops_burst");
  welcome["document"]["highlight"]["configs"][0]["points"][2]["radius"] = "big";
  welcome["author"] = {{"id", "a-1"}};
  const MessageError e = errorOf(welcome);
  EXPECT_TRUE(sameProblems(
      e.problems, {{"/clients/1/role", "must be one of: edit, view"},
                   {"/clients/0/following", "must be an integer between 0 and 9007199254740991"},
                   {"/limits/ops_burst", "is required"},
                   {"/document/highlight/configs/0/points/2/radius", "must be a number"},
                   {"/author/key", "is required"}}));

  // A document that decodes but is not valid is refused too, under /document.
  json replaced = json::parse(encodeServerMessage(DocumentMessage{documentAt(1), 1, "r"}));
  replaced["document"]["highlight"]["selected"] = 5;
  const MessageError invalid = errorOf(replaced);
  ASSERT_FALSE(invalid.problems.empty());
  EXPECT_EQ(invalid.problems[0].pointer.rfind("/document/highlight", 0), 0u)
      << test::show(invalid.problems);
}

TEST(DecodeServerMessage, PickHitFieldsOnlyWithAHit) {
  json hit = json::parse(encodeServerMessage(PickResultMessage{1, sampleHit(), std::nullopt}));
  hit.erase("inside");
  hit["weights"] = json::array();
  for (int i = 0; i < 17; ++i) hit["weights"].push_back(0.0);
  MessageError e = errorOf(hit);
  EXPECT_TRUE(sameProblems(e.problems, {{"/inside", "is required"},
                                        {"/weights", "must hold at most 16 items, not 17"}}));

  e = errorOf(json::parse(R"({"type": "pick", "seq": 1, "hit": false, "dominant": 0})"));
  EXPECT_TRUE(sameProblems(e.problems, {{"/dominant", "unknown field"}}));
}

TEST(DecodeServerMessage, SeqOfAnyIntegerIsEchoed) {
  // The server answers an oversized message by whatever integer seq it began with.
  const ServerMessage m = decoded(json::parse(
      R"({"type": "reject", "seq": -9223372036854775808, "code": "too-large", "message": "m",
          "pointer": ""})"));
  ASSERT_TRUE(std::holds_alternative<RejectMessage>(m));
  EXPECT_EQ(std::get<RejectMessage>(m).seq, INT64_MIN);
  const MessageError e = errorOf(
      json::parse(R"({"type": "error", "code": "x", "message": "m", "pointer": "", "seq": 0.5})"));
  EXPECT_TRUE(sameProblems(e.problems, {{"/seq",
                                         "must be an integer between -9223372036854775808 and "
                                         "9223372036854775807"}}));
  EXPECT_FALSE(e.seq);
}

}  // namespace
}  // namespace glint::protocol
