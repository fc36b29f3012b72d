// Task: the domain's own checks — every action, predicate and function declaration, whether or
// not a plan uses it: known types, predicates, functions, arities, variables and constants.
#include <set>

#include "parex/pddl/task.hpp"
#include "task_detail.hpp"

namespace parex::pddl {

using detail::error_at;

namespace {

struct SchemaChecker {
  const Domain& domain;
  const std::map<std::string, std::vector<std::string>>& ancestors;
  std::set<std::string> constants;
  std::set<std::string> derived;

  void check_type(const TypeRef& t, const SourceLoc& loc) const {
    for (const auto& a : t.alternatives) {
      if (!ancestors.count(a)) error_at(loc, "unknown type '" + a + "'");
    }
  }
  void check_terms(const std::vector<Term>& terms, const std::set<std::string>& scope) const {
    for (const auto& t : terms) {
      if (t.is_variable()) {
        if (!scope.count(t.name)) error_at(t.loc, "variable '" + t.name + "' is not a parameter or a quantified variable here");
      } else if (!constants.count(t.name)) {
        error_at(t.loc, "'" + t.name + "' is not a constant of the domain");
      }
    }
  }
  void check_atom(const std::string& pred, const std::vector<Term>& args, const SourceLoc& loc,
                  const std::set<std::string>& scope) const {
    const PredicateDecl* p = domain.find_predicate(pred);
    if (!p && !derived.count(pred)) error_at(loc, "unknown predicate '" + pred + "'");
    if (p && p->parameters.size() != args.size()) {
      error_at(loc, "predicate '" + pred + "' takes " + std::to_string(p->parameters.size()) + " argument(s), given " +
                        std::to_string(args.size()));
    }
    check_terms(args, scope);
  }
  void check_expr(const Expr& e, const std::set<std::string>& scope, bool durative) const {
    if (e.kind == Expr::Kind::fluent) {
      const PredicateDecl* f = domain.find_function(e.function);
      if (!f) error_at(e.loc, "unknown function '" + e.function + "'");
      if (f->parameters.size() != e.args.size()) {
        error_at(e.loc, "function '" + e.function + "' takes " + std::to_string(f->parameters.size()) +
                            " argument(s), given " + std::to_string(e.args.size()));
      }
      check_terms(e.args, scope);
    }
    if (e.kind == Expr::Kind::duration && !durative) error_at(e.loc, "?duration is only defined in durative actions");
    for (const auto& c : e.children) check_expr(c, scope, durative);
  }
  std::set<std::string> extend(const std::set<std::string>& scope, const std::vector<TypedName>& vars) const {
    std::set<std::string> s = scope;
    for (const auto& v : vars) {
      check_type(v.type, v.loc);
      s.insert(v.name);
    }
    return s;
  }
  void check_condition(const Condition& c, const std::set<std::string>& scope, bool durative, bool timed) const {
    using K = Condition::Kind;
    switch (c.kind) {
      case K::atom:
        if (durative && !timed) error_at(c.loc, "a durative action's condition must be inside (at start ...), (over all ...) or (at end ...)");
        check_atom(c.predicate, c.args, c.loc, scope);
        break;
      case K::equals:
      case K::compare:
        if (durative && !timed) error_at(c.loc, "a durative action's condition must be inside (at start ...), (over all ...) or (at end ...)");
        if (c.kind == K::equals) check_terms(c.args, scope);
        for (const auto& o : c.operands) check_expr(o, scope, durative);
        break;
      case K::exists:
      case K::forall: {
        const auto inner = extend(scope, c.variables);
        for (const auto& ch : c.children) check_condition(ch, inner, durative, timed);
        break;
      }
      case K::timed:
        for (const auto& ch : c.children) check_condition(ch, scope, durative, true);
        break;
      default:
        for (const auto& ch : c.children) check_condition(ch, scope, durative, timed);
    }
  }
  void check_effect(const Effect& e, const std::set<std::string>& scope, bool durative, bool timed) const {
    using K = Effect::Kind;
    switch (e.kind) {
      case K::add:
      case K::del:
        if (durative && !timed) error_at(e.loc, "a durative action's effect must be inside (at start ...) or (at end ...)");
        check_atom(e.predicate, e.args, e.loc, scope);
        if (derived.count(e.predicate)) error_at(e.loc, "derived predicate '" + e.predicate + "' cannot be an effect");
        break;
      case K::numeric: {
        if (durative && !timed) error_at(e.loc, "a durative action's effect must be inside (at start ...) or (at end ...)");
        Expr target;
        target.kind = Expr::Kind::fluent;
        target.function = e.predicate;
        target.args = e.args;
        target.loc = e.loc;
        check_expr(target, scope, durative);
        if (e.value) check_expr(*e.value, scope, durative);
        break;
      }
      case K::forall: {
        const auto inner = extend(scope, e.variables);
        for (const auto& ch : e.children) check_effect(ch, inner, durative, timed);
        break;
      }
      case K::when:
        if (e.condition) check_condition(*e.condition, scope, durative, timed || durative);
        for (const auto& ch : e.children) check_effect(ch, scope, durative, timed);
        break;
      case K::timed:
        for (const auto& ch : e.children) check_effect(ch, scope, durative, true);
        break;
      case K::and_:
        for (const auto& ch : e.children) check_effect(ch, scope, durative, timed);
        break;
    }
  }
};

}  // namespace

void Task::check_schemas() {
  SchemaChecker checker{domain_, ancestors_, {}, {}};
  for (const auto& c : domain_.constants) checker.constants.insert(c.name);
  for (const auto& d : domain_.derived) checker.derived.insert(d.head.name);
  for (const auto& p : domain_.predicates) {
    for (const auto& v : p.parameters) checker.check_type(v.type, v.loc);
  }
  for (const auto& f : domain_.functions) {
    for (const auto& v : f.parameters) checker.check_type(v.type, v.loc);
  }
  for (const auto& d : domain_.derived) {
    std::set<std::string> scope;
    for (const auto& v : d.head.parameters) scope.insert(v.name);
    checker.check_condition(d.body, scope, false, false);
  }
  for (const auto& a : domain_.actions) {
    std::set<std::string> scope;
    for (const auto& p : a.parameters) {
      checker.check_type(p.type, p.loc);
      if (!scope.insert(p.name).second) error_at(p.loc, "parameter '" + p.name + "' appears twice in '" + a.name + "'");
    }
    for (const auto& d : a.duration) checker.check_expr(d.value, scope, true);
    if (a.condition) checker.check_condition(*a.condition, scope, a.durative, false);
    if (a.effect) checker.check_effect(*a.effect, scope, a.durative, false);
  }
}

}  // namespace parex::pddl
