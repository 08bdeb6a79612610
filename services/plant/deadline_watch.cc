#include "services/plant/deadline_watch.h"

#include <algorithm>

namespace quad::plant {

void DeadlineWatch::statePublished(int64_t steady_now_ns, int64_t run_queue_wait_ns,
                                   int64_t wake_lateness_ns) {
  if (!counter_) return;
  const services::DeadlineCounter::Gap g = counter_->published(steady_now_ns);
  if (g.missed > 0 && run_queue_wait_ns >= 0 && last_run_queue_ns_ >= 0) {
    const int64_t queued = run_queue_wait_ns - last_run_queue_ns_;
    if (2 * queued >= g.gap_ns) {
      queued_.fetch_add(g.missed, std::memory_order_relaxed);
    } else if (2 * (wake_lateness_ns - std::max<int64_t>(0, queued)) >= g.gap_ns) {
      timer_late_.fetch_add(g.missed, std::memory_order_relaxed);
    }
  }
  last_run_queue_ns_ = run_queue_wait_ns;
}

DeadlineWatch::Counts DeadlineWatch::counts() const {
  Counts c;
  c.dds_misses = dds_misses_.load(std::memory_order_relaxed);
  if (counter_) {
    c.misses = counter_->misses();
    c.gap_max_ns = counter_->maxGapNs();
    c.queued = queued_.load(std::memory_order_relaxed);
    c.timer_late = timer_late_.load(std::memory_order_relaxed);
  }
  return c;
}

}  // namespace quad::plant
