// parex-bench award: the batch award's assignment solver alone, on random batches of steps by
// agents (each agent's start after its work plus a duration), beside LEMON's network simplex on
// the same matrices: milliseconds per solve, and whether their totals agree.
#pragma once

#include <vector>

namespace parex::bench {

struct AwardOptions {
  std::vector<int> sizes{100, 1000};  // square batches: steps = agents
  int repeats = 5;                    // matrices per size (the median time is reported)
  bool lemon = true;                  // also solve each with LEMON
};

int run_award(const AwardOptions& options);

}  // namespace parex::bench
