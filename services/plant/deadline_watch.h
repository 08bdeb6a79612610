#pragma once

// The state writer's deadline as the real-time plant sees it: the deadlines missed between two
// published states on the plant's own clock (services::DeadlineCounter), each gap's misses put
// down to what took the loop thread's time in it, and Fast DDS's own count passed through while
// the run lasts.
//
// A gap's misses are "queued" when the loop thread waited on the run queue for at least half the
// gap (CPU contention inside this OS) and "timer late" when its wake-up came late by at least
// half the gap beyond that wait (the timer fired late: interrupts held off, or the host did not
// run the VM); otherwise neither (it ran or was blocked, or nothing took half the gap).
//
// Threads: statePublished() from the loop thread; addDdsMisses() from any thread (the DDS
// listener); setCounting() from the loop thread; counts() from any thread.

#include <atomic>
#include <cstdint>
#include <optional>

#include "services/runtime/deadline_counter.h"

namespace quad::plant {

class DeadlineWatch {
 public:
  struct Counts {
    uint64_t misses = 0;  ///< deadlines passed without a state published (plant's clock)
    uint64_t queued = 0;
    uint64_t timer_late = 0;
    int64_t gap_max_ns = 0;   ///< longest time between two states published [ns]
    uint64_t dds_misses = 0;  ///< Fast DDS's offered-deadline misses while counting
  };

  /// `deadline_ns`: the state writer's deadline [ns]; 0 = none (nothing is watched, only the
  /// DDS count is kept). >= 0 (PlantCore checks it).
  explicit DeadlineWatch(int64_t deadline_ns) {
    if (deadline_ns > 0) counter_.emplace(deadline_ns);
  }

  /// A state was published at `steady_now_ns` [ns]; `run_queue_wait_ns` is the loop thread's
  /// total run-queue wait then (-1: unknown) and `wake_lateness_ns` how late it woke from its
  /// last sleep [ns] (0 if it did not sleep). The first call starts the watch.
  void statePublished(int64_t steady_now_ns, int64_t run_queue_wait_ns, int64_t wake_lateness_ns);
  /// Fast DDS reported `n` more offered-deadline misses; kept only while counting.
  void addDdsMisses(uint64_t n) {
    if (counting_.load(std::memory_order_relaxed)) {
      dds_misses_.fetch_add(n, std::memory_order_relaxed);
    }
  }
  /// Whether the run lasts: the silence before the first step and after the end is no miss.
  void setCounting(bool on) { counting_.store(on, std::memory_order_relaxed); }
  Counts counts() const;

 private:
  std::optional<services::DeadlineCounter> counter_;  // loop thread writes
  int64_t last_run_queue_ns_ = -1;                    // loop thread: its run-queue wait then
  std::atomic<uint64_t> queued_{0};
  std::atomic<uint64_t> timer_late_{0};
  std::atomic<uint64_t> dds_misses_{0};
  std::atomic<bool> counting_{false};
};

}  // namespace quad::plant
