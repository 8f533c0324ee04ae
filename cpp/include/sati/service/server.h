#pragma once
/// \file
/// The ZeroMQ ROUTER loop of sati-core.

#include <string>

#include "sati/protocol/schema.h"
#include "sati/service/op_registry.h"

namespace sati::service {

struct ServerParams {
  /// ZeroMQ endpoint to bind, e.g. "ipc:///run/user/1000/sati-x/core.sock" or
  /// "tcp://127.0.0.1:5757".
  std::string endpoint = "tcp://127.0.0.1:5757";
  /// Allow binding a non-loopback TCP address.
  bool allow_remote = false;
  /// Exit when the parent process (this pid) is gone; 0 disables the check.
  int parent_pid = 0;
  /// How often the loop wakes to check signals and the parent, in milliseconds.
  int poll_interval_ms = 200;
};

/// True when endpoint is ipc://, inproc://, or tcp:// on a loopback address
/// (127.0.0.0/8, localhost, [::1]).
bool IsLocalEndpoint(const std::string& endpoint);

/// Serves requests until the stop flag is set (shutdown op, SIGINT/SIGTERM, parent gone).
/// Never returns early on bad input: every request gets a reply.
/// \throws std::runtime_error if the endpoint cannot be bound or is remote without
///   allow_remote.
void Serve(const ServerParams& params, const protocol::Schema& schema, const OpRegistry& registry,
           StopFlag& stop);

/// Handles one request frame and returns the reply frame (the loop's core, without sockets).
std::string HandleFrame(const char* data, std::size_t size, const protocol::Schema& schema,
                        const OpRegistry& registry);

}  // namespace sati::service
