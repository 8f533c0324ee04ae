// sati-core: the SATI core service (perception and motion planning over ZeroMQ + msgpack).

#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>

#include "sati/protocol/schema.h"
#include "sati/service/log.h"
#include "sati/service/op_registry.h"
#include "sati/service/server.h"

namespace {

constexpr const char* kUsage =
    "usage: sati-core [--endpoint ENDPOINT] [--allow-remote] [--log-level debug|info|warn|error]\n"
    "                 [--parent-pid PID] [--version] [--list-ops]\n"
    "  --endpoint     ZeroMQ endpoint to bind (default tcp://127.0.0.1:5757; ipc://PATH for a local socket)\n"
    "  --allow-remote allow binding a non-loopback address (the core has no authentication)\n"
    "  --parent-pid   exit when this process is no longer our parent (used by the Python client)\n"
    "  --list-ops     print the ops this core serves, one per line, and exit\n";

[[noreturn]] void UsageError(const std::string& message) {
  std::cerr << "sati-core: " << message << "\n" << kUsage;
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  sati::service::ServerParams params;
  bool list_ops = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) UsageError(arg + " needs a value");
      return argv[++i];
    };
    if (arg == "--endpoint") {
      params.endpoint = value();
    } else if (arg == "--allow-remote") {
      params.allow_remote = true;
    } else if (arg == "--log-level") {
      try {
        sati::service::SetLogLevel(sati::service::ParseLogLevel(value()));
      } catch (const std::invalid_argument& e) {
        UsageError(e.what());
      }
    } else if (arg == "--parent-pid") {
      const std::string v = value();
      char* end = nullptr;
      const long pid = std::strtol(v.c_str(), &end, 10);
      if (end == v.c_str() || *end != '\0' || pid <= 0) UsageError("--parent-pid needs a positive integer, got '" + v + "'");
      params.parent_pid = static_cast<int>(pid);
    } else if (arg == "--version") {
      std::cout << "sati-core " << SATI_CORE_VERSION << " (protocol "
                << sati::protocol::Schema::Embedded().protocol_version() << ")\n";
      return 0;
    } else if (arg == "--list-ops") {
      list_ops = true;
    } else if (arg == "-h" || arg == "--help") {
      std::cout << kUsage;
      return 0;
    } else {
      UsageError("unknown option '" + arg + "'");
    }
  }
  try {
    const auto& schema = sati::protocol::Schema::Embedded();
    sati::service::StopFlag stop;
    const sati::service::OpRegistry registry = sati::service::MakeCoreRegistry(stop);
    if (list_ops) {
      for (const auto& name : registry.Names()) std::cout << name << "\n";
      return 0;
    }
    sati::service::Serve(params, schema, registry, stop);
  } catch (const std::exception& e) {
    sati::service::Log(sati::service::LogLevel::kError, e.what());
    return 1;
  }
  return 0;
}
