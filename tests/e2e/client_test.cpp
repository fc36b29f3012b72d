// The C++ client library against a daemon process: concurrent runs when requests allow them,
// feedback while waiting, clear errors (unknown run, no daemon, the daemon lost), and a request
// repeated on the wire run once. Starts a daemon and one agent process per test and stops them.
#include <gtest/gtest.h>
#include <signal.h>

#include <set>

#include "child_process.hpp"
#include "collector.hpp"
#include "domains.hpp"
#include "e2e_support.hpp"
#include "parex/client/client.hpp"
#include "parex/sim/lattice.hpp"

using namespace parex;
using namespace std::chrono_literals;

namespace parex::bus {
// ctest lists the vendor cases by name.
inline void PrintTo(Vendor v, std::ostream* os) { *os << to_string(v); }
}  // namespace parex::bus

namespace {

using test::ChildProcess;
using test::kBidding;
using test::kBin;

std::unique_ptr<ChildProcess> start_daemon(const std::string& vendor, int domain, std::vector<std::string> extra) {
  std::vector<std::string> args{"--serve", "--dds", vendor, "--domain-id", std::to_string(domain), "--name", "d1"};
  args.insert(args.end(), extra.begin(), extra.end());
  auto p = std::make_unique<ChildProcess>(kBin + "/parex-executor", args);
  while (auto line = p->read_line(30s)) {
    if (line->rfind("serving as ", 0) == 0) return p;
  }
  ADD_FAILURE() << "the daemon did not report serving within 30 s";
  return p;
}

client::Submission bidding_plan(double time_scale, bool concurrent) {
  client::Submission s = client::Submission::from_files((kBidding / "domain.pddl").string(), (kBidding / "problem.pddl").string(),
                                                        (kBidding / "plan.plan").string());
  s.time_scale = time_scale;
  s.concurrent = concurrent;
  return s;
}

client::ClientOptions at(bus::Vendor vendor, int domain, std::chrono::milliseconds timeout = 20s) {
  client::ClientOptions o;
  o.vendor = vendor;
  o.domain_id = domain;
  o.timeout = timeout;
  return o;
}

}  // namespace

// --max-runs 2: two requests that allow it run at once; one that does not waits for both.
// wait() reports the step's states and the run's progress on the caller's thread.
TEST(ClientLibrary, ConcurrentRequestsOverlapAnExclusiveOneWaitsAndFeedbackArrives) {
  const int d = test::domain::id();
  // each step takes 2 s: long enough for the second request to start while the first runs,
  // even on a loaded machine
  auto zeta = test::agent({"--fleet", (kBidding / "fast.yaml").string(), "--id", "zeta", "--domain-id", std::to_string(d), "--time-scale",
                           "2", "--concurrency", "2"});
  auto daemon = start_daemon("fastdds", d, {"--max-runs", "2", "--wait-agents", "1"});
  client::Client c(at(bus::Vendor::fastdds, d));
  const std::string a = c.submit(bidding_plan(2, true));
  const std::string b = c.submit(bidding_plan(2, true));
  const std::string x = c.submit(bidding_plan(2, false));
  EXPECT_EQ(c.daemon(), "d1");
  std::vector<bus::ActionState> states;
  int plan_updates = 0;
  const bus::PlanStatus end_a = c.wait(a, [&](const client::Feedback& f) {
    if (f.kind == client::Feedback::Kind::step) {
      EXPECT_EQ(f.step.run_id, a);
      states.push_back(f.step.state);
    } else {
      EXPECT_EQ(f.plan.run_id, a);
      ++plan_updates;
    }
  }, 60s);
  const bus::PlanStatus end_b = c.wait(b, {}, 60s);
  const bus::PlanStatus end_x = c.wait(x, {}, 60s);
  for (const auto& e : {end_a, end_b, end_x}) EXPECT_EQ(e.state, bus::PlanState::succeeded) << e.run_id << ": " << e.message;
  // a and b overlapped; x started after both had ended
  EXPECT_LT(end_b.start_time, end_a.end_time);
  EXPECT_GE(end_x.start_time, std::max(end_a.end_time, end_b.end_time));
  EXPECT_NE(std::find(states.begin(), states.end(), bus::ActionState::running), states.end());
  EXPECT_NE(std::find(states.begin(), states.end(), bus::ActionState::succeeded), states.end());
  EXPECT_GE(plan_updates, 1);
  // errors a controller can act on
  client::Client quick(at(bus::Vendor::fastdds, d, 2s));
  try {
    quick.cancel(a);
    ADD_FAILURE() << "cancelling an ended run succeeded";
  } catch (const client::Rejected& e) {
    EXPECT_NE(std::string(e.what()).find("already ended SUCCEEDED"), std::string::npos) << e.what();
  }
  EXPECT_THROW(quick.cancel("no-such-run"), client::ClientError);
  ::kill(daemon->pid(), SIGTERM);
  EXPECT_EQ(daemon->wait_exit(20s).value_or(-1), 0);
}

TEST(ClientLibrary, NoDaemonIsAClearErrorWithinTheTimeout) {
  client::Client c(at(bus::Vendor::cyclonedds, test::domain::id(), 1500ms));
  const auto t0 = std::chrono::steady_clock::now();
  try {
    c.submit(bidding_plan(0.5, false));
    ADD_FAILURE() << "submit succeeded without a daemon";
  } catch (const client::ClientError& e) {
    EXPECT_NE(std::string(e.what()).find("no parex-executor --serve answered on cyclonedds domain"), std::string::npos) << e.what();
  }
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 10s);
}

// The daemon SIGKILLed while a client waits on its run: the wait ends with an error naming the
// daemon, within its liveliness lease and a margin, instead of hanging. Client and daemon on
// one vendor, then on the other.
class DaemonLoss : public ::testing::TestWithParam<bus::Vendor> {};

TEST_P(DaemonLoss, WaitEndsWithAnErrorWhenTheDaemonIsLost) {
  const bus::Vendor vendor = GetParam();
  const std::string name = bus::to_string(vendor);
  const int d = test::domain::id(vendor == bus::Vendor::fastdds ? 1 : 0);
  auto zeta = test::agent({"--fleet", (kBidding / "fast.yaml").string(), "--id", "zeta", "--dds", name, "--domain-id",
                           std::to_string(d), "--time-scale", "20"});
  auto daemon = start_daemon(name, d, {"--lease", "500", "--wait-agents", "1"});
  client::ClientOptions o = at(vendor, d);
  o.lease = 500ms;
  client::Client c(o);
  const std::string run = c.submit(bidding_plan(20, false));
  std::thread killer([&] {
    std::this_thread::sleep_for(500ms);
    daemon->kill_hard();
  });
  const auto t0 = std::chrono::steady_clock::now();
  try {
    c.wait(run, {}, 30s);
    ADD_FAILURE() << "the wait ended normally";
  } catch (const client::ClientError& e) {
    EXPECT_NE(std::string(e.what()).find("daemon d1 was lost"), std::string::npos) << e.what();
  }
  const auto took = std::chrono::steady_clock::now() - t0;
  EXPECT_LT(took, 15s);
  std::cerr << name << ": the loss ended the wait after " << std::chrono::duration_cast<std::chrono::milliseconds>(took).count() << " ms\n";
  killer.join();
}

INSTANTIATE_TEST_SUITE_P(Vendors, DaemonLoss, ::testing::Values(bus::Vendor::cyclonedds, bus::Vendor::fastdds),
                         [](const auto& info) { return std::string(bus::to_string(info.param)); });

// The same request written three times on the wire (as a client re-sends it when a reply is
// slow) is answered three times with one run id and run once.
TEST(ClientLibrary, ARequestRepeatedOnTheWireRunsOnce) {
  const int d = test::domain::id();
  auto zeta = test::agent({"--fleet", (kBidding / "fast.yaml").string(), "--id", "zeta", "--domain-id", std::to_string(d), "--time-scale", "0.05"});
  auto daemon = start_daemon("fastdds", d, {"--wait-agents", "1"});
  auto b = bus::make_bus(bus::Vendor::fastdds, {d, "", 1000ms});
  test::Collector<bus::RequestReply> replies;
  test::Collector<bus::PlanStatus> plans;
  auto reply_reader = b->reader<bus::RequestReply>(replies.handlers());
  auto plan_reader = b->reader<bus::PlanStatus>(plans.handlers());
  auto writer = b->writer<bus::PlanRequest>();
  const client::Submission s = bidding_plan(0.05, false);
  bus::PlanRequest r{"req-repeated-1", "d1", "test", s.domain_name, s.domain, s.problem_name, s.problem, s.plan_name, s.plan,
                     "", "", 0.05, 0.0, false};
  // until the daemon answers once (discovery), then twice more
  for (int i = 0; i < 200 && replies.samples().empty(); ++i) {
    writer->write(r);
    std::this_thread::sleep_for(100ms);
  }
  ASSERT_FALSE(replies.samples().empty());
  writer->write(r);
  writer->write(r);
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  auto succeeded = [](const bus::PlanStatus& p) { return p.state == bus::PlanState::succeeded; };
  while (plans.count_if(succeeded) == 0 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(50ms);
  std::this_thread::sleep_for(500ms);  // room for a second run, were one started
  std::set<std::string> run_ids;
  for (const auto& reply : replies.samples()) {
    EXPECT_TRUE(reply.accepted) << reply.message;
    run_ids.insert(reply.run_id);
  }
  EXPECT_EQ(run_ids.size(), 1u);
  std::set<std::string> planned;
  for (const auto& p : plans.samples()) planned.insert(p.run_id);
  EXPECT_EQ(planned, run_ids);
  EXPECT_EQ(plans.count_if(succeeded), 1u);
  plan_reader.reset();
  reply_reader.reset();
  ::kill(daemon->pid(), SIGTERM);
  const std::string log = daemon->read_all(20s);
  EXPECT_EQ(daemon->wait_exit(10s).value_or(-1), 0);
  std::size_t accepted = 0;
  for (std::size_t at = log.find("accepted request req-repeated-1"); at != std::string::npos; at = log.find("accepted request req-repeated-1", at + 1)) {
    ++accepted;
  }
  EXPECT_EQ(accepted, 1u) << log;
}

// A request of 10,000 steps takes the daemon a while to check (parse, ground, replay); a small
// request sent while it is being checked is answered first: the checks run off the serving
// thread. The daemon accepts (and logs) requests in the order their checks end.
TEST(ClientLibrary, ASmallRequestIsAnsweredWhileALargeOneIsStillBeingChecked) {
  const int d = test::domain::id();
  auto daemon = start_daemon("cyclonedds", d, {});
  sim::Lattice l;
  l.width = 20;
  l.depth = 500;
  const auto files = sim::make_lattice(l);
  const client::Submission large =
      client::Submission::from_texts("lattice-domain.pddl", files.domain, "lattice-problem.pddl", files.problem, "lattice.plan", files.plan);
  auto b = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  test::Collector<bus::PlanRequest> requests;
  auto request_reader = b->reader<bus::PlanRequest>(requests.handlers());
  client::Client big(at(bus::Vendor::cyclonedds, d, 60s));
  client::Client small(at(bus::Vendor::cyclonedds, d, 60s));
  std::string large_run;
  std::thread submitter([&] { large_run = big.submit(large); });
  // once the large request is on the wire (our reader has it, so has the daemon's), the small one
  const auto on_wire = [&] { return requests.count_if([&](const bus::PlanRequest& r) { return r.plan.size() == files.plan.size(); }) > 0; };
  for (int i = 0; i < 300 && !on_wire(); ++i) std::this_thread::sleep_for(10ms);
  EXPECT_TRUE(on_wire());
  const std::string small_run = small.submit(bidding_plan(1, false));
  submitter.join();
  ASSERT_EQ(large_run.size(), 36u);
  // No agent serves this daemon: a run that started may have failed already (the large check
  // takes long under the sanitizers), and then there is nothing to cancel.
  for (auto [c, run] : {std::pair{&small, small_run}, std::pair{&big, large_run}}) {
    try {
      c->cancel(run);
    } catch (const client::Rejected& e) {
      EXPECT_NE(std::string(e.what()).find("already ended"), std::string::npos) << e.what();
    }
  }
  request_reader.reset();
  ::kill(daemon->pid(), SIGTERM);
  const std::string log = daemon->read_all(30s);
  EXPECT_EQ(daemon->wait_exit(10s).value_or(-1), 0);
  const std::size_t small_at = log.find("run " + small_run + ", 1 steps");
  const std::size_t large_at = log.find("run " + large_run + ", 10000 steps");
  ASSERT_NE(small_at, std::string::npos) << log;
  ASSERT_NE(large_at, std::string::npos) << log;
  EXPECT_LT(small_at, large_at) << "the small request waited for the large one's check:\n" << log;
}
