// Decodes the golden msgpack encodings under tests/golden (written by scripts/make_golden.py
// and also decoded by the pytest suite) and checks the verdict index.json records for each.

#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "sati/protocol/envelope.h"
#include "sati/protocol/op_error.h"

namespace sati::protocol {
namespace {

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

const std::string kGoldenDir = std::string(SATI_TEST_DATA_DIR) + "/golden/";

TEST(GoldenTest, EveryRequestDecodesToItsRecordedVerdict) {
  const auto index = nlohmann::json::parse(ReadFile(kGoldenDir + "index.json"));
  int checked = 0;
  for (const auto& entry : index.at("requests")) {
    const std::string name = entry.at("file");
    const std::string bytes = ReadFile(kGoldenDir + name);
    const std::string expect = entry.at("expect");
    Request request;
    std::string code = "ok";
    std::string message;
    try {
      DecodeRequest(bytes.data(), bytes.size(), Schema::Embedded(), request);
    } catch (const OpError& e) {
      code = e.code();
      message = e.what();
    }
    EXPECT_EQ(code, expect) << name << ": " << message;
    if (entry.contains("message_contains")) {
      EXPECT_NE(message.find(entry["message_contains"].get<std::string>()), std::string::npos) << name << ": " << message;
    }
    if (code == "ok" && entry.contains("op")) EXPECT_EQ(request.op, entry["op"].get<std::string>()) << name;
    ++checked;
  }
  EXPECT_GE(checked, 10);
}

TEST(GoldenTest, RepliesDecodeAsReplyMaps) {
  const auto index = nlohmann::json::parse(ReadFile(kGoldenDir + "index.json"));
  for (const auto& entry : index.at("replies")) {
    const std::string bytes = ReadFile(kGoldenDir + entry.at("file").get<std::string>());
    const auto handle = msgpack::unpack(bytes.data(), bytes.size());
    const View reply(&handle.get(), "reply");
    EXPECT_EQ(reply["protocol"].as_int(), Schema::Embedded().protocol_version());
    EXPECT_EQ(reply["ok"].as_bool(), entry.at("ok").get<bool>());
    if (!reply["ok"].as_bool()) EXPECT_EQ(reply["error"]["code"].as_str(), entry.at("code").get<std::string>());
  }
}

}  // namespace
}  // namespace sati::protocol
