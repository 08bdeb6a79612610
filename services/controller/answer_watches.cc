#include "services/controller/answer_watches.h"

#include <algorithm>

namespace quad::controller {

AnswerWatches::AnswerWatches(int64_t deadline_ns)
    : watches_(make(deadline_ns, std::make_index_sequence<kStateWriterSlots>{})) {}

services::DeadlineCounter::Gap AnswerWatches::answered(std::size_t slot, uint64_t seq,
                                                       bool final_state, int64_t now_ns) {
  Watch& w = watches_[clamp(slot)];
  services::DeadlineCounter::Gap g;
  if (seq == 0 || (w.have_answered && seq < w.last_answered_seq)) {
    w.deadline.reset();
    w.have_answered = false;
    if (seq == 0) return g;
  }
  g = w.deadline.published(now_ns);
  w.have_answered = true;
  w.last_answered_seq = seq;
  if (final_state) w.deadline.reset();
  return g;
}

void AnswerWatches::stateArrived(std::size_t slot, bool final_state) {
  const uint32_t bit = 1u << clamp(slot);
  const uint32_t f = flying_.load(std::memory_order_relaxed);
  flying_.store(final_state ? (f & ~bit) : (f | bit), std::memory_order_relaxed);
}

void AnswerWatches::forget(std::size_t slot) {
  Watch& w = watches_[clamp(slot)];
  w.deadline.reset();
  w.have_answered = false;
  w.last_answered_seq = 0;
  stateArrived(slot, /*final_state=*/true);
}

uint64_t AnswerWatches::misses() const {
  uint64_t n = 0;
  for (const Watch& w : watches_) n += w.deadline.misses();
  return n;
}

int64_t AnswerWatches::maxGapNs() const {
  int64_t m = 0;
  for (const Watch& w : watches_) m = std::max(m, w.deadline.maxGapNs());
  return m;
}

}  // namespace quad::controller
