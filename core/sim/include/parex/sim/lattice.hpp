// Generated plans for fleet-scale benchmarks and tests: a lattice of `width` columns and
// `depth` layers of one-second steps, where step (k, j) needs the outputs of steps (k-1, j)
// and (k-1, j+1 mod width) of the layer before. Its critical path at planned durations is
// `depth` plan seconds, whatever the width. Steps are either interchangeable (any agent can
// do any of them: `work ?a ?b ?out`) or bound to the robot of their column (`work ?r ?a ?b ?out`,
// robot r<j+1>).
#pragma once

#include <string>
#include <vector>

namespace parex::sim {

struct Lattice {
  int width = 20;
  int depth = 50;
  bool robot_bound = false;
};

struct LatticeFiles {
  std::string domain, problem, plan;  // PDDL texts and a POPF-form plan
};

LatticeFiles make_lattice(const Lattice& l);
// What each agent of a fleet of `agents` may do: "work * * *" for interchangeable steps,
// "work r<i> * * *" for robot-bound ones (agent i-1 is robot r<i>).
std::vector<std::string> lattice_capabilities(const Lattice& l, int agent_index);
// The agent ids of such a fleet: a1 .. aN.
std::string lattice_agent_id(int agent_index);

}  // namespace parex::sim
