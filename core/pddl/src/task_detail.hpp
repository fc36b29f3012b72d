// Private: helpers the Task's source files share.
#pragma once

#include <string>
#include <vector>

#include "parex/pddl/source.hpp"

namespace parex::pddl::detail {

[[noreturn]] inline void error_at(const SourceLoc& loc, const std::string& message) { throw ParseError(loc, message); }

inline std::string join_names(const std::string& head, const std::vector<std::string>& args) {
  std::string s = "(" + head;
  for (const auto& a : args) s += " " + a;
  return s + ")";
}

}  // namespace parex::pddl::detail
