// parex-bench solve: the embedded planner on every problem of a corpus (domain.pddl and pNN.pddl
// per folder, POPF's pNN.popf.plan beside them where POPF solved it): solved or not, states
// expanded, time, makespan, and POPF's makespan from its plan as the checker measures it.
#pragma once

#include <string>

namespace parex::bench {

struct SolveOptions {
  std::string corpus;     // default: ../shared/corpus beside the source tree
  double timeout_s = 60;  // per problem
  std::string filter;     // only folders whose name contains this
  std::string out_dir = ".";
};

// Prints a row per problem and the summary; writes solve.csv. 0, or 2 when the corpus is missing.
int run_solve(const SolveOptions& options);

}  // namespace parex::bench
