// DDS domain ids of the tests. Each test process takes a block of its own (kBlockSize ids, a
// lock file per block), so tests run in parallel never meet. Keep this the only place that hands
// them out.
//
// Why not one fixed id per test: there are more tests than safe ids. Linux hands out ephemeral
// ports from 32768 up, and a domain id above 100 has its ports there (7400 + 250 D + 10 + 2 i).
// Cyclone DDS reads the socket it sends from, which the kernel binds to such a port; when that
// port is one another domain announces to, the two domains discover each other (DDSI tells
// domains apart only by port): a Fast DDS daemon on domain 110 can meet a Cyclone DDS one on
// 109. The blocks lie in kFirstPooled .. kLastPooled, below those ports.
#pragma once

namespace parex::test::domain {

inline constexpr int kFirstPooled = 1;  // 0 is every DDS tool's default: left alone
inline constexpr int kLastPooled = 80;  // 81 .. 100: the benches of tests/CMakeLists.txt
inline constexpr int kBlockSize = 8;

// Id `offset` (0 .. kBlockSize - 1) of this process's block. The block is taken on the first
// call and held until the process, and the children it started, exit; with none free for two
// minutes the process exits 1, saying so.
int id(int offset = 0);

// tests/CMakeLists.txt: bench.dds_rtt uses 90, bench.dispatch 84, bench.dispatch_secure 85,
// bench.daemon 86, bench.fleet 99 (and 100's ports), bench.keymap 88. Defaults of parex-bench:
// dds-rtt and its echo 82, dispatch 83, daemon 87, keymap 92, soak 94, fleet 96 (and 97's ports).

}  // namespace parex::test::domain
