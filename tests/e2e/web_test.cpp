// parex-spy --web during a SciRoc run on processes: the page, loaded in headless chromium,
// shows the agents and RUNNING / SUCCEEDED steps as the run goes and every step SUCCEEDED at the
// end, with no script error; the event stream sends snapshots; a bad request gets a 4xx and
// the spy keeps serving. Screenshots go to the build folder.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <regex>

#include "browser.hpp"
#include "domains.hpp"
#include "e2e_support.hpp"

using namespace parex;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

using test::kBin;
using test::kSciRoc;

// One plain HTTP/1.1 exchange: what came back within `wait` (or until `enough` is seen).
std::string http(int port, const std::string& request, std::chrono::milliseconds wait, const std::string& enough = "") {
  int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  std::string out;
  if (::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) {
    ::send(s, request.data(), request.size(), 0);
    timeval tv{0, 200000};
    ::setsockopt(s, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    const auto until = std::chrono::steady_clock::now() + wait;
    char buf[8192];
    while (std::chrono::steady_clock::now() < until) {
      const auto n = ::recv(s, buf, sizeof buf, 0);
      if (n == 0) break;
      if (n > 0) out.append(buf, static_cast<std::size_t>(n));
      if (!enough.empty() && out.find(enough) != std::string::npos) break;
    }
  }
  ::close(s);
  return out;
}

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

TEST(WebView, ShowsTheFleetAndTheRunAsItGoes) {
  if (test::chromium().empty()) GTEST_SKIP() << "no chromium here (scripts/setup installs Debian's chromium): the page is not loaded in a browser";
  const int d = test::domain::id();
  const int port = test::free_tcp_port();
  const fs::path shots = fs::path(PAREX_BIN_DIR) / ".." / "screenshots";
  fs::create_directories(shots);
  const auto domain = (kSciRoc / "domain.pddl").string(), problem = (kSciRoc / "problem-3.pddl").string(), plan = (kSciRoc / "plan-3.plan").string();
  test::ChildProcess spy(kBin + "/parex-spy", {"--dds", "cyclonedds", "--domain-id", std::to_string(d), "--web", "127.0.0.1:" + std::to_string(port),
                                               "--period", "0.2", "--plan", domain, problem, plan});
  ASSERT_TRUE(spy.wait_for_line("parex-spy: the live view is at http://127.0.0.1:" + std::to_string(port) + "/", 30s));
  auto agents = test::sciroc_agents("cyclonedds", d, 0.25, {"--durations", "fixed"});
  const fs::path trace = fs::temp_directory_path() / ("parex-web-" + std::to_string(::getpid()) + ".jsonl");
  test::ChildProcess exec(kBin + "/parex-executor", {domain, problem, plan, "--dds", "cyclonedds", "--domain-id", std::to_string(d), "--time-scale",
                                                     "0.25", "--wait-agents", "4", "--agent-timeout", "30", "--trace", trace.string(), "-q"});
  // Mid-run: some step has ended, the run is not over.
  ASSERT_TRUE(test::wait_for_trace_event(trace, "end", 60s));
  const std::string url = "http://127.0.0.1:" + std::to_string(port) + "/?once";
  const auto live = test::browse(url, shots / "live.png");
  EXPECT_EQ(live.console.find("Uncaught"), std::string::npos) << live.console;
  for (const char* a : {"robot1", "robot2", "robot3", "diners"}) EXPECT_NE(live.dom.find(std::string("data-key=\"") + a + "\""), std::string::npos) << a;
  EXPECT_GE(count(live.dom, "class=\"st-SUCCEEDED\""), 1) << live.dom.substr(0, 2000);
  EXPECT_NE(live.dom.find("data-updates=\"1\""), std::string::npos);

  // The stream: snapshots, one after another.
  const std::string events = http(port, "GET /events HTTP/1.1\r\nHost: localhost\r\n\r\n", 5s, "\n\ndata: ");
  EXPECT_NE(events.find("text/event-stream"), std::string::npos) << events.substr(0, 300);
  EXPECT_GE(count(events, "data: {\"agents\""), 2) << events.substr(0, 300);
  // Read-only, and bad requests are told so.
  EXPECT_NE(http(port, "GET /nothing-here HTTP/1.1\r\nHost: localhost\r\n\r\n", 3s, "\r\n\r\n").find("HTTP/1.1 404"), std::string::npos);
  EXPECT_NE(http(port, "POST /api/snapshot HTTP/1.1\r\nHost: localhost\r\nContent-Length: 2\r\n\r\n{}", 3s, "\r\n\r\n").find("HTTP/1.1 4"),
            std::string::npos);
  EXPECT_NE(http(port, "\x01\x02garbage\r\n\r\n", 3s, "\r\n\r\n").find("HTTP/1.1 4"), std::string::npos);

  ASSERT_EQ(exec.wait_exit(60s).value_or(-1), 0);
  const auto end = test::browse(url);
  EXPECT_EQ(count(end.dom, "class=\"st-SUCCEEDED\""), 26 + 1) << end.dom.substr(0, 2000);  // the steps, and the run
  EXPECT_EQ(end.dom.find("class=\"st-FAILED\""), std::string::npos);
  EXPECT_NE(end.dom.find("class=\"node-2\""), std::string::npos);  // the tree: nodes SUCCESS
  ::kill(spy.pid(), SIGTERM);
  EXPECT_EQ(spy.wait_exit(20s).value_or(-1), 0);
  fs::remove(trace);
}
