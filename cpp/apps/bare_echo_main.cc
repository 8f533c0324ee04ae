// sati-bare-echo: a ZeroMQ ROUTER that sends every message straight back, with no protocol
// layer. It is the floor that `sati bench bridge` compares the real core against.

#include <csignal>
#include <iostream>
#include <string>
#include <vector>

#include <zmq.hpp>

namespace {
volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: sati-bare-echo ENDPOINT (loopback or ipc only)\n";
    return 2;
  }
  const std::string endpoint = argv[1];
  if (endpoint.rfind("ipc://", 0) != 0 && endpoint.rfind("tcp://127.", 0) != 0) {
    std::cerr << "sati-bare-echo: only ipc:// or tcp://127.x endpoints are allowed\n";
    return 2;
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  zmq::context_t context(1);
  zmq::socket_t socket(context, zmq::socket_type::router);
  socket.set(zmq::sockopt::linger, 0);
  socket.set(zmq::sockopt::rcvtimeo, 200);
  socket.bind(endpoint);
  std::vector<zmq::message_t> frames;
  while (!g_stop) {
    frames.clear();
    zmq::message_t first;
    try {
      if (!socket.recv(first)) continue;
    } catch (const zmq::error_t&) {
      continue;
    }
    frames.push_back(std::move(first));
    while (frames.back().more()) {
      zmq::message_t frame;
      (void)socket.recv(frame);
      frames.push_back(std::move(frame));
    }
    for (std::size_t i = 0; i < frames.size(); ++i) {
      socket.send(frames[i], i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
    }
  }
  return 0;
}
