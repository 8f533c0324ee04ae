#include "sati/protocol/value.h"

#include <cmath>

#include <gtest/gtest.h>

#include "sati/protocol/view.h"

namespace sati::protocol {
namespace {

msgpack::object_handle Unpack(const std::string& bytes) { return msgpack::unpack(bytes.data(), bytes.size()); }

TEST(ValueTest, MapRoundTripKeepsTypesAndOrder) {
  Value dut = Value::MakeMap();
  dut.set("n", 42).set("x", 0.25).set("s", "mug").set("b", true).set("nil", nullptr);
  dut.set("v", Value::Floats({1.0, -2.0, 3.5}));
  dut.set("bin", Value::Bin{1, 2, 3});
  const auto handle = Unpack(dut.Serialize());
  const View view(&handle.get(), "result");
  EXPECT_EQ(view["n"].as_int(), 42);
  EXPECT_DOUBLE_EQ(view["x"].as_double(), 0.25);
  EXPECT_EQ(view["s"].as_str(), "mug");
  EXPECT_TRUE(view["b"].as_bool());
  EXPECT_FALSE(view.has("nil"));
  EXPECT_EQ(view["v"].as_doubles(), (std::vector<double>{1.0, -2.0, 3.5}));
  EXPECT_EQ(view["bin"].as_bin(), std::string_view("\x01\x02\x03", 3));
  ASSERT_EQ(handle.get().via.map.size, 7u);
  EXPECT_EQ(std::string(handle.get().via.map.ptr[0].key.via.str.ptr, 1), "n");
}

TEST(ValueTest, SetReplacesExistingKey) {
  Value dut = Value::MakeMap();
  dut.set("a", 1).set("a", 2);
  EXPECT_EQ(dut.as_map().size(), 1u);
  const auto handle = Unpack(dut.Serialize());
  EXPECT_EQ(View(&handle.get(), "r")["a"].as_int(), 2);
}

TEST(ValueTest, SetOnNonMapThrows) {
  Value dut(3);
  EXPECT_THROW(dut.set("a", 1), std::logic_error);
  EXPECT_THROW(dut.push(1), std::logic_error);
}

TEST(ViewTest, WrongTypeNamesThePath) {
  Value v = Value::MakeMap();
  v.set("width", "640");
  const auto handle = Unpack(v.Serialize());
  const View dut(&handle.get(), "args");
  try {
    (void)dut["width"].as_int();
    FAIL() << "expected OpError";
  } catch (const OpError& e) {
    EXPECT_EQ(e.code(), "invalid_argument");
    EXPECT_NE(std::string(e.what()).find("args.width"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("got str"), std::string::npos) << e.what();
  }
}

TEST(ViewTest, MissingFieldIsReported) {
  const auto handle = Unpack(Value::MakeMap().Serialize());
  const View dut(&handle.get(), "args");
  try {
    (void)dut["cloud"];
    FAIL() << "expected OpError";
  } catch (const OpError& e) {
    EXPECT_STREQ(e.what(), "field 'args.cloud' is required");
  }
  EXPECT_EQ(dut.get_or("missing", 1.5), 1.5);
}

TEST(ViewTest, FixedArrayChecksLength) {
  Value v = Value::MakeMap();
  v.set("p", Value::Floats({1, 2}));
  const auto handle = Unpack(v.Serialize());
  const View dut(&handle.get(), "args");
  EXPECT_THROW((void)dut["p"].as_fixed<3>(), OpError);
  EXPECT_EQ(dut["p"].as_fixed<2>()[1], 2.0);
}

}  // namespace
}  // namespace sati::protocol
