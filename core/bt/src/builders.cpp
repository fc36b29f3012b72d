// The two tree builders and the flattening pass they share.
#include <algorithm>
#include <functional>
#include <map>
#include <set>

#include "parex/bt/tree.hpp"

namespace parex::bt {

using graph::At;
using graph::at_of;
using graph::node_of;
using graph::step_of;

const char* to_string(NodeKind kind) {
  switch (kind) {
    case NodeKind::sequence: return "Sequence";
    case NodeKind::parallel: return "Parallel";
    case NodeKind::action: return "Action";
    case NodeKind::wait: return "Wait";
  }
  return "?";
}

const char* to_string(WaitFor w) { return w == WaitFor::started ? "started" : "succeeded"; }

int Tree::depth() const {
  if (root < 0) return 0;
  int best = 0;
  std::vector<std::pair<int, int>> stack{{root, 1}};
  while (!stack.empty()) {
    auto [n, d] = stack.back();
    stack.pop_back();
    best = std::max(best, d);
    for (int c : node(n).children) stack.push_back({c, d + 1});
  }
  return best;
}

namespace {

int add(Tree& t, Node n) {
  t.nodes.push_back(std::move(n));
  return static_cast<int>(t.nodes.size()) - 1;
}

int action(Tree& t, int step) { return add(t, Node{NodeKind::action, step, WaitFor::succeeded, {}}); }
int wait(Tree& t, int step, WaitFor w) { return add(t, Node{NodeKind::wait, step, w, {}}); }

// What a step's START waits for: each other step once, succeeded dominating started.
std::map<int, WaitFor> start_dependencies(const graph::PlanGraph& g, int step) {
  std::map<int, WaitFor> deps;
  for (int p : g.preds(node_of(step, At::start))) {
    const int ps = step_of(p);
    if (ps == step) continue;
    const WaitFor w = at_of(p) == At::end ? WaitFor::succeeded : WaitFor::started;
    auto [it, inserted] = deps.try_emplace(ps, w);
    if (!inserted && w == WaitFor::succeeded) it->second = w;
  }
  return deps;
}

// Keeps only reachable nodes, renumbered (flattening leaves orphans behind).
void compact_storage(Tree& t) {
  if (t.root < 0) return;
  std::vector<int> remap(t.nodes.size(), -1);
  std::vector<Node> kept;
  std::vector<int> stack{t.root};
  std::vector<int> order;
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    if (remap[static_cast<std::size_t>(n)] >= 0) continue;
    remap[static_cast<std::size_t>(n)] = static_cast<int>(order.size());
    order.push_back(n);
    const auto& ch = t.nodes[static_cast<std::size_t>(n)].children;
    for (auto it = ch.rbegin(); it != ch.rend(); ++it) stack.push_back(*it);
  }
  for (int n : order) {
    Node copy = t.nodes[static_cast<std::size_t>(n)];
    for (auto& c : copy.children) c = remap[static_cast<std::size_t>(c)];
    kept.push_back(std::move(copy));
  }
  t.nodes = std::move(kept);
  t.root = 0;
}

}  // namespace

void flatten(Tree& t) {
  if (t.root < 0) return;
  auto is_control = [&](int i) {
    const auto k = t.nodes[static_cast<std::size_t>(i)].kind;
    return k == NodeKind::sequence || k == NodeKind::parallel;
  };
  // A control node with one child is that child.
  auto collapse = [&](int i) {
    while (is_control(i) && t.nodes[static_cast<std::size_t>(i)].children.size() == 1) i = t.nodes[static_cast<std::size_t>(i)].children[0];
    return i;
  };
  t.root = collapse(t.root);
  // Top-down, so every node is inlined at most once: O(nodes) even for a 10,000-step chain.
  std::vector<int> stack{t.root};
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    if (!is_control(i)) continue;
    const NodeKind kind = t.nodes[static_cast<std::size_t>(i)].kind;
    std::vector<int> out;
    const auto& original = t.nodes[static_cast<std::size_t>(i)].children;
    std::vector<int> todo(original.rbegin(), original.rend());
    while (!todo.empty()) {
      const int c = collapse(todo.back());
      todo.pop_back();
      const Node& child = t.nodes[static_cast<std::size_t>(c)];
      if (child.kind == kind) {
        for (auto it = child.children.rbegin(); it != child.children.rend(); ++it) todo.push_back(*it);
      } else {
        out.push_back(c);
      }
    }
    t.nodes[static_cast<std::size_t>(i)].children = out;
    for (int c : out) stack.push_back(c);
  }
  compact_storage(t);
}

Tree build_compact(const graph::PlanGraph& g, int max_depth) {
  Tree t;
  t.builder = "compact";
  const int steps = g.step_count();
  std::vector<std::map<int, WaitFor>> deps(static_cast<std::size_t>(steps));
  std::vector<int> parent(static_cast<std::size_t>(steps), -1);
  std::vector<int> depth(static_cast<std::size_t>(steps), 3);  // root Parallel, Sequence, Action
  std::vector<int> end_position(static_cast<std::size_t>(g.node_count()), 0);
  for (std::size_t i = 0; i < g.topological_order().size(); ++i) end_position[static_cast<std::size_t>(g.topological_order()[i])] = static_cast<int>(i);
  std::vector<std::vector<int>> children(static_cast<std::size_t>(steps));
  std::vector<int> roots;
  // Parents are chosen in topological order of the STARTs, so depths are known.
  for (int v : g.topological_order()) {
    if (at_of(v) != At::start) continue;
    const int s = step_of(v);
    deps[static_cast<std::size_t>(s)] = start_dependencies(g, s);
    int best = -1;
    for (auto [p, w] : deps[static_cast<std::size_t>(s)]) {
      if (w != WaitFor::succeeded) continue;
      if (depth[static_cast<std::size_t>(p)] + 2 > max_depth) continue;
      if (best < 0 || end_position[static_cast<std::size_t>(node_of(p, At::end))] > end_position[static_cast<std::size_t>(node_of(best, At::end))]) best = p;
    }
    parent[static_cast<std::size_t>(s)] = best;
    if (best >= 0) {
      depth[static_cast<std::size_t>(s)] = depth[static_cast<std::size_t>(best)] + 2;
      children[static_cast<std::size_t>(best)].push_back(s);
    } else {
      roots.push_back(s);
    }
  }
  // subtree(s) = Sequence(waits for the other dependencies, Action(s), children)
  std::function<int(int)> subtree = [&](int s) {
    Node seq{NodeKind::sequence, -1, WaitFor::succeeded, {}};
    for (auto [p, w] : deps[static_cast<std::size_t>(s)]) {
      if (p != parent[static_cast<std::size_t>(s)]) seq.children.push_back(wait(t, p, w));
    }
    seq.children.push_back(action(t, s));
    const auto& ch = children[static_cast<std::size_t>(s)];
    if (ch.size() == 1) {
      seq.children.push_back(subtree(ch[0]));  // flattened into this Sequence below
    } else if (ch.size() > 1) {
      Node par{NodeKind::parallel, -1, WaitFor::succeeded, {}};
      for (int c : ch) par.children.push_back(subtree(c));
      seq.children.push_back(add(t, std::move(par)));
    }
    return add(t, std::move(seq));
  };
  Node root{NodeKind::parallel, -1, WaitFor::succeeded, {}};
  for (int r : roots) root.children.push_back(subtree(r));
  t.root = add(t, std::move(root));
  flatten(t);
  return t;
}

Tree build_paper(const graph::PlanGraph& g, std::size_t budget) {
  Tree t;
  t.builder = "paper";
  const auto preds = g.step_predecessors();
  const auto succs = g.step_successors();
  auto checked_add = [&](Node n) {
    if (t.nodes.size() >= budget) throw BudgetExceeded(t.nodes.size());
    return add(t, std::move(n));
  };
  // get_tree(a, US): US is the set of steps already on this flow's path. The paper passes it by
  // value; adding a on the way down and removing it on the way back is the same set, cheaper.
  std::set<int> us;
  std::function<int(int)> get_tree = [&](int a) {
    const bool added = us.insert(a).second;
    struct Restore {
      std::set<int>& us;
      int a;
      bool added;
      ~Restore() {
        if (added) us.erase(a);
      }
    } restore{us, a, added};
    std::vector<int> w;
    for (int p : preds[static_cast<std::size_t>(a)]) {
      if (!us.count(p)) w.push_back(p);
    }
    const auto& succ = succs[static_cast<std::size_t>(a)];
    Node seq{NodeKind::sequence, -1, WaitFor::succeeded, {}};
    for (int p : w) seq.children.push_back(checked_add(Node{NodeKind::wait, p, WaitFor::succeeded, {}}));
    seq.children.push_back(checked_add(Node{NodeKind::action, a, WaitFor::succeeded, {}}));
    if (succ.empty()) {
      if (w.empty()) return seq.children.back();
    } else if (succ.size() == 1) {
      seq.children.push_back(get_tree(succ[0]));
    } else {
      Node par{NodeKind::parallel, -1, WaitFor::succeeded, {}};
      for (int s : succ) par.children.push_back(get_tree(s));
      seq.children.push_back(checked_add(std::move(par)));
    }
    return checked_add(std::move(seq));
  };
  std::vector<int> flows;
  for (int s = 0; s < g.step_count(); ++s) {
    if (preds[static_cast<std::size_t>(s)].empty()) flows.push_back(s);
  }
  if (flows.size() == 1) {
    t.root = get_tree(flows[0]);
  } else {
    Node par{NodeKind::parallel, -1, WaitFor::succeeded, {}};
    for (int a : flows) par.children.push_back(get_tree(a));
    t.root = checked_add(std::move(par));
  }
  flatten(t);
  return t;
}

Tree build_tree(const std::string& builder, const graph::PlanGraph& g, std::size_t budget) {
  if (builder == "compact") return build_compact(g);
  if (builder == "paper") return build_paper(g, budget);
  throw std::invalid_argument("unknown tree builder '" + builder + "': expected compact or paper");
}

}  // namespace parex::bt
