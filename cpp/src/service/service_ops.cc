#include <unistd.h>

#include <chrono>

#include "sati/protocol/schema.h"
#include "sati/service/op_registry.h"

namespace sati::service {

void RegisterServiceOps(OpRegistry& registry, StopFlag& stop) {
  // hello reports the ops actually registered, so a client sees exactly what this core serves.
  registry.Add("hello", [&registry](const protocol::View&) {
    protocol::Value capabilities = protocol::Value::MakeArray();
    for (const auto& name : registry.Names()) capabilities.push(name);
    protocol::Value result = protocol::Value::MakeMap();
    result.set("protocol_version", protocol::Schema::Embedded().protocol_version())
        .set("core_version", SATI_CORE_VERSION)
        .set("capabilities", std::move(capabilities))
        .set("pid", static_cast<std::int64_t>(::getpid()));
    return result;
  });
  registry.Add("ping", [](const protocol::View& args) {
    const auto now = std::chrono::steady_clock::now().time_since_epoch();
    protocol::Value result = protocol::Value::MakeMap();
    result.set("core_time_ns", static_cast<std::int64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(now).count()));
    std::string_view payload;
    if (auto p = args.find("payload")) payload = p->as_bin();
    result.set("payload_bytes", static_cast<std::int64_t>(payload.size()));
    if (args.get_bool_or("echo", false)) result.set("payload", protocol::BinRef{payload.data(), payload.size()});
    return result;
  });
  registry.Add("shutdown", [&stop](const protocol::View&) {
    stop.Request();
    protocol::Value result = protocol::Value::MakeMap();
    result.set("stopping", true);
    return result;
  });
}

}  // namespace sati::service
