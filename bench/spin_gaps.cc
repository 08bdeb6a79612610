// spin_gaps: how long this machine takes a CPU away from a thread that never sleeps. Each of
// --threads threads reads CLOCK_MONOTONIC in a tight loop for --seconds and records every gap
// between two consecutive reads: a gap is time in which the thread did not run, because this
// guest's scheduler ran something else on its CPU or because the host did not run the virtual
// CPU at all. With as many spinning threads as CPUs the machine is saturated, which is what a
// flood test does to it (docs/benchmarks.md, Where the deadline misses come from).
//
// Prints key=value lines per thread (thread<i>_max_gap_ms, thread<i>_gaps_over_1ms /
// _over_10ms / _over_50ms) and their maxima over the threads; --help for the flags.
#include <time.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "services/runtime/cli.h"
#include "services/runtime/clock.h"
#include "services/runtime/startup.h"

namespace {

using quad::services::steadyNowNs;

struct Gaps {
  int64_t max_ns = 0;
  uint64_t over_1ms = 0, over_10ms = 0, over_50ms = 0;
};

Gaps spin(int64_t duration_ns) {
  Gaps g;
  const int64_t end = steadyNowNs() + duration_ns;
  int64_t last = steadyNowNs();
  for (;;) {
    const int64_t now = steadyNowNs();
    const int64_t gap = now - last;
    last = now;
    g.max_ns = std::max(g.max_ns, gap);
    if (gap > 1'000'000) ++g.over_1ms;
    if (gap > 10'000'000) ++g.over_10ms;
    if (gap > 50'000'000) ++g.over_50ms;
    if (now > end) return g;
  }
}

int run(int argc, char** argv) {
  std::string seconds_text = "10", threads_text;
  const unsigned cpus = std::max(1u, std::thread::hardware_concurrency());
  quad::services::ArgParser args(
      "spin_gaps",
      "spin_gaps: the longest times a never-sleeping thread is not run\n"
      "usage: spin_gaps [--seconds S] [--threads N]\n"
      "  --seconds S   how long each thread spins, (0, 3600] (default 10)\n"
      "  --threads N   spinning threads, [1, 64] (default: the CPUs, " +
          std::to_string(cpus) + " here, which saturates the machine)\n");
  args.option("--seconds", &seconds_text);
  args.option("--threads", &threads_text);
  args.parse(argc, argv);
  const double seconds =
      quad::services::parseNumber("--seconds", seconds_text, 1e-3, 3600, "seconds in (0, 3600]");
  const auto threads = threads_text.empty()
                           ? cpus
                           : static_cast<unsigned>(quad::services::parseNumber(
                                 "--threads", threads_text, 1, 64, "an integer in [1, 64]"));
  std::vector<Gaps> gaps(threads);
  std::vector<std::thread> workers;
  for (unsigned i = 0; i < threads; ++i) {
    workers.emplace_back(
        [&gaps, i, seconds] { gaps[i] = spin(static_cast<int64_t>(seconds * 1e9)); });
  }
  for (auto& w : workers) w.join();
  Gaps all;
  std::printf("threads=%u\nseconds=%g\n", threads, seconds);
  for (unsigned i = 0; i < threads; ++i) {
    const Gaps& g = gaps[i];
    std::printf(
        "thread%u_max_gap_ms=%.1f\nthread%u_gaps_over_1ms=%llu\nthread%u_gaps_over_10ms=%llu\n"
        "thread%u_gaps_over_50ms=%llu\n",
        i, static_cast<double>(g.max_ns) / 1e6, i, static_cast<unsigned long long>(g.over_1ms), i,
        static_cast<unsigned long long>(g.over_10ms), i,
        static_cast<unsigned long long>(g.over_50ms));
    all.max_ns = std::max(all.max_ns, g.max_ns);
    all.over_50ms += g.over_50ms;
  }
  std::printf("max_gap_ms=%.1f\ngaps_over_50ms=%llu\n", static_cast<double>(all.max_ns) / 1e6,
              static_cast<unsigned long long>(all.over_50ms));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return quad::services::runMain(
      "spin_gaps", [&] { return run(argc, argv); }, quad::services::Signals::kDefault);
}
