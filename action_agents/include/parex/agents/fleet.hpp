// Fleet files (YAML): the agents of a scenario with their capabilities and settings, and an
// optional 2-D map from which a move's expected duration is computed.
//
//   map:
//     move_action: move        # its arguments: (robot, from, to)
//     speed: 1.0               # map units per plan second
//     locations: {kitchen: [0, 0], table_a: [2, 0]}
//   agents:
//     - id: robot1
//       can: ["move robot1 * *", "serve robot1 *"]
//       exec: ["move robot1 * *=./drive.sh {2} {3}"]   # steps a command runs (see command.hpp)
//       concurrency: 1
//       durations: paper       # or fixed
//       seed: 1
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "parex/bus/messages.hpp"

namespace parex::agents {

struct FleetAgent {
  std::string id;
  std::vector<bus::Capability> capabilities;  // simulated ("can")
  std::vector<std::string> exec;              // 'PATTERN=COMMAND' rules ("exec"), checked as parse_command_rule does
  int concurrency = 1;
  std::string durations = "paper";
  std::uint64_t seed = 1;
};

struct FleetMap {
  std::string move_action = "move";
  double speed = 1.0;
  std::map<std::string, Eigen::Vector2d> locations;
  // Plan seconds to go from one location to another; nullopt when either is not on the map.
  std::optional<double> travel_time(const std::string& from, const std::string& to) const;
};

struct Fleet {
  std::vector<FleetAgent> agents;
  std::optional<FleetMap> map;
  const FleetAgent* find(const std::string& id) const;
};

// Throws std::runtime_error "file:line:col: error: ..." for malformed files.
Fleet load_fleet(const std::string& path);

}  // namespace parex::agents
