#include "sati/protocol/validator.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "sati/protocol/op_error.h"
#include "sati/protocol/value.h"

namespace sati::protocol {
namespace {

const nlohmann::json kFields = nlohmann::json::parse(R"({
  "width": {"type": "int", "min": 1, "max": 4096},
  "scale": {"type": "float", "required": false},
  "mode": {"type": "str", "enum": ["fast", "exact"], "required": false},
  "position": {"type": "array", "len": 3, "items": {"type": "float"}, "required": false},
  "ids": {"type": "array", "max_len": 4, "items": {"type": "int"}, "required": false},
  "pose": {"type": "map", "required": false, "fields": {"x": {"type": "float"}}}
})");

std::string MessageFor(const Value& args) {
  const std::string bytes = args.Serialize();
  const auto handle = msgpack::unpack(bytes.data(), bytes.size());
  try {
    ValidateFields(kFields, handle.get(), "args", Limits{});
  } catch (const OpError& e) {
    EXPECT_EQ(e.code(), "invalid_argument");
    return e.what();
  }
  return "";
}

Value Args() {
  Value v = Value::MakeMap();
  v.set("width", 640);
  return v;
}

TEST(ValidatorTest, AcceptsAValidMap) {
  Value v = Args();
  v.set("scale", 2).set("mode", "fast").set("position", Value::Floats({0, 1, 2}));
  EXPECT_EQ(MessageFor(v), "");
}

TEST(ValidatorTest, NamesTheMissingField) {
  EXPECT_EQ(MessageFor(Value::MakeMap()), "field 'args.width' is required");
}

TEST(ValidatorTest, RefusesUnknownFields) {
  Value v = Args();
  v.set("widht", 3);
  EXPECT_EQ(MessageFor(v), "field 'args.widht' is not a known field");
}

TEST(ValidatorTest, RefusesWrongTypes) {
  Value v = Value::MakeMap();
  v.set("width", "640");
  EXPECT_EQ(MessageFor(v), "field 'args.width' must be an int, got str");
  Value w = Args();
  w.set("scale", "big");
  EXPECT_EQ(MessageFor(w), "field 'args.scale' must be a number, got str");
}

TEST(ValidatorTest, RefusesNonFiniteNumbers) {
  for (double bad : {std::nan(""), std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()}) {
    Value v = Args();
    v.set("position", Value::Floats({0, bad, 2}));
    EXPECT_NE(MessageFor(v).find("field 'args.position[1]' must be finite"), std::string::npos) << MessageFor(v);
  }
}

TEST(ValidatorTest, RefusesOutOfRangeAndEnum) {
  Value v = Value::MakeMap();
  v.set("width", 0);
  EXPECT_NE(MessageFor(v).find("must be >= 1"), std::string::npos);
  Value w = Args();
  w.set("mode", "slow");
  EXPECT_EQ(MessageFor(w), "field 'args.mode' must be one of [\"fast\",\"exact\"], got \"slow\"");
}

TEST(ValidatorTest, RefusesOversizedAndWrongLengthArrays) {
  Value v = Args();
  Value ids = Value::MakeArray();
  for (int i = 0; i < 5; ++i) ids.push(i);
  v.set("ids", ids);
  EXPECT_NE(MessageFor(v).find("args.ids' is too large: 5 elements, at most 4"), std::string::npos) << MessageFor(v);
  Value w = Args();
  w.set("position", Value::Floats({1, 2}));
  EXPECT_EQ(MessageFor(w), "field 'args.position' must have exactly 3 elements, got 2");
}

TEST(ValidatorTest, ChecksNestedMaps) {
  Value v = Args();
  Value pose = Value::MakeMap();
  pose.set("x", "left");
  v.set("pose", pose);
  EXPECT_EQ(MessageFor(v), "field 'args.pose.x' must be a number, got str");
}

TEST(ValidatorTest, NilForAnOptionalFieldMeansAbsent) {
  Value v = Args();
  v.set("scale", nullptr);
  EXPECT_EQ(MessageFor(v), "");
}


TEST(Utf8Test, TellsWellFormedFromMalformed) {
  EXPECT_TRUE(IsValidUtf8("plain ascii"));
  EXPECT_TRUE(IsValidUtf8("gr\xc3\xbcn \xe2\x82\xac \xf0\x9f\x98\x80"));
  EXPECT_FALSE(IsValidUtf8("\xff"));
  EXPECT_FALSE(IsValidUtf8("\xc3"));              // truncated
  EXPECT_FALSE(IsValidUtf8("\xc0\xaf"));          // overlong
  EXPECT_FALSE(IsValidUtf8("\xed\xa0\x80"));      // a UTF-16 surrogate
  EXPECT_FALSE(IsValidUtf8("\xf4\x90\x80\x80"));  // beyond U+10FFFF
}

TEST(Utf8Test, PrintableFormEscapesOnlyTheBadBytes) {
  EXPECT_EQ(PrintableUtf8("a\xff" "b\xc3\xbc"), "a\\xffb\xc3\xbc");
  EXPECT_TRUE(IsValidUtf8(PrintableUtf8("\xc3\x28\xa0\xa1\xe2\x28\xa1")));
}

TEST(ValidatorTest, AFieldNameThatIsNotUtf8IsRefusedInValidUtf8) {
  Value v = Args();
  v.set("wid\xffth", 3);
  const std::string message = MessageFor(v);
  EXPECT_EQ(message, "field 'args.wid\\xffth' has a name that is not valid UTF-8");
  EXPECT_TRUE(IsValidUtf8(message));
}

TEST(ValidatorTest, AStringThatIsNotUtf8IsRefused) {
  Value v = Args();
  v.set("mode", "fa\xfest");
  EXPECT_EQ(MessageFor(v), "field 'args.mode' is not valid UTF-8");
}

}  // namespace
}  // namespace sati::protocol
