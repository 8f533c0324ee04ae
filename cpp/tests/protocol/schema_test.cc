#include "sati/protocol/schema.h"

#include <gtest/gtest.h>

namespace sati::protocol {
namespace {

TEST(SchemaTest, EmbeddedSchemaParses) {
  const Schema& dut = Schema::Embedded();
  EXPECT_EQ(dut.protocol_version(), 1);
  EXPECT_NE(dut.FindOp("hello"), nullptr);
  EXPECT_NE(dut.FindOp("ping"), nullptr);
  EXPECT_EQ(dut.FindOp("no_such_op"), nullptr);
  EXPECT_TRUE(dut.IsErrorCode("invalid_argument"));
  EXPECT_FALSE(dut.IsErrorCode("made_up"));
}

TEST(SchemaTest, EveryOpErrorCodeIsDeclared) {
  const Schema& dut = Schema::Embedded();
  for (const auto& name : dut.OpNames()) {
    for (const auto& code : dut.FindOp(name)->errors) {
      EXPECT_TRUE(dut.IsErrorCode(code)) << "op " << name << " lists undeclared error code " << code;
    }
  }
}

TEST(SchemaTest, DuplicateOpsAreRefused) {
  const std::string protocol = R"({"protocol_version": 1, "request": {}, "errors": {},
    "limits": {"max_message_bytes": 10, "default_max_array_len": 1, "default_max_str_len": 1, "max_depth": 2}})";
  const std::string a = R"({"module": "a", "ops": {"x": {}}})";
  try {
    (void)Schema::Parse({{"protocol.json", protocol}, {"a.json", a}, {"b.json", a}});
    FAIL() << "expected a duplicate-op error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("op 'x' is defined twice"), std::string::npos) << e.what();
  }
}

TEST(SchemaTest, MalformedJsonNamesTheFile) {
  try {
    (void)Schema::Parse({{"protocol.json", "{"}});
    FAIL() << "expected a parse error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("protocol.json is not valid JSON"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sati::protocol
