#include "glint/protocol/messages.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "glint/protocol/codec.h"
#include "glint/server/frame_service.h"

namespace glint::protocol {
namespace {

using nlohmann::json;

MessageError errorOf(const json& j) {
  auto decoded = decodeClientMessage(j);
  EXPECT_TRUE(std::holds_alternative<MessageError>(decoded)) << j.dump();
  return std::holds_alternative<MessageError>(decoded) ? std::get<MessageError>(decoded)
                                                       : MessageError{};
}

template <typename T>
T messageOf(const json& j) {
  auto decoded = decodeClientMessage(j);
  if (auto* e = std::get_if<MessageError>(&decoded)) {
    ADD_FAILURE() << j.dump() << ": " << e->problems.front().toString();
    return T{};
  }
  return std::get<T>(std::get<ClientMessage>(decoded));
}

TEST(ClientMessages, DecodeEveryType) {
  EXPECT_EQ(messageOf<HelloMessage>(
                json::parse(R"({"type":"hello","protocol":1,"doc":"d","token":"t","name":"ann"})"))
                .name,
            "ann");
  const OpMessage op = messageOf<OpMessage>(
      json::parse(R"({"type":"op","seq":7,"op":{"kind":"set-diffuse","color":[1,0,0]}})"));
  EXPECT_EQ(op.seq, 7);
  EXPECT_TRUE(std::holds_alternative<SetDiffuseOp>(op.op));
  EXPECT_TRUE(messageOf<UndoMessage>(json::parse(R"({"type":"redo","seq":1})")).redo);
  const ViewMessage view = messageOf<ViewMessage>(json::parse(
      R"({"type":"view","views":["model","plane"],"width":640,"height":480,"light":[0,1,1],"format":"jpeg"})"));
  EXPECT_EQ(view.views.size(), 2u);
  EXPECT_EQ(view.format, LossyFormat::Jpeg);
  EXPECT_FALSE(messageOf<FollowMessage>(json::parse(R"({"type":"follow"})")).client);
  EXPECT_EQ(*messageOf<FollowMessage>(json::parse(R"({"type":"follow","client":3})")).client, 3);
  EXPECT_EQ(messageOf<PresenceMessage>(
                json::parse(R"({"type":"presence","cursor":{"area":"model","x":1,"y":2}})"))
                .cursor->area,
            CursorArea::Model);
  EXPECT_EQ(messageOf<PickMessage>(json::parse(R"({"type":"pick","seq":1,"x":3,"y":4})")).y, 4);
  EXPECT_EQ(messageOf<PingMessage>(json::parse(R"({"type":"ping","t":2.5})")).t, 2.5);
}

TEST(ClientMessages, ProblemsNameTheField) {
  MessageError e = errorOf(json::parse(R"({"type":"warp"})"));
  EXPECT_EQ(e.code, "unknown-type");
  EXPECT_EQ(e.problems[0].pointer, "/type");
  e = errorOf(
      json::parse(R"({"type":"op","seq":4,"op":{"kind":"set-diffuse","color":[1,"x",0]}})"));
  EXPECT_EQ(e.code, "bad-message");
  EXPECT_EQ(e.problems[0].pointer, "/op/color/1");
  ASSERT_TRUE(e.seq);
  EXPECT_EQ(*e.seq, 4);  // so the reject can name the op
  e = errorOf(json::parse(R"({"type":"view","views":["model"],"width":4})"));
  EXPECT_EQ(e.problems[0].pointer, "/width");
  e = errorOf(json::parse(R"({"type":"view","views":["model"],"colour":1})"));
  EXPECT_EQ(e.problems[0].pointer, "/colour");
  EXPECT_EQ(e.problems[0].message, "unknown field");
  e = errorOf(json::parse(R"({"type":"hello","protocol":1,"doc":"d","token":"t","name":")" +
                          std::string(65, 'x') + "\"}"));
  EXPECT_EQ(e.problems[0].pointer, "/name");
  // 1e400 overflows a double: the strict parser refuses it, with its position.
  Result<json> huge = parseJson(R"({"type":"ping","t":1e400})");
  if (huge.ok()) {
    EXPECT_EQ(errorOf(huge.value()).problems[0].pointer, "/t");
  } else {
    EXPECT_NE(huge.error().find("column"), std::string::npos) << huge.error();
  }
  e = errorOf(json::parse(R"([1, 2])"));
  EXPECT_EQ(e.code, "bad-message");
}

TEST(FrameHeader, IsLittleEndianAndTwentyEightBytes) {
  server::FrameHeader h;
  h.view = 1;
  h.format = server::FrameFormatCode::Jpeg;
  h.exact = true;
  h.frameNumber = 0x01020304;
  h.documentVersion = 0x1122334455667788ull;
  h.serverTimeUs = 42;
  h.width = 640;
  h.height = 480;
  std::vector<std::uint8_t> bytes(server::kFrameHeaderBytes + 3);
  server::writeFrameHeader(h, bytes.data());
  EXPECT_EQ(bytes[0], 1);
  EXPECT_EQ(bytes[1], 1);
  EXPECT_EQ(bytes[2], 2);
  EXPECT_EQ(bytes[3], 1);
  EXPECT_EQ(bytes[4], 0x04);
  EXPECT_EQ(bytes[7], 0x01);
  EXPECT_EQ(bytes[8], 0x88);
  EXPECT_EQ(bytes[15], 0x11);
  EXPECT_EQ(bytes[16], 42);
  EXPECT_EQ(bytes[24] | bytes[25] << 8, 640);
  EXPECT_EQ(bytes[26] | bytes[27] << 8, 480);
  server::setFrameNumber(bytes, 9);
  EXPECT_EQ(bytes[4], 9);
  EXPECT_EQ(bytes[5], 0);
}

}  // namespace
}  // namespace glint::protocol
