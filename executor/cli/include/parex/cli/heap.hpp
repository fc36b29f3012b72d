// The heap of a long-lived process whose bus is renewed (Bus::renew, Cyclone DDS).
#pragma once

#include <malloc.h>

namespace parex::cli {

// Call before the bus is made. A renewal frees the old domain's memory from threads that are
// then gone, into glibc's per-thread arenas, where the new domain's threads may never reuse it.
// Measured with `parex-bench soak --runs 4000 --dds cyclonedds`: the daemon at 83-98 MB with
// glibc's default arenas (8 per core), 43 MB with two.
inline void few_malloc_arenas() { mallopt(M_ARENA_MAX, 2); }

}  // namespace parex::cli
