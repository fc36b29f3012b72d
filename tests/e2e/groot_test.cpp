// Groot2 monitoring, tested with a client written from BehaviorTree.CPP's protocol
// (groot2_protocol.h, groot2_publisher.cpp): during a SciRoc run on processes it gets the tree
// (every action unit present, each node with a unique _uid) and statuses that only move
// forward and end SUCCESS; garbage and requests parex does not serve are answered with
// BehaviorTree.CPP's error replies, and the run goes on. And the .btlog of a run, read back by
// a reader written from FileLogger2: its transitions are the trace's.
#include <gtest/gtest.h>
#include <tinyxml2.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "domains.hpp"
#include "parex/pddl/loader.hpp"
#include "e2e_support.hpp"

using namespace parex;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

using test::kBin;
using test::kSciRoc;

struct Groot2Client {
  zmq::context_t context{1};
  zmq::socket_t socket{context, zmq::socket_type::req};
  std::uint32_t next_id = 0x1000;

  explicit Groot2Client(int port) {
    socket.set(zmq::sockopt::linger, 0);
    socket.set(zmq::sockopt::rcvtimeo, 3000);
    socket.set(zmq::sockopt::req_relaxed, 1);
    socket.set(zmq::sockopt::req_correlate, 1);
    socket.connect("tcp://127.0.0.1:" + std::to_string(port));
  }
  // The request header: protocol 2, the type, a uint32 id (little-endian).
  static std::string header(char type, std::uint32_t id) {
    std::string h(6, '\0');
    h[0] = 2;
    h[1] = type;
    std::memcpy(&h[2], &id, 4);
    return h;
  }
  std::vector<std::string> ask(const std::vector<std::string>& frames) {
    zmq::multipart_t m;
    for (const auto& f : frames) m.addstr(f);
    m.send(socket);
    zmq::multipart_t reply;
    if (!reply.recv(socket)) return {};
    std::vector<std::string> out;
    while (!reply.empty()) out.push_back(reply.popstr());
    return out;
  }
  std::vector<std::string> request(char type, std::vector<std::string> extra = {}) {
    std::vector<std::string> frames{header(type, ++next_id)};
    frames.insert(frames.end(), extra.begin(), extra.end());
    return ask(frames);
  }
};

// uid -> step of every ExecuteAction, and the count of each element type, from the tree XML.
struct TreeFacts {
  std::map<int, int> execute_step;  // uid -> step
  std::set<int> uids;
  int nodes = 0, singletons = 0;
  bool uids_unique = true;
};
TreeFacts read_tree(const std::string& xml) {
  TreeFacts t;
  tinyxml2::XMLDocument doc;
  EXPECT_EQ(doc.Parse(xml.c_str()), tinyxml2::XML_SUCCESS) << "the tree: '" << xml << "'";
  const auto* root = doc.FirstChildElement("root");
  const auto* bt = root ? root->FirstChildElement("BehaviorTree") : nullptr;
  EXPECT_TRUE(bt) << "no <root><BehaviorTree>";
  if (!bt) return t;
  std::vector<const tinyxml2::XMLElement*> todo{bt->FirstChildElement()};
  while (!todo.empty()) {
    const auto* e = todo.back();
    todo.pop_back();
    if (!e) continue;
    ++t.nodes;
    const int uid = e->IntAttribute("_uid", -1);
    EXPECT_GT(uid, 0) << e->Name() << " has no _uid";
    t.uids_unique = t.uids.insert(uid).second && t.uids_unique;
    if (std::string(e->Name()) == "Singleton") ++t.singletons;
    if (std::string(e->Name()) == "ExecuteAction") t.execute_step[uid] = e->IntAttribute("step", -1);
    todo.push_back(e->NextSiblingElement());
    todo.push_back(e->FirstChildElement());
  }
  return t;
}

int rank(int status) { return status == 0 ? 0 : status == 1 ? 1 : status >= 10 ? -1 : 2; }  // idle, running, ended

}  // namespace

TEST(Groot2, AClientSeesTheTreeAndStatusesMovingForwardToSuccess) {
  const int d = test::domain::id();
  const int port = test::free_tcp_port(true);
  ASSERT_GT(port, 0);
  auto agents = test::sciroc_agents("cyclonedds", d, 0.1, {"--durations", "fixed"});
  test::ChildProcess exec(kBin + "/parex-executor",
                          {(kSciRoc / "domain.pddl").string(), (kSciRoc / "problem-3.pddl").string(), (kSciRoc / "plan-3.plan").string(), "--dds",
                           "cyclonedds", "--domain-id", std::to_string(d), "--time-scale", "0.1", "--wait-agents", "4", "--agent-timeout", "30",
                           "--groot", std::to_string(port), "--groot-linger", "2"});
  Groot2Client client(port);
  std::vector<std::string> tree = client.request('T');
  ASSERT_EQ(tree.size(), 2u) << "no FULLTREE reply";
  ASSERT_EQ(tree[0].size(), 22u);  // the header echoed and the tree's 16-byte id
  EXPECT_EQ(tree[0][0], 2);
  EXPECT_EQ(tree[0][1], 'T');
  const TreeFacts facts = read_tree(tree[1]);
  EXPECT_EQ(facts.singletons, 26);  // every action unit of the plan
  EXPECT_EQ(facts.execute_step.size(), 26u);
  EXPECT_TRUE(facts.uids_unique);
  EXPECT_EQ(*facts.uids.begin(), 1);
  EXPECT_EQ(*facts.uids.rbegin(), facts.nodes);

  // Garbage and what parex does not serve: answered, the run unharmed.
  EXPECT_EQ(client.ask({"hello"}), (std::vector<std::string>{"error", "wrong request header"}));
  EXPECT_EQ(client.request('Z'), (std::vector<std::string>{"error", "Request not recognized"}));
  const auto bb = client.request('B', {"plan"});
  ASSERT_EQ(bb.size(), 2u);
  EXPECT_EQ(bb[1], std::string(1, static_cast<char>(0x80)));  // msgpack {}
  const auto hook = client.request('I', {R"({"uid":3,"enabled":true,"mode":0,"once":false,"desired_status":"SUCCESS","position":0})"});
  ASSERT_EQ(hook.size(), 2u);
  EXPECT_EQ(hook[0], "error");

  // Statuses: 3 bytes a node; each only moves forward; the run ends with every action done.
  std::map<int, int> last;
  bool root_succeeded = false;
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (!root_succeeded && std::chrono::steady_clock::now() < deadline) {
    const auto st = client.request('S');
    if (st.size() != 2) break;  // the executor has gone
    ASSERT_EQ(st[1].size(), 3u * static_cast<std::size_t>(facts.nodes));
    for (std::size_t i = 0; i + 2 < st[1].size(); i += 3) {
      const int uid = static_cast<unsigned char>(st[1][i]) | (static_cast<unsigned char>(st[1][i + 1]) << 8);
      const int status = static_cast<unsigned char>(st[1][i + 2]);
      EXPECT_NE(status, 3) << "uid " << uid << " FAILED";
      EXPECT_GE(rank(status), rank(last[uid])) << "uid " << uid << " went from " << last[uid] << " to " << status;
      last[uid] = status;
      if (uid == 1 && status == 2) root_succeeded = true;
    }
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_TRUE(root_succeeded);
  for (const auto& [uid, step] : facts.execute_step) EXPECT_EQ(last[uid], 2) << "step " << step << "'s ExecuteAction";
  EXPECT_EQ(exec.wait_exit(30s).value_or(-1), 0);
}

TEST(Groot2, TheBtlogOfARunHoldsItsTreeAndTheTracesTransitions) {
  const fs::path btlog = fs::temp_directory_path() / ("parex-groot-" + std::to_string(::getpid()) + ".btlog");
  const fs::path trace = fs::temp_directory_path() / ("parex-groot-" + std::to_string(::getpid()) + ".jsonl");
  test::ChildProcess exec(kBin + "/parex-executor", {"--sim", (kSciRoc / "domain.pddl").string(), (kSciRoc / "problem-3.pddl").string(),
                                                      (kSciRoc / "plan-3.plan").string(), "--btlog", btlog.string(), "--trace", trace.string(), "-q"});
  ASSERT_EQ(exec.wait_exit(60s).value_or(-1), 0);
  std::ifstream in(btlog, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 31u);
  EXPECT_EQ(bytes.substr(0, 18), "BTCPP4-FileLogger2");
  EXPECT_EQ(bytes[18], 1);
  std::uint32_t n = 0;
  std::memcpy(&n, &bytes[19], 4);
  const TreeFacts facts = read_tree(bytes.substr(23, n));
  std::int64_t first = 0;
  std::memcpy(&first, &bytes[23 + n], 8);
  EXPECT_GT(first, 1'600'000'000'000'000);  // µs since the epoch
  const std::size_t records = 23 + n + 8;
  ASSERT_EQ((bytes.size() - records) % 9, 0u);
  std::map<int, std::vector<std::pair<double, int>>> by_step;  // ExecuteAction transitions per step
  double previous = 0;
  for (std::size_t i = records; i < bytes.size(); i += 9) {
    std::uint64_t us = 0;
    std::memcpy(&us, &bytes[i], 6);
    std::uint16_t uid = 0;
    std::memcpy(&uid, &bytes[i + 6], 2);
    const int status = static_cast<unsigned char>(bytes[i + 8]);
    EXPECT_GE(us / 1e6, previous - 1e-9);
    previous = us / 1e6;
    EXPECT_TRUE(facts.uids.count(uid)) << uid;
    if (auto it = facts.execute_step.find(uid); it != facts.execute_step.end()) by_step[it->second].emplace_back(us / 1e6, status);
  }
  // Virtual time: 1 plan s = 1 s of the log. Each step RUNNING at its START, SUCCESS at its done.
  std::map<int, double> started, done;
  for (const auto& r : bt::read_trace(trace.string())) {
    if (r.event == "start") started[r.step] = r.t;
    if (r.event == "done") done[r.step] = r.t;
  }
  ASSERT_EQ(by_step.size(), 26u);
  for (const auto& [step, transitions] : by_step) {
    ASSERT_EQ(transitions.size(), 2u) << "step " << step;
    EXPECT_EQ(transitions[0].second, 1);
    EXPECT_NEAR(transitions[0].first, started[step], 1e-3) << "step " << step;
    EXPECT_EQ(transitions[1].second, 2);
    EXPECT_NEAR(transitions[1].first, done[step], 1e-3) << "step " << step;
  }
  fs::remove(btlog);
  fs::remove(trace);
}

TEST(Groot2, TheDaemonShowsTheRunItStartedLast) {
  const int d = test::domain::id();
  const int port = test::free_tcp_port(true);
  ASSERT_GT(port, 0);
  auto agents = test::sciroc_agents("cyclonedds", d, 0.05, {"--durations", "fixed"});
  test::ChildProcess daemon(kBin + "/parex-executor", {"--serve", "--dds", "cyclonedds", "--domain-id", std::to_string(d), "--time-scale", "0.05",
                                                        "--wait-agents", "4", "--groot", std::to_string(port)});
  for (auto line = daemon.read_line(30s); line && line->rfind("serving as ", 0) != 0; line = daemon.read_line(30s)) {
  }
  Groot2Client client(port);
  EXPECT_EQ(client.request('T'), (std::vector<std::string>{"error", "no tree yet: no run has started"}));
  std::string last_id;
  for (int robots : {3, 1}) {
    const std::string n = std::to_string(robots);
    test::ChildProcess ctl(kBin + "/parex-ctl", {"--dds", "cyclonedds", "--domain-id", std::to_string(d), "--timeout", "60", "submit",
                                                 (kSciRoc / "domain.pddl").string(), (kSciRoc / ("problem-" + n + ".pddl")).string(),
                                                 (kSciRoc / ("plan-" + n + ".plan")).string(), "--wait"});
    const std::string out = ctl.read_all(120s);
    ASSERT_EQ(ctl.wait_exit(10s).value_or(-1), 0) << out;
    const auto tree = client.request('T');
    ASSERT_EQ(tree.size(), 2u);
    const TreeFacts facts = read_tree(tree[1]);
    pddl::LoadedPlan plan = pddl::load_plan_files((kSciRoc / "domain.pddl").string(), (kSciRoc / ("problem-" + n + ".pddl")).string(),
                                                  (kSciRoc / ("plan-" + n + ".plan")).string());
    EXPECT_EQ(facts.singletons, static_cast<int>(plan.ground.steps.size())) << robots << " robots";
    EXPECT_NE(tree[0].substr(6), last_id) << "a new plan keeps the tree id";
    last_id = tree[0].substr(6);
    const auto st = client.request('S');
    ASSERT_EQ(st.size(), 2u);
    ASSERT_EQ(st[1].size(), 3u * static_cast<std::size_t>(facts.nodes));
    EXPECT_EQ(static_cast<int>(st[1][2]), 2) << "the root (uid 1) after the run: SUCCESS";
  }
  ::kill(daemon.pid(), SIGTERM);
  EXPECT_EQ(daemon.wait_exit(30s).value_or(-1), 0);
}

