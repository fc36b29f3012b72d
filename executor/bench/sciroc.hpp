// parex-bench sciroc: the paper's experiment in virtual time — SciRoc restaurant, 1-4 robots,
// bt vs timestamp vs sequential, durations drawn from N(3/4 t, 1/8 t), the same draws for all
// three modes of one run.
#pragma once

#include <cstdint>
#include <string>

namespace parex::bench {

struct SciRocOptions {
  std::string scenario_dir;  // configs/sciroc
  std::string out_dir = ".";
  int runs = 10;
  std::uint64_t seed = 1;
  std::string builder = "compact";
};

// Writes sciroc.csv, sciroc-time.svg and sciroc-share.svg into out_dir; prints the table.
// Returns 0, or 1 when a run failed.
int run_sciroc(const SciRocOptions& options);

}  // namespace parex::bench
