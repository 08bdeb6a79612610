#pragma once

// A writer's DEADLINE kept on its own clock. The DDS DEADLINE QoS promises a sample at least
// once per period; this counts the periods that passed without one, from the times of the
// writer's own publications, one miss per full period elapsed: a 12 ms gap at a 5 ms deadline
// is 2 misses, a gap of exactly 5 ms none (as the DDS specification counts
// offered-deadline-missed).
//
// Why not Fast DDS's own count: in Fast DDS 2.9 it fires early (the timer rounds the time left
// down to whole ms) and counts a stall of the whole process once; see docs/benchmarks.md, Fast
// DDS deadline count. The services report it beside this one, as dds_deadline_misses.
//
// Threads: published() and reset() from one thread (the writer's); misses() and maxGapNs()
// from any thread.

#include <atomic>
#include <cstdint>
#include <stdexcept>

namespace quad::services {

class DeadlineCounter {
 public:
  /// `period_ns`: the deadline [ns], > 0; throws std::invalid_argument otherwise.
  explicit DeadlineCounter(int64_t period_ns) : period_ns_(period_ns) {
    if (period_ns <= 0) {
      throw std::invalid_argument("DeadlineCounter: the deadline must be > 0 ns");
    }
  }

  /// What one publication found: the time since the previous one of the watch and the
  /// deadlines that passed in it.
  struct Gap {
    int64_t gap_ns = 0;   ///< 0 if this publication started the watch
    uint64_t missed = 0;  ///< deadlines this gap missed
  };

  /// A sample was written at `now_ns` (a steady clock [ns]). The first call after construction
  /// or reset() starts the watch; a time before the newest one counts no gap (and the next gap
  /// is measured from the newest).
  Gap published(int64_t now_ns) {
    Gap g;
    if (watching_) {
      g.gap_ns = now_ns - last_ns_;
      if (g.gap_ns > period_ns_) {
        g.missed =
            static_cast<uint64_t>(g.gap_ns / period_ns_) - (g.gap_ns % period_ns_ == 0 ? 1u : 0u);
        misses_.fetch_add(g.missed, std::memory_order_relaxed);
      }
      if (g.gap_ns > max_gap_ns_.load(std::memory_order_relaxed)) {
        max_gap_ns_.store(g.gap_ns, std::memory_order_relaxed);
      }
    }
    if (!watching_ || now_ns > last_ns_) last_ns_ = now_ns;
    watching_ = true;
    return g;
  }

  /// The writer has nothing to publish from now on (end of a run): the next publication starts
  /// a new watch, the time in between is no miss. The counts are kept.
  void reset() { watching_ = false; }

  uint64_t misses() const { return misses_.load(std::memory_order_relaxed); }
  /// Longest time between two publications of one watch [ns] (0 before the second).
  int64_t maxGapNs() const { return max_gap_ns_.load(std::memory_order_relaxed); }
  int64_t periodNs() const { return period_ns_; }

 private:
  const int64_t period_ns_;
  bool watching_ = false;
  int64_t last_ns_ = 0;
  std::atomic<uint64_t> misses_{0};
  std::atomic<int64_t> max_gap_ns_{0};
};

}  // namespace quad::services
