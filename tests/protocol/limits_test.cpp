// The limits table (protocol/limits.h) is the rule core's validation and the codec apply: a
// bound the table names from core is core's own, and the one it cannot name (core's private
// kMaxNameLength) is checked here at its edge.
#include "glint/protocol/limits.h"

#include <gtest/gtest.h>

#include <string>

#include <nlohmann/json.hpp>

#include "glint/core/examples.h"
#include "glint/core/validate.h"
#include "glint/protocol/codec.h"
#include "glint/protocol/messages.h"

namespace glint::protocol {
namespace {

TEST(LimitsTable, ANameIsAtMostTheTablesBytesAsCoreValidatesIt) {
  Document doc = makeDefaultDocument();
  doc.name = std::string(limits::kMaxNameBytes, 'n');
  doc.highlight.configs[0].name = std::string(limits::kMaxNameBytes, 'c');
  EXPECT_TRUE(validateDocument(doc).empty());
  doc.name += "n";
  doc.highlight.configs[0].name += "c";
  const std::vector<Problem> problems = validateDocument(doc);
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_EQ(problems[0].pointer, "/name");
  EXPECT_EQ(problems[1].pointer, "/highlight/configs/0/name");
  EXPECT_NE(problems[0].message.find(std::to_string(limits::kMaxNameBytes) + " bytes"),
            std::string::npos)
      << problems[0].message;
}

TEST(LimitsTable, TheCodecsBoundsAreTheTables) {
  EXPECT_EQ(kMaxFrameSide, limits::kMaxFrameSide);
  EXPECT_EQ(kMinFrameSide, limits::kMinFrameSide);
  EXPECT_EQ(kMaxClientName, limits::kMaxDisplayNameBytes);
  // A view one pixel over the frame side is refused by the decoder, at the table's value.
  nlohmann::json view = nlohmann::json::object();
  view["type"] = "view";
  view["views"] = nlohmann::json::array({"model"});
  view["height"] = 64;
  view["width"] = limits::kMaxFrameSide + 1;
  auto decoded = decodeClientMessage(view);
  ASSERT_TRUE(std::holds_alternative<MessageError>(decoded));
  EXPECT_EQ(std::get<MessageError>(decoded).problems.front().pointer, "/width");
  view["width"] = limits::kMaxFrameSide;
  auto fits = decodeClientMessage(view);
  EXPECT_TRUE(std::holds_alternative<ClientMessage>(fits));
}

}  // namespace
}  // namespace glint::protocol
