// Task: ground conditions and actions as text, for messages and traces.
#include <string>

#include "parex/pddl/task.hpp"
#include "task_detail.hpp"

namespace parex::pddl {

using detail::join_names;

std::string Task::describe_action(const Action& a, const std::vector<ObjectId>& args) const {
  std::vector<std::string> names;
  for (auto o : args) names.push_back(object_name(o));
  return join_names(a.name, names);
}

namespace {

std::string describe_expr(const Task& t, const GroundExpr& e) {
  using K = GroundExpr::Kind;
  auto bin = [&](const char* op) {
    std::string s = std::string("(") + op;
    for (const auto& c : e.children) s += " " + describe_expr(t, c);
    return s + ")";
  };
  switch (e.kind) {
    case K::number: {
      std::string s = std::to_string(e.value);
      while (s.size() > 1 && s.back() == '0') s.pop_back();
      if (!s.empty() && s.back() == '.') s.pop_back();
      return s;
    }
    case K::fluent: return t.fluent_name(e.fluent);
    case K::duration: return "?duration";
    case K::add: return bin("+");
    case K::sub: return bin("-");
    case K::mul: return bin("*");
    case K::div: return bin("/");
    case K::neg: return bin("-");
  }
  return "?";
}

const char* op_text(Comparison op) {
  switch (op) {
    case Comparison::lt: return "<";
    case Comparison::le: return "<=";
    case Comparison::eq: return "=";
    case Comparison::ge: return ">=";
    case Comparison::gt: return ">";
  }
  return "?";
}

}  // namespace

std::string Task::describe(const GroundCondition& c) const {
  using K = GroundCondition::Kind;
  auto list = [&](const char* head) {
    std::string s = std::string("(") + head;
    for (const auto& ch : c.children) s += " " + describe(ch);
    return s + ")";
  };
  switch (c.kind) {
    case K::truth: return "(and)";
    case K::falsity: return "(or)";
    case K::fact: return fact_name(c.fact);
    case K::not_: return list("not");
    case K::and_: return list("and");
    case K::or_: return list("or");
    case K::compare:
      return std::string("(") + op_text(c.op) + " " + describe_expr(*this, c.operands[0]) + " " +
             describe_expr(*this, c.operands[1]) + ")";
  }
  return "?";
}

}  // namespace parex::pddl
