#include "sati/service/op_registry.h"

#include <gtest/gtest.h>

#include "sati/protocol/schema.h"
#include "sati/protocol/view.h"
#include "sati/service/server.h"

namespace sati::service {
namespace {

using protocol::Value;
using protocol::View;

struct Reply {
  msgpack::object_handle handle;
  View view() const { return View(&handle.get(), "reply"); }
};

Reply Call(const OpRegistry& registry, const std::string& frame) {
  const std::string bytes = HandleFrame(frame.data(), frame.size(), protocol::Schema::Embedded(), registry);
  Reply reply;
  reply.handle = msgpack::unpack(bytes.data(), bytes.size());
  return reply;
}

std::string Request(const std::string& op, Value args = Value::MakeMap(), Value id = Value(7)) {
  Value v = Value::MakeMap();
  v.set("protocol", protocol::Schema::Embedded().protocol_version()).set("id", id).set("op", op).set("args", args);
  return v.Serialize();
}

TEST(OpRegistryTest, CoreServesExactlyTheSchemaOps) {
  StopFlag stop;
  const OpRegistry dut = MakeCoreRegistry(stop);
  EXPECT_EQ(dut.Names(), protocol::Schema::Embedded().OpNames())
      << "an op exists on one side only: the C++ registry and python/sati/protocol/ops/*.json differ";
}

TEST(OpRegistryTest, DuplicateRegistrationThrows) {
  OpRegistry dut;
  dut.Add("x", [](const View&) { return Value(); });
  EXPECT_THROW(dut.Add("x", [](const View&) { return Value(); }), std::logic_error);
}

TEST(HandleFrameTest, HelloListsCapabilities) {
  StopFlag stop;
  const OpRegistry registry = MakeCoreRegistry(stop);
  const Reply reply = Call(registry, Request("hello"));
  ASSERT_TRUE(reply.view()["ok"].as_bool());
  EXPECT_EQ(reply.view()["id"].as_int(), 7);
  EXPECT_EQ(reply.view()["result"]["capabilities"].size(), registry.Names().size());
}

TEST(HandleFrameTest, PingEchoesPayload) {
  StopFlag stop;
  const OpRegistry registry = MakeCoreRegistry(stop);
  Value args = Value::MakeMap();
  args.set("payload", Value::Bin(1000, 9)).set("echo", true);
  const Reply reply = Call(registry, Request("ping", args, Value("abc")));
  ASSERT_TRUE(reply.view()["ok"].as_bool());
  EXPECT_EQ(reply.view()["id"].as_str(), "abc");
  EXPECT_EQ(reply.view()["result"]["payload_bytes"].as_int(), 1000);
  EXPECT_EQ(reply.view()["result"]["payload"].as_bin(), std::string(1000, '\x09'));
}

TEST(HandleFrameTest, BadInputGetsAnErrorReplyNamingTheProblem) {
  StopFlag stop;
  const OpRegistry registry = MakeCoreRegistry(stop);
  struct Case {
    std::string frame;
    std::string code;
    std::string message_part;
  };
  Value wrong_type = Value::MakeMap();
  wrong_type.set("echo", "yes");
  Value old_version = Value::MakeMap();
  old_version.set("protocol", 0).set("id", 1).set("op", "ping");
  const std::vector<Case> cases = {
      {"\xc1", "malformed", "not valid msgpack"},
      {std::string("\x92\x01", 2), "malformed", "not valid msgpack"},
      {Value(5).Serialize(), "bad_request", "must be a map"},
      {Request("fly"), "unknown_op", "unknown op 'fly'"},
      {Request("ping", wrong_type), "invalid_argument", "args.echo"},
      {old_version.Serialize(), "version_mismatch", "protocol 0"},
  };
  for (const auto& c : cases) {
    const Reply reply = Call(registry, c.frame);
    EXPECT_FALSE(reply.view()["ok"].as_bool());
    EXPECT_EQ(reply.view()["error"]["code"].as_str(), c.code);
    EXPECT_NE(std::string(reply.view()["error"]["message"].as_str()).find(c.message_part), std::string::npos)
        << reply.view()["error"]["message"].as_str();
  }
}

TEST(HandleFrameTest, ShutdownSetsTheStopFlag) {
  StopFlag stop;
  const OpRegistry registry = MakeCoreRegistry(stop);
  EXPECT_TRUE(Call(registry, Request("shutdown")).view()["ok"].as_bool());
  EXPECT_TRUE(stop.requested());
}

TEST(IsLocalEndpointTest, OnlyLoopbackAndIpcAreLocal) {
  EXPECT_TRUE(IsLocalEndpoint("ipc:///tmp/x.sock"));
  EXPECT_TRUE(IsLocalEndpoint("tcp://127.0.0.1:5757"));
  EXPECT_TRUE(IsLocalEndpoint("tcp://localhost:5757"));
  EXPECT_TRUE(IsLocalEndpoint("tcp://[::1]:5757"));
  EXPECT_FALSE(IsLocalEndpoint("tcp://0.0.0.0:5757"));
  EXPECT_FALSE(IsLocalEndpoint("tcp://*:5757"));
  EXPECT_FALSE(IsLocalEndpoint("tcp://192.168.1.2:5757"));
}

}  // namespace
}  // namespace sati::service
