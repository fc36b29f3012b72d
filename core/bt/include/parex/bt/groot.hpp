// What Groot2 shows of a run: the status of every node of the Groot2 tree (BehaviorTree.CPP's
// NodeStatus values) from the steps' records, and FileLogger2's .btlog file of those statuses as
// they change, so Groot2 replays a parex run like any BehaviorTree.CPP run.
#pragma once

#include <chrono>
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include "parex/bt/runtime.hpp"
#include "parex/bt/tree.hpp"

namespace parex::bt {

// BehaviorTree.CPP 4's NodeStatus.
enum class GrootStatus : std::uint8_t { idle = 0, running = 1, success = 2, failure = 3, skipped = 4 };

// Each node's status (index: uid - 1), as the run's steps stand. A node the tree would tick now
// but whose step has not started is IDLE; a Wait waits (RUNNING) once its Sequence reaches it.
// A cancelled step's ExecuteAction is IDLE again after RUNNING (BehaviorTree.CPP halts it).
std::vector<GrootStatus> groot_statuses(const GrootTree& tree, const std::vector<StepRecord>& steps, bool started);

// Statuses as they change: Groot2's STATUS buffer (uid, then status; a node back to IDLE is
// 10 + its previous status, as BehaviorTree.CPP's Groot2Publisher sends) and the transitions
// for a .btlog.
class GrootStatusBook {
 public:
  explicit GrootStatusBook(const GrootTree& tree);
  struct Transition {
    std::uint16_t uid;
    GrootStatus status;
  };
  // The changes since the last update.
  std::vector<Transition> update(const std::vector<StepRecord>& steps, bool started);
  std::string status_buffer() const;  // 3 bytes per node: uint16 uid (little-endian), uint8 status

 private:
  const GrootTree& tree_;
  std::vector<GrootStatus> now_;
  std::vector<std::uint8_t> shown_;  // with the 10 + previous encoding
};

// BehaviorTree.CPP 4.3+ FileLogger2: "BTCPP4-FileLogger2", 0x01, the tree XML (int32 length,
// little-endian), the first timestamp (int64 µs since the epoch), then 9 bytes per transition:
// the µs since the first timestamp (6 low bytes), uint16 uid, uint8 status.
class BtLogWriter {
 public:
  // Throws std::runtime_error when the file cannot be written or does not end in .btlog.
  BtLogWriter(const std::string& path, const std::string& xml);
  // Stamped `seconds` after the log began (wall seconds: plan seconds times the time scale).
  void write(const std::vector<GrootStatusBook::Transition>& transitions, double seconds);
  void close();

 private:
  std::ofstream out_;
  std::chrono::system_clock::time_point first_;
  std::string path_;
};

}  // namespace parex::bt
