// Private: helpers the Task's source files share.
#pragma once

#include <string>
#include <vector>

#include "parex/pddl/source.hpp"
#include "parex/pddl/task.hpp"

namespace parex::pddl::detail {

[[noreturn]] inline void error_at(const SourceLoc& loc, const std::string& message) { throw ParseError(loc, message); }

inline std::string join_names(const std::string& head, const std::vector<std::string>& args) {
  std::string s = "(" + head;
  for (const auto& a : args) s += " " + a;
  return s + ")";
}

}  // namespace parex::pddl::detail

namespace parex::pddl {

// Calls f with every type-consistent binding of `vars` (from the i-th) added to `env`.
template <class F>
void Task::for_each_binding(const std::vector<TypedName>& vars, Env env, std::size_t i, F&& f) {
  if (i == vars.size()) {
    f(env);
    return;
  }
  for (ObjectId o : objects_of_type(vars[i].type)) {
    env[vars[i].name] = o;
    for_each_binding(vars, env, i + 1, f);
  }
}

}  // namespace parex::pddl
