// Client messages added for author identities and names: set-name, hello's author_key, and the
// cursor decoder the server messages share (messages.h). The older kinds are tested with the
// server (tests/server/messages_test.cpp).
#include "glint/protocol/messages.h"

#include <string>
#include <variant>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "protocol_test_util.h"

namespace glint::protocol {
namespace {

using nlohmann::json;
using test::sameProblems;

template <typename T>
T messageOf(const json& j) {
  auto decoded = decodeClientMessage(j);
  if (const auto* e = std::get_if<MessageError>(&decoded)) {
    ADD_FAILURE() << j.dump() << ":" << test::show(e->problems);
    return T{};
  }
  if (!std::holds_alternative<T>(std::get<ClientMessage>(decoded))) {
    ADD_FAILURE() << j.dump() << " decoded as another kind";
    return T{};
  }
  return std::get<T>(std::get<ClientMessage>(decoded));
}

std::vector<Problem> problemsOf(const json& j) {
  auto decoded = decodeClientMessage(j);
  if (!std::holds_alternative<MessageError>(decoded)) {
    ADD_FAILURE() << "decoded without problems: " << j.dump();
    return {};
  }
  EXPECT_EQ(std::get<MessageError>(decoded).code, "bad-message");
  return std::get<MessageError>(decoded).problems;
}

json setName(const json& name) {
  return {{"type", "set-name"}, {"name", name}};
}

json hello(const json& authorKey) {
  return {
      {"type", "hello"}, {"protocol", 1}, {"doc", "d"}, {"token", "t"}, {"author_key", authorKey}};
}

TEST(SetName, DecodesNamesOfOneTo64Bytes) {
  EXPECT_EQ(messageOf<SetNameMessage>(setName("Ann")).name, "Ann");
  EXPECT_EQ(messageOf<SetNameMessage>(setName("x")).name, "x");
  EXPECT_EQ(messageOf<SetNameMessage>(setName(std::string(64, 'n'))).name, std::string(64, 'n'));
  // 32 two-byte characters: 64 bytes.
  std::string accents;
  for (int i = 0; i < 32; ++i) accents += "\xc3\xa9";
  EXPECT_EQ(messageOf<SetNameMessage>(setName(accents)).name, accents);
}

TEST(SetName, RefusesEmptyLongAndBrokenNames) {
  const Problem length{"/name", "must be between 1 and 64 bytes long (UTF-8)"};
  EXPECT_TRUE(sameProblems(problemsOf(setName("")), {length}));
  EXPECT_TRUE(sameProblems(problemsOf(setName(std::string(65, 'n'))), {length}));
  std::string accents;
  for (int i = 0; i < 32; ++i) accents += "\xc3\xa9";
  EXPECT_TRUE(sameProblems(problemsOf(setName(accents + "!")), {length}));
  // JSON built in C++ can hold bytes that parseJson would never let through.
  EXPECT_TRUE(sameProblems(problemsOf(setName("ann\xc3")), {{"/name", "must be valid UTF-8"}}));
  EXPECT_TRUE(sameProblems(problemsOf(setName(7)), {{"/name", "must be a string"}}));
  EXPECT_TRUE(sameProblems(problemsOf(json{{"type", "set-name"}}), {{"/name", "is required"}}));
  EXPECT_TRUE(sameProblems(problemsOf(json{{"type", "set-name"}, {"name", "a"}, {"seq", 1}}),
                           {{"/seq", "unknown field"}}));
}

TEST(SetName, IsAKnownType) {
  auto decoded = decodeClientMessage(json{{"type", "rename-me"}});
  ASSERT_TRUE(std::holds_alternative<MessageError>(decoded));
  const std::string& message = std::get<MessageError>(decoded).problems.at(0).message;
  EXPECT_NE(message.find("set-name"), std::string::npos) << message;
}

TEST(HelloAuthorKey, AbsentMeansNone) {
  const HelloMessage m = messageOf<HelloMessage>(
      json{{"type", "hello"}, {"protocol", 1}, {"doc", "d"}, {"token", "t"}, {"name", "ann"}});
  EXPECT_FALSE(m.authorKey);
  EXPECT_EQ(m.name, "ann");
}

TEST(HelloAuthorKey, DecodesKeysOfTheAllowedCharacters) {
  const std::string all = "ABCXYZabcxyz0189_-";
  EXPECT_EQ(messageOf<HelloMessage>(hello(all)).authorKey, all);
  EXPECT_EQ(messageOf<HelloMessage>(hello("k")).authorKey, "k");
  EXPECT_EQ(messageOf<HelloMessage>(hello(std::string(128, 'k'))).authorKey, std::string(128, 'k'));
}

TEST(HelloAuthorKey, RefusesOtherKeys) {
  const Problem length{"/author_key", "must be between 1 and 128 characters long"};
  const Problem characters{"/author_key", "must hold only the characters A-Z, a-z, 0-9, _ and -"};
  EXPECT_TRUE(sameProblems(problemsOf(hello(std::string(129, 'k'))), {length}));
  EXPECT_TRUE(sameProblems(problemsOf(hello("")), {length}));
  for (const char* bad : {"a b", "a/b", "a.b", "a=b", "key+", "\xc3\xa9t\xc3\xa9", "a\nb"})
    EXPECT_TRUE(sameProblems(problemsOf(hello(bad)), {characters})) << bad;
  EXPECT_TRUE(sameProblems(problemsOf(hello(12)), {{"/author_key", "must be a string"}}));
  EXPECT_TRUE(sameProblems(problemsOf(hello(nullptr)), {{"/author_key", "must be a string"}}));
  // The other fields are judged as before, beside it.
  json both = hello("ok");
  both["name"] = std::string(65, 'n');
  EXPECT_TRUE(sameProblems(problemsOf(both), {{"/name", "must be at most 64 bytes long (UTF-8)"}}));
}

json dragOp(const json& drag) {
  return {{"type", "op"},
          {"seq", 7},
          {"op", {{"kind", "edit-control-point"}, {"config", 0}, {"index", 1}, {"radius", 0.4}}},
          {"drag", drag}};
}

// An op's `drag` (issue 13: the ops a pointer drag streams are one undo step).
TEST(OpDrag, DecodesPlainIdsAndRefusesOthersByPointer) {
  EXPECT_EQ(messageOf<OpMessage>(dragOp("d-1_x")).drag, "d-1_x");
  EXPECT_EQ(messageOf<OpMessage>(dragOp(std::string(64, 'd'))).drag, std::string(64, 'd'));
  json plain = dragOp("x");
  plain.erase("drag");
  EXPECT_EQ(messageOf<OpMessage>(plain).drag, std::nullopt);
  const Problem length{"/drag", "must be between 1 and 64 characters long"};
  const Problem characters{"/drag", "must hold only the characters A-Z, a-z, 0-9, _ and -"};
  EXPECT_TRUE(sameProblems(problemsOf(dragOp(std::string(65, 'd'))), {length}));
  EXPECT_TRUE(sameProblems(problemsOf(dragOp("")), {length}));
  for (const char* bad : {"a b", "a/b", "d.1", "\xc3\xa9"})
    EXPECT_TRUE(sameProblems(problemsOf(dragOp(bad)), {characters})) << bad;
  EXPECT_TRUE(sameProblems(problemsOf(dragOp(3)), {{"/drag", "must be a string"}}));
  EXPECT_TRUE(sameProblems(problemsOf(dragOp(json::object())), {{"/drag", "must be a string"}}));
  // The seq is still read, so the server answers the op with a reject by seq.
  auto decoded = decodeClientMessage(dragOp(""));
  ASSERT_TRUE(std::holds_alternative<MessageError>(decoded));
  EXPECT_EQ(std::get<MessageError>(decoded).seq, 7);
}

// "restore" (issue 15: a version made the current one as a new version, undoable like an op).
TEST(Restore, DecodesASeqAndAVersionAndRefusesOthersByPointer) {
  const RestoreMessage m =
      messageOf<RestoreMessage>({{"type", "restore"}, {"seq", 4}, {"version", 17}});
  EXPECT_EQ(m.seq, 4);
  EXPECT_EQ(m.version, 17u);
  EXPECT_TRUE(
      sameProblems(problemsOf({{"type", "restore"}, {"seq", 4}}), {{"/version", "is required"}}));
  EXPECT_TRUE(sameProblems(problemsOf({{"type", "restore"}, {"seq", 4}, {"version", -1}}),
                           {{"/version", "must be an integer between 0 and 9007199254740991"}}));
  EXPECT_TRUE(sameProblems(
      problemsOf({{"type", "restore"}, {"seq", 4}, {"version", "approved"}, {"at", 1}}),
      {{"/at", "unknown field"},
       {"/version", "must be an integer between 0 and 9007199254740991"}}));
  // The seq is still read, so the server answers it with a reject by seq.
  auto decoded = decodeClientMessage({{"type", "restore"}, {"seq", 9}});
  ASSERT_TRUE(std::holds_alternative<MessageError>(decoded));
  EXPECT_EQ(std::get<MessageError>(decoded).seq, 9);
}

// Comments (issue 15): a comment carries its text and its pin; a reply and a resolve name a
// comment by id. Each problem names its field; the seq is still read (a reject by seq answers).
TEST(Comments, DecodeTheirFieldsAndRefuseOthersByPointer) {
  const json pin = {{"light", {0, 1, 1}},
                    {"camera", {{"yaw", 0.5}, {"pitch", 0.2}}},
                    {"point", {{"position", {0, 0, 1}}, {"normal", {0, 0, 2}}}}};
  const CommentMessage c = messageOf<CommentMessage>(
      {{"type", "comment"}, {"seq", 3}, {"text", "too hot"}, {"pin", pin}});
  EXPECT_EQ(c.seq, 3);
  EXPECT_EQ(c.text, "too hot");
  EXPECT_EQ(c.pin.light, Vec3(0, 1, 1));
  EXPECT_EQ(c.pin.camera.yaw, 0.5);
  EXPECT_EQ(c.pin.camera.distance, Camera{}.distance);
  ASSERT_TRUE(c.pin.point);
  EXPECT_EQ(c.pin.point->normal, Vec3(0, 0, 2));
  EXPECT_FALSE(c.pin.plane);
  Result<CommentPin> back = decodeCommentPin(encodeCommentPin(c.pin));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back.value(), c.pin);

  json planePin = pin;
  planePin.erase("point");
  planePin["plane"] = {0.25, -0.5};
  EXPECT_EQ(*messageOf<CommentMessage>(
                 {{"type", "comment"}, {"seq", 1}, {"text", "x"}, {"pin", planePin}})
                 .pin.plane,
            Vec2(0.25, -0.5));

  auto comment = [&](json text, json p) {
    return json{{"type", "comment"}, {"seq", 4}, {"text", std::move(text)}, {"pin", std::move(p)}};
  };
  EXPECT_TRUE(sameProblems(problemsOf(comment("", pin)),
                           {{"/text", "must not be empty (or only white space)"}}));
  EXPECT_TRUE(sameProblems(problemsOf(comment(" \n ", pin)),
                           {{"/text", "must not be empty (or only white space)"}}));
  EXPECT_TRUE(sameProblems(problemsOf(comment(std::string(4001, 'x'), pin)),
                           {{"/text", "must be at most 4000 bytes long (UTF-8), not 4001"}}));
  EXPECT_EQ(messageOf<CommentMessage>(comment(std::string(4000, 'x'), pin)).text.size(), 4000u);
  json zeroLight = pin;
  zeroLight["light"] = {0, 0, 0};
  EXPECT_TRUE(sameProblems(
      problemsOf(comment("x", zeroLight)),
      {{"/pin/light", "must not be the zero vector (a direction needs a non-zero component)"}}));
  json both = pin;
  both["plane"] = {0, 0};
  EXPECT_TRUE(sameProblems(
      problemsOf(comment("x", both)),
      {{"/pin/plane",
        "a comment is pinned to a point of the model or one of the plane, not both"}}));
  json noCamera = pin;
  noCamera.erase("camera");
  noCamera["author"] = "someone else";  // identity is the server's: no such field
  EXPECT_TRUE(sameProblems(problemsOf(comment("x", noCamera)),
                           {{"/pin/author", "unknown field"}, {"/pin/camera", "is required"}}));
  auto decoded = decodeClientMessage(comment("", pin));
  ASSERT_TRUE(std::holds_alternative<MessageError>(decoded));
  EXPECT_EQ(std::get<MessageError>(decoded).seq, 4);

  const ReplyMessage r =
      messageOf<ReplyMessage>({{"type", "reply"}, {"seq", 5}, {"comment", 12}, {"text", "agreed"}});
  EXPECT_EQ(r.seq, 5);
  EXPECT_EQ(r.comment, 12);
  EXPECT_EQ(r.text, "agreed");
  EXPECT_TRUE(sameProblems(problemsOf({{"type", "reply"}, {"seq", 5}, {"text", "x"}}),
                           {{"/comment", "is required"}}));
  const ResolveMessage done = messageOf<ResolveMessage>(
      {{"type", "resolve"}, {"seq", 6}, {"comment", 12}, {"resolved", false}});
  EXPECT_EQ(done.comment, 12);
  EXPECT_FALSE(done.resolved);
  const DeleteCommentMessage gone =
      messageOf<DeleteCommentMessage>({{"type", "delete-comment"}, {"seq", 7}, {"comment", 12}});
  EXPECT_EQ(gone.seq, 7);
  EXPECT_EQ(gone.comment, 12);
  EXPECT_TRUE(sameProblems(
      problemsOf({{"type", "delete-comment"}, {"seq", 7}, {"comment", 12}, {"text", "x"}}),
      {{"/text", "unknown field"}}));
  EXPECT_TRUE(sameProblems(
      problemsOf({{"type", "resolve"}, {"seq", 6}, {"comment", 12}, {"resolved", "yes"}}),
      {{"/resolved", "must be true or false"}}));
}

TEST(DecodeCursor, IsTheInverseOfEncodeCursor) {
  const Cursor c{CursorArea::Model, 0.25, -3};
  Result<Cursor> back = decodeCursor(encodeCursor(c));
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back.value(), c);
  Result<Cursor> bad = decodeCursor(json::parse(R"({"area": "side", "x": "0", "z": 1})"));
  EXPECT_TRUE(sameProblems(test::problemsOf(bad), {{"/area", "must be one of: plane, model"},
                                                   {"/x", "must be a number"},
                                                   {"/y", "is required"},
                                                   {"/z", "unknown field"}}));
}

// Directions follow core's one rule (types.h) in every message that carries one: the WebSocket
// view and weights, and REST picks, which decode their body as a view (issue 11: a pick answered
// for a zero light that render refused; weights of [1e300, 0, 1e300] were [1, 0, 0]).
TEST(Directions, ViewsPicksAndWeightsTakeAnyLengthButNotZero) {
  for (const json& light : {json{1e300, 0, 1e300}, json{5e-324, 0, 0}, json{0, 0, 1e-200}}) {
    EXPECT_EQ(messageOf<ViewMessage>(json{{"type", "view"}, {"views", {"model"}}, {"light", light}})
                  .light,
              Vec3(light[0].get<double>(), light[1].get<double>(), light[2].get<double>()));
    messageOf<ViewMessage>(json{{"type", "view"}, {"views", {"plane"}}, {"localLight", light}});
    messageOf<WeightsMessage>(json{{"type", "weights"}, {"seq", 1}, {"light", light}});
  }
  const json zero{0, 0, 0};
  for (const auto& [message, pointer] :
       {std::pair{json{{"type", "view"}, {"views", {"model"}}, {"light", zero}}, "/light"},
        std::pair{json{{"type", "view"}, {"views", {"plane"}}, {"localLight", zero}},
                  "/localLight"},
        std::pair{json{{"type", "weights"}, {"seq", 1}, {"light", zero}}, "/light"}}) {
    const std::vector<Problem> problems = problemsOf(message);
    ASSERT_EQ(problems.size(), 1u) << message.dump();
    EXPECT_EQ(problems[0].pointer, pointer);
    EXPECT_NE(problems[0].message.find("zero vector"), std::string::npos);
  }
}

// The quality ladder's switch (docs/protocol.md, "view" and "Binary frames"): on unless a view
// says `"ladder": false`; anything but a boolean is refused, naming the field.
TEST(ViewLadder, IsOnByDefaultAndTakesOnlyABoolean) {
  const json view{{"type", "view"}, {"views", {"model"}}};
  EXPECT_TRUE(messageOf<ViewMessage>(view).ladder);
  json off = view;
  off["ladder"] = false;
  EXPECT_FALSE(messageOf<ViewMessage>(off).ladder);
  json on = view;
  on["ladder"] = true;
  EXPECT_TRUE(messageOf<ViewMessage>(on).ladder);
  EXPECT_FALSE(messageOf<ViewMessage>(off) == messageOf<ViewMessage>(on))
      << "a switch of the ladder is a change of the view";
  for (const json& bad : {json(1), json("false"), json(nullptr), json::array()}) {
    json message = view;
    message["ladder"] = bad;
    EXPECT_TRUE(sameProblems(problemsOf(message), {{"/ladder", "must be true or false"}}))
        << bad.dump();
  }
}

// "present" (issue 15, presenter mode): on true starts, false stops; "on" is required and a
// boolean, and nothing else is taken.
TEST(Present, DecodesOnAndRefusesOthersByPointer) {
  EXPECT_TRUE(messageOf<PresentMessage>({{"type", "present"}, {"on", true}}).on);
  EXPECT_FALSE(messageOf<PresentMessage>({{"type", "present"}, {"on", false}}).on);
  EXPECT_TRUE(sameProblems(problemsOf({{"type", "present"}}), {{"/on", "is required"}}));
  for (const json& bad : {json(1), json("true"), json(nullptr)})
    EXPECT_TRUE(sameProblems(problemsOf({{"type", "present"}, {"on", bad}}),
                             {{"/on", "must be true or false"}}))
        << bad.dump();
  EXPECT_TRUE(sameProblems(problemsOf({{"type", "present"}, {"on", true}, {"client", 3}}),
                           {{"/client", "unknown field"}}));
}

}  // namespace
}  // namespace glint::protocol
