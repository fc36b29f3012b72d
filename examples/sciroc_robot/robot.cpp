// A SciRoc robot with performers of its own: `move` drives from one place to the next along a
// straight path at --speed map units per plan second (the pose integrated with Eigen, progress
// the share of the path behind it), and the robot's other actions take their planned time. It
// honours cancel at once, and at exit says how many steps it ran and how far it drove.
//
//   sciroc-robot --id robot1 [--dds fastdds|cyclonedds] [--domain-id N] [--speed V]
//                [--time-scale S] [--fleet FILE]
#include <Eigen/Core>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "parex/agents/agent.hpp"
#include "parex/agents/fleet.hpp"
#include "parex/bus/bus.hpp"
#include "parex/cli/signals.hpp"

namespace {

using Clock = std::chrono::steady_clock;

struct Odometer {  // what the robot did, for the line it prints at exit
  int steps = 0;
  int moves = 0;
  double driven = 0.0;  // map units
};

// Plan seconds since `since`, at `time_scale` wall seconds per plan second.
double plan_seconds_since(Clock::time_point since, double time_scale) {
  return std::chrono::duration<double>(Clock::now() - since).count() / time_scale;
}

// move ROBOT FROM TO: along the straight path from FROM's place to TO's, at `speed`.
class Drive final : public parex::agents::Performer {
 public:
  Drive(const parex::agents::FleetMap& map, double speed, double time_scale, Odometer& odometer)
      : map_(map), speed_(speed), time_scale_(time_scale), odometer_(odometer) {}

  double estimate(const parex::bus::Call& call) const override {
    const auto path = path_of(call);
    return path ? path->norm() / speed_ : call.expected_duration;
  }

  void start(const parex::bus::Call& call) override {
    started_ = Clock::now();
    const auto path = path_of(call);
    if (!path) {
      error_ = "cannot drive " + parex::bus::to_string(parex::bus::Capability{call.action, call.args}) + ": a place is not on the map";
      return;
    }
    from_ = map_.locations.at(call.args[1]);
    path_ = *path;
    pose_ = from_;
  }

  std::optional<parex::agents::Outcome> poll(double& progress) override {
    if (error_) return parex::agents::Outcome{false, *error_, std::nullopt};
    const double length = path_.norm();
    const double along = std::min(length, speed_ * plan_seconds_since(started_, time_scale_));
    pose_ = length > 0.0 ? Eigen::Vector2d(from_ + path_ / length * along) : from_;
    progress = length > 0.0 ? along / length : 1.0;
    if (along < length) return std::nullopt;
    odometer_.driven += length;
    ++odometer_.moves;
    ++odometer_.steps;
    return parex::agents::Outcome{true, "", length / speed_};
  }

  void cancel() override { odometer_.driven += (pose_ - from_).norm(); }  // stops where it is

  std::optional<Clock::time_point> next_change() const override {
    const double left = path_.norm() / speed_ - plan_seconds_since(started_, time_scale_);
    return Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(std::max(0.0, left) * time_scale_));
  }

 private:
  std::optional<Eigen::Vector2d> path_of(const parex::bus::Call& call) const {
    if (call.args.size() != 3) return std::nullopt;
    const auto a = map_.locations.find(call.args[1]);
    const auto b = map_.locations.find(call.args[2]);
    if (a == map_.locations.end() || b == map_.locations.end()) return std::nullopt;
    return Eigen::Vector2d(b->second - a->second);
  }

  const parex::agents::FleetMap& map_;
  double speed_;
  double time_scale_;
  Odometer& odometer_;
  Eigen::Vector2d from_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d path_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d pose_ = Eigen::Vector2d::Zero();
  Clock::time_point started_;
  std::optional<std::string> error_;
};

// Any other action: its planned duration.
class Task final : public parex::agents::Performer {
 public:
  Task(double time_scale, Odometer& odometer) : time_scale_(time_scale), odometer_(odometer) {}
  void start(const parex::bus::Call& call) override {
    duration_ = call.expected_duration;
    started_ = Clock::now();
  }
  std::optional<parex::agents::Outcome> poll(double& progress) override {
    const double t = plan_seconds_since(started_, time_scale_);
    progress = duration_ > 0.0 ? std::min(1.0, t / duration_) : 1.0;
    if (t < duration_) return std::nullopt;
    ++odometer_.steps;
    return parex::agents::Outcome{true, "", duration_};
  }
  void cancel() override {}

 private:
  double time_scale_;
  Odometer& odometer_;
  double duration_ = 0.0;
  Clock::time_point started_;
};

struct Args {
  std::string id;
  std::string dds = "fastdds";
  int domain_id = 0;
  double speed = 1.0;
  double time_scale = 1.0;
  std::string fleet = SCIROC_FLEET;
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "-h" || flag == "--help") {
      std::printf("usage: %s --id NAME [--dds fastdds|cyclonedds] [--domain-id N] [--speed V] [--time-scale S] [--fleet FILE]\n", argv[0]);
      std::exit(0);
    }
    if (i + 1 >= argc) throw std::invalid_argument(flag + " needs a value (see --help)");
    const std::string value = argv[++i];
    if (flag == "--id") a.id = value;
    else if (flag == "--dds") a.dds = value;
    else if (flag == "--domain-id") a.domain_id = std::stoi(value);
    else if (flag == "--speed") a.speed = std::stod(value);
    else if (flag == "--time-scale") a.time_scale = std::stod(value);
    else if (flag == "--fleet") a.fleet = value;
    else throw std::invalid_argument("unknown flag " + flag + " (see --help)");
  }
  if (a.id.empty()) throw std::invalid_argument("--id is required (see --help)");
  if (!(a.speed > 0.0) || !(a.time_scale > 0.0)) throw std::invalid_argument("--speed and --time-scale must be positive");
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Args args = parse(argc, argv);
    const parex::agents::Fleet fleet = parex::agents::load_fleet(args.fleet);
    const parex::agents::FleetAgent* me = fleet.find(args.id);
    if (!me) throw std::invalid_argument("no agent " + args.id + " in " + args.fleet);
    if (!fleet.map) throw std::invalid_argument(args.fleet + " has no map");
    const parex::agents::FleetMap map = *fleet.map;

    std::atomic<parex::agents::Agent*> running{nullptr};
    parex::cli::SignalWaiter signals([&](int) {
      if (auto* a = running.load()) a->stop();
    });
    auto bus = parex::bus::make_bus(parex::bus::parse_vendor(args.dds), parex::bus::BusOptions(args.domain_id));
    parex::agents::AgentOptions options;
    options.id = me->id;
    options.capabilities = me->capabilities;
    options.time_scale = args.time_scale;
    Odometer odometer;
    parex::agents::Agent agent(*bus, options, [&](const parex::bus::Call& call) -> std::unique_ptr<parex::agents::Performer> {
      if (call.action == map.move_action) return std::make_unique<Drive>(map, args.speed, args.time_scale, odometer);
      return std::make_unique<Task>(args.time_scale, odometer);
    });
    running = &agent;
    std::fprintf(stderr, "%s: ready on %s domain %d\n", args.id.c_str(), args.dds.c_str(), args.domain_id);
    agent.run();
    running = nullptr;
    std::printf("%s: %d steps run, %d moves, %.3f map units driven\n", args.id.c_str(), odometer.steps, odometer.moves, odometer.driven);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sciroc-robot: %s\n", e.what());
    return 2;
  }
}
