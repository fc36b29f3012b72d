// Ticks a Tree. Sequence remembers its current child; Parallel remembers which
// children succeeded (success when all did, failure on the first failure, halting the rest).
// Leaves are delegated: actions to the action unit, waits to the step board.
#pragma once

#include <functional>
#include <vector>

#include "parex/bt/runtime.hpp"
#include "parex/bt/tree.hpp"

namespace parex::bt::detail {

class TreeRunner {
 public:
  TreeRunner(const Tree& tree, std::function<Status(int)> action, std::function<Status(int, WaitFor)> wait)
      : tree_(tree), action_(std::move(action)), wait_(std::move(wait)), memory_(tree.nodes.size()) {}

  Status tick() { return tree_.root < 0 ? Status::success : tick(tree_.root); }

 private:
  struct Memory {
    Status status = Status::running;
    bool finished = false;
    std::size_t index = 0;                // sequence: current child
    std::vector<bool> child_succeeded;    // parallel
  };

  Status tick(int n) {
    Memory& m = memory_[static_cast<std::size_t>(n)];
    if (m.finished) return m.status;
    const Node& node = tree_.node(n);
    Status s = Status::running;
    switch (node.kind) {
      case NodeKind::action: s = action_(node.step); break;
      case NodeKind::wait: s = wait_(node.step, node.wait_for); break;
      case NodeKind::sequence:
        s = Status::success;
        while (m.index < node.children.size()) {
          const Status c = tick(node.children[m.index]);
          if (c == Status::success) {
            ++m.index;
            continue;
          }
          s = c;
          break;
        }
        break;
      case NodeKind::parallel: {
        if (m.child_succeeded.empty()) m.child_succeeded.assign(node.children.size(), false);
        bool all = true;
        s = Status::running;
        for (std::size_t i = 0; i < node.children.size(); ++i) {
          if (m.child_succeeded[i]) continue;
          const Status c = tick(node.children[i]);
          if (c == Status::failure) {
            s = Status::failure;
            all = false;
            break;
          }
          if (c == Status::success) {
            m.child_succeeded[i] = true;
          } else {
            all = false;
          }
        }
        if (s != Status::failure && all) s = Status::success;
        break;
      }
    }
    if (s != Status::running) {
      m.finished = true;
      m.status = s;
    }
    return s;
  }

  const Tree& tree_;
  std::function<Status(int)> action_;
  std::function<Status(int, WaitFor)> wait_;
  std::vector<Memory> memory_;
};

}  // namespace parex::bt::detail
