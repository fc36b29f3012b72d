// The generated lattice plans (see lattice.hpp).
#include "parex/sim/lattice.hpp"

#include <cstdio>

namespace parex::sim {

namespace {

std::string token(int layer, int column) { return "t" + std::to_string(layer) + "_" + std::to_string(column); }
std::string robot(int column) { return "r" + std::to_string(column + 1); }

}  // namespace

LatticeFiles make_lattice(const Lattice& l) {
  LatticeFiles f;
  f.domain = std::string("(define (domain lattice)\n (:requirements :typing :durative-actions)\n (:types token robot)\n") +
             " (:predicates (done ?t - token))\n (:durative-action work\n  :parameters (" + (l.robot_bound ? "?r - robot " : "") +
             "?a ?b ?out - token)\n  :duration (= ?duration 1)\n" +
             "  :condition (and (at start (done ?a)) (at start (done ?b)))\n  :effect (at end (done ?out))))\n";
  std::string objects, init, goal;
  for (int k = 0; k <= l.depth; ++k) {
    for (int j = 0; j < l.width; ++j) objects += " " + token(k, j);
  }
  objects += " - token";
  if (l.robot_bound) {
    for (int j = 0; j < l.width; ++j) objects += " " + robot(j);
    objects += " - robot";
  }
  for (int j = 0; j < l.width; ++j) init += " (done " + token(0, j) + ")";
  for (int j = 0; j < l.width; ++j) goal += " (done " + token(l.depth, j) + ")";
  f.problem = "(define (problem lattice-" + std::to_string(l.width) + "x" + std::to_string(l.depth) + ") (:domain lattice)\n (:objects" +
              objects + ")\n (:init" + init + ")\n (:goal (and" + goal + ")))\n";
  for (int k = 1; k <= l.depth; ++k) {
    char start[32];
    std::snprintf(start, sizeof start, "%.3f", (k - 1) * 1.001);  // POPF's 0.001 between an END and the START it enables
    for (int j = 0; j < l.width; ++j) {
      f.plan += std::string(start) + ": (work " + (l.robot_bound ? robot(j) + " " : "") + token(k - 1, j) + " " +
                token(k - 1, (j + 1) % l.width) + " " + token(k, j) + ")  [1.000]\n";
    }
  }
  return f;
}

std::vector<std::string> lattice_capabilities(const Lattice& l, int agent_index) {
  if (!l.robot_bound) return {"work * * *"};
  return {"work " + robot(agent_index) + " * * *"};
}

std::string lattice_agent_id(int agent_index) { return "a" + std::to_string(agent_index + 1); }

}  // namespace parex::sim
