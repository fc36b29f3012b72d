// Fleet files: yaml-cpp, with every error located at file:line:col.
#include "parex/agents/fleet.hpp"

#include "parex/agents/command.hpp"

#include <yaml-cpp/yaml.h>

#include <set>
#include <stdexcept>

namespace parex::agents {

namespace {

[[noreturn]] void fail(const std::string& path, const YAML::Mark& mark, const std::string& message) {
  throw std::runtime_error(path + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1) + ": error: " + message);
}

template <class T>
T scalar(const std::string& path, const YAML::Node& n, const std::string& what) {
  if (!n.IsScalar()) fail(path, n.Mark(), what + " must be a single value");
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    fail(path, n.Mark(), "'" + n.Scalar() + "' is not a valid " + what);
  }
}

}  // namespace

std::optional<double> FleetMap::travel_time(const std::string& from, const std::string& to) const {
  auto a = locations.find(from);
  auto b = locations.find(to);
  if (a == locations.end() || b == locations.end() || speed <= 0) return std::nullopt;
  return (a->second - b->second).norm() / speed;
}

const FleetAgent* Fleet::find(const std::string& id) const {
  for (const auto& a : agents) {
    if (a.id == id) return &a;
  }
  return nullptr;
}

Fleet load_fleet(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw std::runtime_error(path + ": error: cannot open file");
  } catch (const YAML::ParserException& e) {
    fail(path, e.mark, e.msg);
  }
  if (!root.IsMap()) fail(path, root.Mark(), "expected a map with 'agents' (and optionally 'map')");
  Fleet fleet;
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (key != "agents" && key != "map") fail(path, kv.first.Mark(), "unknown key '" + key + "' (expected agents, map)");
  }
  const YAML::Node agents = root["agents"];
  if (!agents || !agents.IsSequence() || agents.size() == 0) fail(path, root.Mark(), "'agents' must be a non-empty list");
  std::set<std::string> ids;
  for (const auto& a : agents) {
    if (!a.IsMap()) fail(path, a.Mark(), "each agent must be a map with id and can");
    FleetAgent fa;
    for (const auto& kv : a) {
      const std::string key = kv.first.as<std::string>();
      const YAML::Node& v = kv.second;
      if (key == "id") {
        fa.id = scalar<std::string>(path, v, "agent id");
        if (fa.id.empty() || fa.id.size() > bus::kIdMax) fail(path, v.Mark(), "an agent id has 1 to 64 characters");
      } else if (key == "can") {
        if (!v.IsSequence()) fail(path, v.Mark(), "'can' must be a list of patterns such as \"move robot1 * *\"");
        for (const auto& p : v) {
          try {
            fa.capabilities.push_back(bus::parse_capability(scalar<std::string>(path, p, "capability pattern")));
          } catch (const std::invalid_argument& e) {
            fail(path, p.Mark(), e.what());
          }
        }
      } else if (key == "exec") {
        if (!v.IsSequence()) fail(path, v.Mark(), "'exec' must be a list of rules such as \"move robot1 * *=./drive.sh {2} {3}\"");
        for (const auto& r : v) {
          const std::string spec = scalar<std::string>(path, r, "command rule");
          try {
            parse_command_rule(spec);
          } catch (const std::invalid_argument& e) {
            fail(path, r.Mark(), e.what());
          }
          fa.exec.push_back(spec);
        }
      } else if (key == "concurrency") {
        fa.concurrency = scalar<int>(path, v, "concurrency");
        if (fa.concurrency < 1) fail(path, v.Mark(), "concurrency must be at least 1");
      } else if (key == "durations") {
        fa.durations = scalar<std::string>(path, v, "duration model");
        if (fa.durations != "paper" && fa.durations != "fixed") fail(path, v.Mark(), "durations must be paper or fixed");
      } else if (key == "seed") {
        fa.seed = scalar<std::uint64_t>(path, v, "seed");
      } else {
        fail(path, kv.first.Mark(), "unknown agent key '" + key + "' (expected id, can, exec, concurrency, durations, seed)");
      }
    }
    if (fa.id.empty()) fail(path, a.Mark(), "agent without an id");
    if (fa.capabilities.empty() && fa.exec.empty()) fail(path, a.Mark(), "agent '" + fa.id + "' can do nothing: add 'can' or 'exec'");
    if (!ids.insert(fa.id).second) fail(path, a.Mark(), "agent '" + fa.id + "' is listed twice");
    fleet.agents.push_back(std::move(fa));
  }
  if (const YAML::Node m = root["map"]) {
    if (!m.IsMap()) fail(path, m.Mark(), "'map' must be a map with locations and speed");
    FleetMap map;
    for (const auto& kv : m) {
      const std::string key = kv.first.as<std::string>();
      const YAML::Node& v = kv.second;
      if (key == "speed") {
        map.speed = scalar<double>(path, v, "speed");
        if (!(map.speed > 0)) fail(path, v.Mark(), "speed must be positive");
      } else if (key == "move_action") {
        map.move_action = scalar<std::string>(path, v, "action name");
      } else if (key == "locations") {
        if (!v.IsMap()) fail(path, v.Mark(), "'locations' must map names to [x, y]");
        for (const auto& loc : v) {
          const YAML::Node& xy = loc.second;
          if (!xy.IsSequence() || xy.size() != 2) fail(path, xy.Mark(), "a location is [x, y]");
          map.locations[loc.first.as<std::string>()] = Eigen::Vector2d(scalar<double>(path, xy[0], "coordinate"), scalar<double>(path, xy[1], "coordinate"));
        }
      } else {
        fail(path, kv.first.Mark(), "unknown map key '" + key + "' (expected locations, speed, move_action)");
      }
    }
    fleet.map = std::move(map);
  }
  return fleet;
}

}  // namespace parex::agents
