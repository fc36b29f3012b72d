// Test helper process for the bus tests: writes every sample of tests/support/wire_samples.hpp,
// or holds an agent-info instance alive until it is killed. Prints one line per milestone.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <string>
#include <thread>

#include "parex/bus/bus.hpp"
#include "wire_samples.hpp"

using namespace parex;
using namespace std::chrono_literals;

namespace {

template <class T>
bool wait_matched(bus::Writer<T>& w, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (w.matched_readers() < 1) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

template <class T>
bool publish(bus::Writer<T>& w, const std::vector<T>& samples) {
  for (const auto& s : samples) w.write(s);
  return w.wait_for_acks(10s);
}

std::string read_stdin_line() {
  std::string line;
  char c;
  while (read(STDIN_FILENO, &c, 1) == 1 && c != '\n') line += c;
  return line;
}

void block_until_stdin_closes() {
  char c;
  while (read(STDIN_FILENO, &c, 1) > 0) {
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::cerr << "usage: bus_probe write-all|hold-agent VENDOR DOMAIN [LEASE_MS AGENT_ID]\n";
    return 2;
  }
  const std::string mode = argv[1];
  bus::BusOptions options;
  options.domain_id = std::stoi(argv[3]);
  if (mode == "hold-agent" && argc >= 6) options.lease = std::chrono::milliseconds(std::stoi(argv[4]));
  auto b = bus::make_bus(bus::parse_vendor(argv[2]), options);

  if (mode == "write-all") {
    // Volatile topics: a sample written before the *reader* has matched this writer is lost
    // (writer-side matching comes first). So: match, say so, and write only on "go".
    auto w1 = b->writer<bus::Call>();
    auto w2 = b->writer<bus::Bid>();
    auto w3 = b->writer<bus::ActionStatus>();
    auto w4 = b->writer<bus::AgentInfo>();
    auto w5 = b->writer<bus::PlanStatus>();
    if (!(wait_matched(*w1, 20s) && wait_matched(*w2, 20s) && wait_matched(*w3, 20s) &&
          wait_matched(*w4, 20s) && wait_matched(*w5, 20s))) {
      std::cout << "no-reader" << std::endl;
      return 1;
    }
    std::cout << "matched" << std::endl;
    // Sentinels every 50 ms until the reader says "go" (see wire_samples.hpp).
    std::atomic<bool> go{false};
    std::thread sentinels([&] {
      while (!go) {
        w1->write(test::sentinel(bus::Tag<bus::Call>{}));
        w2->write(test::sentinel(bus::Tag<bus::Bid>{}));
        w3->write(test::sentinel(bus::Tag<bus::ActionStatus>{}));
        w4->write(test::sentinel(bus::Tag<bus::AgentInfo>{}));
        w5->write(test::sentinel(bus::Tag<bus::PlanStatus>{}));
        std::this_thread::sleep_for(50ms);
      }
    });
    const bool told = read_stdin_line() == "go";
    go = true;
    sentinels.join();
    if (!told) return 1;
    const bool ok = publish(*w1, test::sample_calls()) && publish(*w2, test::sample_bids()) &&
                    publish(*w3, test::sample_statuses()) && publish(*w4, test::sample_agents()) &&
                    publish(*w5, test::sample_plans());
    std::cout << (ok ? "written" : "no-reader") << std::endl;
    block_until_stdin_closes();
    return ok ? 0 : 1;
  }
  if (mode == "hold-agent" && argc >= 6) {
    auto w = b->writer<bus::AgentInfo>();
    bus::AgentInfo info{argv[5], {{"move", {"*", "*", "*"}}}, bus::AgentState::idle, "", -1};
    if (!wait_matched(*w, 20s)) {
      std::cout << "no-reader" << std::endl;
      return 1;
    }
    w->write(info);
    w->wait_for_acks(10s);
    std::cout << "ready" << std::endl;
    block_until_stdin_closes();
    return 0;
  }
  std::cerr << "bus_probe: unknown mode " << mode << "\n";
  return 2;
}
