// Trees as an indented outline, Graphviz DOT, and BehaviorTree.CPP v4 / Groot2 XML.
#include <tinyxml2.h>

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

std::string to_groot(const Tree& t, const graph::PlanGraph& g) {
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
  root->InsertEndChild(bt);

  auto leaf = [&](const char* type, int step) {
    auto* e = doc.NewElement(type);
    e->SetAttribute("step", step);
    return e;
  };
  auto unit = [&](int step) {
    const auto& info = g.steps()[static_cast<std::size_t>(step)];
    auto* single = doc.NewElement("Singleton");
    single->SetAttribute("step", step);
    auto* seq = doc.NewElement("Sequence");
    seq->SetAttribute("name", (std::to_string(step) + " " + plain(info.text)).c_str());
    single->InsertEndChild(seq);
    seq->InsertEndChild(leaf("CheckAtStart", step));
    seq->InsertEndChild(leaf("ApplyAtStart", step));
    auto* par = doc.NewElement("Parallel");
    par->SetAttribute("success_count", 1);
    par->SetAttribute("failure_count", 1);
    auto* exec = leaf("ExecuteAction", step);
    exec->SetAttribute("action", plain(info.text).c_str());
    par->InsertEndChild(exec);
    par->InsertEndChild(leaf("WatchOverAll", step));
    seq->InsertEndChild(par);
    seq->InsertEndChild(leaf("HoldEnd", step));
    seq->InsertEndChild(leaf("CheckAtEnd", step));
    seq->InsertEndChild(leaf("ApplyAtEnd", step));
    return single;
  };
  // Iterative, so deep trees cannot exhaust the stack. Children are pushed in reverse, so each
  // parent receives them in order.
  std::vector<std::pair<int, tinyxml2::XMLElement*>> stack;
  if (t.root >= 0) {
    stack.push_back({t.root, bt});
  } else {
    bt->InsertEndChild(doc.NewElement("AlwaysSuccess"));
  }
  while (!stack.empty()) {
    auto [i, parent] = stack.back();
    stack.pop_back();
    const Node& n = t.node(i);
    tinyxml2::XMLElement* e = nullptr;
    switch (n.kind) {
      case NodeKind::action: e = unit(n.step); break;
      case NodeKind::wait:
        e = leaf("WaitStep", n.step);
        e->SetAttribute("until", to_string(n.wait_for));
        break;
      case NodeKind::sequence: e = doc.NewElement("Sequence"); break;
      case NodeKind::parallel:
        e = doc.NewElement("Parallel");
        e->SetAttribute("success_count", -1);
        e->SetAttribute("failure_count", 1);
        break;
    }
    parent->InsertEndChild(e);
    for (auto it = n.children.rbegin(); it != n.children.rend(); ++it) stack.push_back({*it, e});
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

  tinyxml2::XMLPrinter printer;
  doc.Print(&printer);
  return std::string("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n") + printer.CStr();
}

}  // namespace parex::bt
