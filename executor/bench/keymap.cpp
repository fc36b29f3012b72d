// parex-bench keymap (see keymap.hpp).
#include "keymap.hpp"

#include <fmt/core.h>

#include <chrono>
#include <memory>

#include "parex/bus/recent.hpp"
#include "rss.hpp"

namespace parex::bench {

int run_keymap(const KeymapOptions& o) {
  bus::BusOptions bo(o.domain_id, "parex-bench-keymap");
  bo.renewable = o.renew_every > 0;
  auto b = bus::make_bus(o.vendor, bo);
  auto group = [](const bus::ActionStatus& s) { return s.run_id; };
  auto writer = std::make_unique<bus::RotatingWriter<bus::ActionStatus>>(*b, static_cast<std::size_t>(o.keep), group);
  fmt::print("keymap: {} runs of {} keyed parex/status samples (2 states each), {} runs kept, {}, {}\n", o.runs, o.steps, o.keep,
             bus::to_string(o.vendor), o.renew_every > 0 ? fmt::format("bus renewed every {} runs", o.renew_every) : "one participant");
  fmt::print("{:>8} {:>9}\n", "runs", "RSS MB");
  double at_first = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r <= o.runs; ++r) {
    if (r % o.print_every == 0) {
      const double mb = rss_mb(0);
      if (r == o.print_every) at_first = mb;
      fmt::print("{:>8} {:>9.1f}\n", r, mb);
      std::fflush(stdout);
    }
    if (r == o.runs) break;
    // Bus::renew(): the participant is made again, the writers (and the runs they keep) stay.
    if (o.renew_every > 0 && r > 0 && r % o.renew_every == 0) b->renew();
    const std::string run = fmt::format("{:08x}-0000-4000-8000-{:012d}", r, r);
    for (int s = 0; s < o.steps; ++s) {
      bus::ActionStatus st;
      st.run_id = run;
      st.step_id = s;
      st.call_id = "keymap";
      st.agent_id = "a1";
      st.state = bus::ActionState::running;
      writer->write(st);
      st.state = bus::ActionState::succeeded;
      writer->write(st);
    }
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (o.runs > o.print_every) {
    fmt::print("growth after the first {} runs: {:.2f} kB per run ({:.0f} runs/s)\n", o.print_every,
               (rss_mb(0) - at_first) * 1024.0 / (o.runs - o.print_every), o.runs / secs);
  }
  return 0;
}

}  // namespace parex::bench
