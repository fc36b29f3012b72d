// Groot2 live monitoring over ZeroMQ. See groot_server.hpp.
#include "parex/groot/groot_server.hpp"

#include <atomic>
#include <cstring>
#include <mutex>
#include <random>
#include <stdexcept>
#include <thread>
#include <zmq.hpp>
#include <zmq_addon.hpp>

namespace parex::groot {

namespace {

constexpr std::uint8_t kProtocol = 2;
constexpr std::size_t kRequestHeader = 6;

std::string tree_id() {
  std::random_device rd;
  std::string id(16, '\0');
  for (auto& c : id) c = static_cast<char>(rd() & 0xFF);
  id[6] = static_cast<char>((id[6] & 0x4F) | 0x40);  // a version-4 UUID, as BehaviorTree.CPP makes
  id[8] = static_cast<char>((id[8] & 0xBF) | 0x80);
  return id;
}

}  // namespace

struct GrootServer::Impl {
  zmq::context_t context{1};
  zmq::socket_t server{context, zmq::socket_type::rep};
  zmq::socket_t publisher{context, zmq::socket_type::pub};
  std::string xml;
  std::string id = tree_id();
  std::mutex mutex;
  std::string status;
  std::atomic<bool> stop{false};
  std::thread thread;
  int port = 0;

  void error(const char* why) {
    zmq::multipart_t reply;
    reply.addstr("error");
    reply.addstr(why);
    reply.send(server);
  }

  void serve() {
    while (!stop) {
      zmq::multipart_t request;
      try {
        if (!request.recv(server)) continue;  // the receive timeout: look at `stop` again
      } catch (const zmq::error_t&) {
        if (stop) return;
        continue;
      }
      if (request.empty()) continue;
      try {
        answer(request);
      } catch (const zmq::error_t&) {
        // a client that went away: its reply is dropped, the REP socket is ready again
      }
    }
  }

  void answer(zmq::multipart_t& request) {
    const zmq::message_t& head = request[0];
    if (head.size() != kRequestHeader) return error("wrong request header");
    std::string header(static_cast<const char*>(head.data()), kRequestHeader);
    header[0] = static_cast<char>(kProtocol);
    const char type = header[1];
    if (type == 'T' || type == 'S') {
      std::lock_guard lock(mutex);
      if (xml.empty()) return error("no tree yet: no run has started");  // Groot2 asks again
    }
    zmq::multipart_t reply;
    {
      std::lock_guard lock(mutex);
      reply.addstr(header + id);
    }
    switch (type) {
      case 'T': {
        std::lock_guard lock(mutex);
        reply.addstr(xml);
        break;
      }
      case 'S': {
        std::lock_guard lock(mutex);
        reply.addstr(status);
        break;
      }
      case 'B':
        if (request.size() != 2) return error("must be 2 parts message");
        reply.addstr(std::string(1, static_cast<char>(0x80)));  // msgpack {}: parex trees have no blackboard
        break;
      case 'D': reply.addstr("[]"); break;
      case 'A':
      case 'X': break;
      case 'r':
        if (request.size() != 2) return error("must be 2 parts message");
        break;  // recording is not offered: answered as "stop"
      case 't': reply.addstr(""); break;
      case 'I':
      case 'U':
      case 'R':
        if (request.size() != 2) return error("must be 2 parts message");
        return error("breakpoints are not supported by parex (the run is never paused)");
      default: return error("Request not recognized");
    }
    reply.send(server);
  }
};

GrootServer::GrootServer(const std::string& address, int port, std::string tree_xml) : impl_(std::make_unique<Impl>()) {
  impl_->xml = std::move(tree_xml);
  impl_->port = port;
  for (auto* s : {&impl_->server, &impl_->publisher}) {
    s->set(zmq::sockopt::linger, 0);
    s->set(zmq::sockopt::rcvtimeo, 100);
    s->set(zmq::sockopt::sndtimeo, 1000);
  }
  const std::string base = "tcp://" + address + ":";
  try {
    impl_->server.bind(base + std::to_string(port));
    impl_->publisher.bind(base + std::to_string(port + 1));
  } catch (const zmq::error_t& e) {
    throw std::runtime_error("Groot2 monitor: cannot listen on " + base + std::to_string(port) + " and " + std::to_string(port + 1) + ": " + e.what());
  }
  impl_->thread = std::thread([this] { impl_->serve(); });
}

GrootServer::~GrootServer() {
  impl_->stop = true;
  if (impl_->thread.joinable()) impl_->thread.join();
}

void GrootServer::set_status(std::string buffer) {
  std::lock_guard lock(impl_->mutex);
  impl_->status = std::move(buffer);
}

void GrootServer::set_tree(std::string tree_xml) {
  std::lock_guard lock(impl_->mutex);
  impl_->xml = std::move(tree_xml);
  impl_->id = tree_id();
  impl_->status.clear();
}

int GrootServer::port() const { return impl_->port; }

}  // namespace parex::groot
