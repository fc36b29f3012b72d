// The behaviour tree built from a planning graph: Sequence, Parallel, Action (the action
// unit of the paper's last figure, a singleton: however many branches hold it, the step runs
// once) and Wait (until a step has started, or has succeeded). Two builders: `compact` (each
// step once, O(V+E)) and `paper` (Algorithm 1 as published, with a node budget).
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "parex/graph/plan_graph.hpp"

namespace parex::bt {

enum class NodeKind { sequence, parallel, action, wait };
enum class WaitFor { started, succeeded };

const char* to_string(NodeKind kind);
const char* to_string(WaitFor w);

struct Node {
  NodeKind kind = NodeKind::sequence;
  int step = -1;                        // action, wait
  WaitFor wait_for = WaitFor::succeeded;  // wait
  std::vector<int> children;            // sequence, parallel
};

struct Tree {
  std::string builder;
  std::vector<Node> nodes;
  int root = -1;

  std::size_t size() const { return nodes.size(); }
  int depth() const;  // levels below the root, the root counting as 1
  const Node& node(int i) const { return nodes[static_cast<std::size_t>(i)]; }
};

class BudgetExceeded : public std::runtime_error {
 public:
  explicit BudgetExceeded(std::size_t nodes)
      : std::runtime_error("the paper builder exceeded its budget after " + std::to_string(nodes) + " nodes"), nodes_(nodes) {}
  std::size_t nodes() const { return nodes_; }

 private:
  std::size_t nodes_;
};

// Each step exactly once, under one predecessor it must wait for anyway, with a Wait for each
// other predecessor (Wait-started where only that step's start is needed). Steps whose parent
// would nest deeper than `max_depth` hang at the root with a Wait instead.
Tree build_compact(const graph::PlanGraph& g, int max_depth = 200);

// Algorithm 1 of the paper on the step-level graph: flows from the steps with no
// predecessors, subtrees repeated under every predecessor (singletons), Wait-succeeded nodes.
Tree build_paper(const graph::PlanGraph& g, std::size_t node_budget = 100000);

// "compact" or "paper"; throws std::invalid_argument for another name.
Tree build_tree(const std::string& builder, const graph::PlanGraph& g, std::size_t node_budget = 100000);

// Sequences directly inside Sequences, and Parallels inside Parallels, are inlined (same
// semantics, less nesting: BehaviorTree.CPP loads at most 256 levels).
void flatten(Tree& tree);

// Exports. `groot` is BehaviorTree.CPP v4 XML with a <TreeNodesModel> for Groot2; each action
// expands to the action unit. Throws std::runtime_error when the tree nests too deep for it.
std::string to_text(const Tree& tree, const graph::PlanGraph& g);
std::string to_dot(const Tree& tree, const graph::PlanGraph& g);
std::string to_groot(const Tree& tree, const graph::PlanGraph& g);

inline constexpr int kGrootMaxDepth = 256;
inline constexpr std::size_t kGrootMaxNodes = 65535;  // Groot2's uids are 16 bits

// The tree as Groot2 sees it: the XML of to_groot, where every node carries a `_uid`
// (depth-first pre-order from 1, as BehaviorTree.CPP numbers its nodes), and what each uid is:
// nodes[uid - 1]. An action expands to its unit (Singleton, Sequence, CheckAtStart, ApplyAtStart,
// Parallel of ExecuteAction and WatchOverAll, HoldEnd, CheckAtEnd, ApplyAtEnd).
struct GrootNode {
  enum class Kind { sequence, parallel, always_success, singleton, unit, check_start, apply_start, unit_parallel, execute, watch, hold,
                    check_end, apply_end, wait };
  Kind kind = Kind::sequence;
  int step = -1;
  WaitFor wait_for = WaitFor::succeeded;
  std::vector<int> children;  // indices into GrootTree::nodes
};
struct GrootTree {
  std::string xml;
  std::vector<GrootNode> nodes;
};
// Throws std::runtime_error when the tree nests too deep or has more nodes than 16-bit uids.
GrootTree groot_tree(const Tree& tree, const graph::PlanGraph& g);

}  // namespace parex::bt
