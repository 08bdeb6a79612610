#include "services/controller/state_writers.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace quad::controller {

namespace {

// Single-writer counters: a load and a store, no read-modify-write on the control path.
inline void bump(std::atomic<uint64_t>& c) {
  c.store(c.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
}

}  // namespace

StateWriters::StateWriters(double rate_hz, double burst, double demoted_rate_hz)
    : rate_per_ns_(rate_hz * 1e-9),
      burst_(burst),
      demoted_rate_per_ns_(demoted_rate_hz * 1e-9) {
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz) || !(burst >= 1.0) || !std::isfinite(burst)) {
    throw std::invalid_argument("StateWriters: rate_hz must be > 0 and burst >= 1, both finite");
  }
  if (!(demoted_rate_hz > 0.0) || !(demoted_rate_hz <= rate_hz)) {
    throw std::invalid_argument("StateWriters: demoted_rate_hz must be in (0, rate_hz]");
  }
}

void StateWriters::demote(std::size_t slot, int64_t now_ns) {
  Slot& s = slots_[std::min(slot, kMaxStateWriters)];
  if (!(s.demoted && now_ns < s.demoted_until_ns)) {
    bump(demotions_);
    s.tokens = std::min(s.tokens, 1.0);
  }
  s.demoted = true;
  s.demoted_until_ns = now_ns + kDemotionNs;
}

bool StateWriters::take(Slot& s, int64_t now_ns) {
  const double elapsed = static_cast<double>(std::max<int64_t>(0, now_ns - s.last_ns));
  if (s.demoted && now_ns >= s.demoted_until_ns) s.demoted = false;
  if (s.demoted) {
    s.tokens = std::min(1.0, s.tokens + elapsed * demoted_rate_per_ns_);
  } else {
    s.tokens = std::min(burst_, s.tokens + elapsed * rate_per_ns_);
  }
  s.last_ns = now_ns;
  if (s.tokens < 1.0 - 1e-9) {  // (a token refilled in steps may sum to 1 - ulp)
    bump(dropped_);
    return false;
  }
  s.tokens -= 1.0;
  return true;
}

StateWriters::Admission StateWriters::onState(const WriterKey& writer, int64_t now_ns) {
  Admission a;
  std::size_t free_slot = kMaxStateWriters;
  std::size_t idle_slot = kMaxStateWriters;
  for (std::size_t i = 0; i < kMaxStateWriters; ++i) {
    Slot& s = slots_[i];
    if (s.used && s.key == writer) {
      a.slot = i;
      a.admitted = take(s, now_ns);
      return a;
    }
    if (!s.used) {
      if (free_slot == kMaxStateWriters) free_slot = i;
    } else if (now_ns - s.last_ns >= kWriterIdleNs &&
               (idle_slot == kMaxStateWriters || s.last_ns < slots_[idle_slot].last_ns)) {
      idle_slot = i;
    }
  }
  const std::size_t slot = free_slot != kMaxStateWriters ? free_slot : idle_slot;
  if (slot == kMaxStateWriters) {
    bump(overflows_);
    Slot& o = slots_[kMaxStateWriters];
    if (!o.used) {
      o.used = true;
      o.last_ns = now_ns;
      o.tokens = burst_;
      a.fresh = true;
    }
    a.slot = kMaxStateWriters;
    a.admitted = take(o, now_ns);
    return a;
  }
  Slot& s = slots_[slot];
  s.used = true;
  s.key = writer;
  s.last_ns = now_ns;
  s.tokens = burst_;
  s.demoted = false;
  bump(seen_);
  a.slot = slot;
  a.fresh = true;
  a.admitted = take(s, now_ns);
  return a;
}

}  // namespace quad::controller
