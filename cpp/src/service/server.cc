#include "sati/service/server.h"

#include <unistd.h>

#include <csignal>
#include <new>
#include <stdexcept>
#include <vector>

#include <zmq.hpp>

#include "sati/protocol/envelope.h"
#include "sati/protocol/op_error.h"
#include "sati/service/log.h"

namespace sati::service {
namespace {

volatile std::sig_atomic_t g_signal = 0;

void OnSignal(int signal) { g_signal = signal; }

std::string HostOf(const std::string& endpoint) {
  const std::string rest = endpoint.substr(6);  // after "tcp://"
  if (!rest.empty() && rest.front() == '[') return rest.substr(0, rest.find(']') + 1);
  return rest.substr(0, rest.rfind(':'));
}


}  // namespace

bool IsLocalEndpoint(const std::string& endpoint) {
  if (endpoint.rfind("ipc://", 0) == 0 || endpoint.rfind("inproc://", 0) == 0) return true;
  if (endpoint.rfind("tcp://", 0) != 0) return false;
  const std::string host = HostOf(endpoint);
  return host == "localhost" || host == "[::1]" || host.rfind("127.", 0) == 0;
}

std::string HandleFrame(const char* data, std::size_t size, const protocol::Schema& schema,
                        const OpRegistry& registry) {
  protocol::Request request;
  try {
    protocol::DecodeRequest(data, size, schema, request);
    const OpHandler* handler = registry.Find(request.op);
    if (handler == nullptr) {
      throw protocol::OpError("unknown_op", "op '" + request.op + "' is in the schema but this core does not serve it");
    }
    SATI_LOG(kDebug, "op " << request.op);
    return protocol::EncodeResult(schema, request.id, (*handler)(request.args()));
  } catch (const protocol::OpError& e) {
    SATI_LOG(kInfo, "op '" << request.op << "' failed: " << e.code() << ": " << e.what());
    return protocol::EncodeError(schema, request.id, e.code(), e.what());
  } catch (const std::bad_alloc&) {
    SATI_LOG(kError, "op '" << request.op << "' ran out of memory");
    return protocol::EncodeError(schema, request.id, "internal", "the core ran out of memory handling op '" + request.op + "'");
  } catch (const std::exception& e) {
    SATI_LOG(kError, "op '" << request.op << "' hit an internal error: " << e.what());
    return protocol::EncodeError(schema, request.id, "internal", "internal error in op '" + request.op + "': " + e.what());
  }
}

void Serve(const ServerParams& params, const protocol::Schema& schema, const OpRegistry& registry, StopFlag& stop) {
  if (!IsLocalEndpoint(params.endpoint) && !params.allow_remote) {
    throw std::runtime_error("refusing to bind non-loopback endpoint " + params.endpoint +
                             " without --allow-remote (the core has no authentication)");
  }
  zmq::context_t context(1);
  zmq::socket_t socket(context, zmq::socket_type::router);
  socket.set(zmq::sockopt::linger, 0);
  socket.set(zmq::sockopt::maxmsgsize, static_cast<int64_t>(schema.limits().max_message_bytes));
  socket.set(zmq::sockopt::sndtimeo, 1000);
  try {
    socket.bind(params.endpoint);
  } catch (const zmq::error_t& e) {
    throw std::runtime_error("cannot bind " + params.endpoint + ": " + e.what());
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  std::signal(SIGPIPE, SIG_IGN);
  SATI_LOG(kInfo, "serving protocol " << schema.protocol_version() << " on " << params.endpoint);

  std::vector<zmq::message_t> frames;
  while (!stop.requested()) {
    if (g_signal != 0) {
      SATI_LOG(kInfo, "signal " << g_signal << " received, stopping");
      break;
    }
    if (params.parent_pid > 0 && ::getppid() != params.parent_pid) {
      SATI_LOG(kWarn, "parent process " << params.parent_pid << " is gone, stopping");
      break;
    }
    zmq::pollitem_t item{socket.handle(), 0, ZMQ_POLLIN, 0};
    try {
      zmq::poll(&item, 1, std::chrono::milliseconds(params.poll_interval_ms));
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;
      throw;
    }
    if ((item.revents & ZMQ_POLLIN) == 0) continue;
    frames.clear();
    do {
      zmq::message_t frame;
      if (!socket.recv(frame, zmq::recv_flags::dontwait)) break;
      frames.push_back(std::move(frame));
    } while (frames.back().more());
    if (frames.size() < 2) {
      SATI_LOG(kWarn, "dropping a message without routing envelope");
      continue;
    }
    const zmq::message_t& body = frames.back();
    // The reply string is handed to ZeroMQ without a copy; it frees it once sent.
    auto* reply = new std::string(HandleFrame(static_cast<const char*>(body.data()), body.size(), schema, registry));
    zmq::message_t reply_frame(
        reply->data(), reply->size(), [](void*, void* hint) { delete static_cast<std::string*>(hint); }, reply);
    for (std::size_t i = 0; i + 1 < frames.size(); ++i) socket.send(frames[i], zmq::send_flags::sndmore);
    if (!socket.send(reply_frame, zmq::send_flags::none)) SATI_LOG(kWarn, "reply could not be sent (client gone?)");
  }
  SATI_LOG(kInfo, "stopped");
}

}  // namespace sati::service
