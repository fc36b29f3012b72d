// Trees as an indented outline, Graphviz DOT, and BehaviorTree.CPP v4 / Groot2 XML.
#include <tinyxml2.h>

#include <algorithm>
#include <sstream>

#include "parex/bt/tree.hpp"

namespace parex::bt {

namespace {

std::string label(const Node& n, const graph::PlanGraph& g) {
  switch (n.kind) {
    case NodeKind::action: return "Action " + std::to_string(n.step) + " " + g.steps()[static_cast<std::size_t>(n.step)].text;
    case NodeKind::wait: return std::string("Wait ") + std::to_string(n.step) + " " + to_string(n.wait_for);
    default: return to_string(n.kind);
  }
}

// tinyxml2 indents four spaces a level, so a deep tree's file is mostly blanks (its size grows
// with nodes times depth). Two spaces a level up to kIndentLevels levels, then no deeper: the
// file grows with the number of nodes, and the top of the tree still reads as an outline.
class BoundedIndentPrinter final : public tinyxml2::XMLPrinter {
 public:
  static constexpr int kIndentLevels = 12;

 protected:
  void PrintSpace(int depth) override {
    for (int i = 0; i < std::min(depth, kIndentLevels); ++i) Write("  ");
  }
};

std::string plain(const std::string& text) {  // "(move r a b)" -> "move r a b"
  std::string s = text;
  if (s.size() >= 2 && s.front() == '(' && s.back() == ')') s = s.substr(1, s.size() - 2);
  return s;
}

}  // namespace

std::string to_text(const Tree& t, const graph::PlanGraph& g) {
  std::ostringstream o;
  if (t.root < 0) return "";
  std::vector<std::pair<int, int>> stack{{t.root, 0}};
  while (!stack.empty()) {
    auto [n, d] = stack.back();
    stack.pop_back();
    o << std::string(static_cast<std::size_t>(2 * d), ' ') << label(t.node(n), g) << "\n";
    const auto& ch = t.node(n).children;
    for (auto it = ch.rbegin(); it != ch.rend(); ++it) stack.push_back({*it, d + 1});
  }
  return o.str();
}

std::string to_dot(const Tree& t, const graph::PlanGraph& g) {
  std::ostringstream o;
  o << "digraph tree {\n  node [fontname=\"Helvetica\", fontsize=10];\n";
  for (std::size_t i = 0; i < t.nodes.size(); ++i) {
    const Node& n = t.nodes[i];
    const char* shape = n.kind == NodeKind::action ? "box" : n.kind == NodeKind::wait ? "box, color=red" : "ellipse, style=filled, fillcolor=lightyellow";
    std::string l = label(n, g);
    std::string esc;
    for (char c : l) {
      if (c == '"' || c == '\\') esc += '\\';
      esc += c;
    }
    o << "  t" << i << " [shape=" << shape << ", label=\"" << (n.kind == NodeKind::sequence ? "->" : n.kind == NodeKind::parallel ? "=" : esc) << "\"];\n";
    for (int c : n.children) o << "  t" << i << " -> t" << c << ";\n";
  }
  o << "}\n";
  return o.str();
}

GrootTree groot_tree(const Tree& t, const graph::PlanGraph& g) {
  GrootTree out;
  // Each action adds two levels (Singleton, unit Sequence) and its Parallel one more.
  const int depth = t.depth() + 3;
  if (depth > kGrootMaxDepth) {
    throw std::runtime_error("the " + t.builder + " tree nests " + std::to_string(depth) + " levels deep; BehaviorTree.CPP loads at most " +
                             std::to_string(kGrootMaxDepth));
  }
  tinyxml2::XMLDocument doc;
  auto* root = doc.NewElement("root");
  root->SetAttribute("BTCPP_format", "4");
  root->SetAttribute("main_tree_to_execute", "plan");
  doc.InsertFirstChild(root);
  auto* bt = doc.NewElement("BehaviorTree");
  bt->SetAttribute("ID", "plan");
  bt->SetAttribute("_fullpath", "");
  root->InsertEndChild(bt);
  // Every node gets a `_uid`, depth-first pre-order from 1, as BehaviorTree.CPP numbers them:
  // the nodes are created in that order below. `parent` is the GrootNode index, -1 for the root.
  using GK = GrootNode::Kind;
  auto make = [&](const char* type, GK kind, int step, int parent) {
    auto* e = doc.NewElement(type);
    if (out.nodes.size() >= kGrootMaxNodes) {
      throw std::runtime_error("the tree has more than " + std::to_string(kGrootMaxNodes) + " nodes: Groot2 numbers nodes with 16 bits");
    }
    GrootNode n;
    n.kind = kind;
    n.step = step;
    out.nodes.push_back(n);
    const int index = static_cast<int>(out.nodes.size()) - 1;
    if (parent >= 0) out.nodes[static_cast<std::size_t>(parent)].children.push_back(index);
    if (step >= 0 && kind != GK::unit && kind != GK::unit_parallel) e->SetAttribute("step", step);
    return std::pair<tinyxml2::XMLElement*, int>{e, index};
  };
  auto uid = [](tinyxml2::XMLElement* e, int index) { e->SetAttribute("_uid", index + 1); };

  auto unit = [&](int step, int parent) {
    const auto& info = g.steps()[static_cast<std::size_t>(step)];
    auto [single, si] = make("Singleton", GK::singleton, step, parent);
    uid(single, si);
    auto [seq, qi] = make("Sequence", GK::unit, step, si);
    seq->SetAttribute("name", (std::to_string(step) + " " + plain(info.text)).c_str());
    uid(seq, qi);
    single->InsertEndChild(seq);
    auto leaf = [&](tinyxml2::XMLElement* into, const char* type, GK kind, int under) {
      auto [e, i] = make(type, kind, step, under);
      uid(e, i);
      into->InsertEndChild(e);
      return e;
    };
    leaf(seq, "CheckAtStart", GK::check_start, qi);
    leaf(seq, "ApplyAtStart", GK::apply_start, qi);
    auto [par, pi] = make("Parallel", GK::unit_parallel, step, qi);
    par->SetAttribute("success_count", 1);
    par->SetAttribute("failure_count", 1);
    uid(par, pi);
    seq->InsertEndChild(par);
    leaf(par, "ExecuteAction", GK::execute, pi)->SetAttribute("action", plain(info.text).c_str());
    leaf(par, "WatchOverAll", GK::watch, pi);
    leaf(seq, "HoldEnd", GK::hold, qi);
    leaf(seq, "CheckAtEnd", GK::check_end, qi);
    leaf(seq, "ApplyAtEnd", GK::apply_end, qi);
    return std::pair<tinyxml2::XMLElement*, int>{single, si};
  };
  // Iterative, so deep trees cannot exhaust the stack. Children are pushed in reverse, so each
  // parent receives them in order.
  struct Pending {
    int node;
    tinyxml2::XMLElement* parent;
    int parent_index;
  };
  std::vector<Pending> stack;
  if (t.root >= 0) {
    stack.push_back({t.root, bt, -1});
  } else {
    auto [e, i] = make("AlwaysSuccess", GK::always_success, -1, -1);
    uid(e, i);
    bt->InsertEndChild(e);
  }
  while (!stack.empty()) {
    const Pending p = stack.back();
    stack.pop_back();
    const Node& n = t.node(p.node);
    std::pair<tinyxml2::XMLElement*, int> made{nullptr, -1};
    switch (n.kind) {
      case NodeKind::action: made = unit(n.step, p.parent_index); break;
      case NodeKind::wait:
        made = make("WaitStep", GK::wait, n.step, p.parent_index);
        made.first->SetAttribute("until", to_string(n.wait_for));
        out.nodes[static_cast<std::size_t>(made.second)].wait_for = n.wait_for;
        uid(made.first, made.second);
        break;
      case NodeKind::sequence:
        made = make("Sequence", GK::sequence, -1, p.parent_index);
        uid(made.first, made.second);
        break;
      case NodeKind::parallel:
        made = make("Parallel", GK::parallel, -1, p.parent_index);
        made.first->SetAttribute("success_count", -1);
        made.first->SetAttribute("failure_count", 1);
        uid(made.first, made.second);
        break;
    }
    p.parent->InsertEndChild(made.first);
    for (auto it = n.children.rbegin(); it != n.children.rend(); ++it) stack.push_back({*it, made.first, made.second});
  }
  auto* model = doc.NewElement("TreeNodesModel");
  root->InsertEndChild(model);
  auto declare = [&](const char* category, const char* id, std::vector<const char*> ports) {
    auto* e = doc.NewElement(category);
    e->SetAttribute("ID", id);
    for (const char* p : ports) {
      auto* port = doc.NewElement("input_port");
      port->SetAttribute("name", p);
      e->InsertEndChild(port);
    }
    model->InsertEndChild(e);
  };
  declare("Decorator", "Singleton", {"step"});
  declare("Action", "WaitStep", {"step", "until"});
  declare("Condition", "CheckAtStart", {"step"});
  declare("Action", "ApplyAtStart", {"step"});
  declare("Action", "ExecuteAction", {"step", "action"});
  declare("Action", "WatchOverAll", {"step"});
  declare("Action", "HoldEnd", {"step"});
  declare("Condition", "CheckAtEnd", {"step"});
  declare("Action", "ApplyAtEnd", {"step"});

  BoundedIndentPrinter printer;
  doc.Print(&printer);
  out.xml = std::string("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n") + printer.CStr();
  return out;
}

std::string to_groot(const Tree& t, const graph::PlanGraph& g) { return groot_tree(t, g).xml; }

}  // namespace parex::bt
