#include "services/plant/plant_core.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace quad::plant {

const char* controllerName(uint8_t controller) {
  switch (controller) {
    case kControllerClassic: return "classic";
    case kControllerModified: return "modified";
    default: return "none";
  }
}

ControlResult checkControlValues(const ControlSample& c) {
  ControlResult r;
  r.verdict = Verdict::kOnTime;  // provisional: the values are acceptable
  for (int i = 0; i < 4; ++i) {
    const double v = c.u[static_cast<std::size_t>(i)];
    RejectReason reason = RejectReason::kNone;
    if (!std::isfinite(v)) {
      reason = RejectReason::kNotFinite;
    } else if (std::abs(v) > kMaxAbsInput) {
      reason = RejectReason::kTooLarge;
    } else if (i == 0 && v < 0.0) {
      reason = RejectReason::kNegativeThrust;
    }
    if (reason != RejectReason::kNone) {
      r.verdict = Verdict::kRejectedValue;
      r.reason = reason;
      r.field = i;
      r.value = v;
      return r;
    }
  }
  if (c.controller != kControllerClassic && c.controller != kControllerModified) {
    r.verdict = Verdict::kRejectedValue;
    r.reason = RejectReason::kUnknownController;
    r.field = -1;
    r.value = c.controller;
  }
  return r;
}

const char* rejectRule(RejectReason reason) {
  switch (reason) {
    case RejectReason::kNotFinite: return "must be finite";
    case RejectReason::kNegativeThrust: return "the collective thrust must be >= 0 [N]";
    case RejectReason::kTooLarge: return "|u| must be <= 1e6";
    case RejectReason::kUnknownController:
      return "must be CONTROLLER_CLASSIC (0) or CONTROLLER_MODIFIED (1)";
    case RejectReason::kNone: break;
  }
  return "";
}

namespace {

model::Quadrotor makeModel(const PlantCoreOptions& o) {
  if (!(o.dt_s > 0.0) || !std::isfinite(o.dt_s)) {
    throw std::invalid_argument("PlantCore: dt_s must be finite and > 0");
  }
  if (!o.x0.allFinite()) throw std::invalid_argument("PlantCore: x0 must be finite");
  if (o.failsafe_after_periods == 0) {
    throw std::invalid_argument("PlantCore: failsafe_after_periods must be >= 1");
  }
  if (o.steps < 0) throw std::invalid_argument("PlantCore: steps must be >= 0");
  if (o.state_deadline_ns < 0) {
    throw std::invalid_argument("PlantCore: state_deadline_ns must be >= 0");
  }
  return model::Quadrotor(o.params, o.actuator);
}

}  // namespace

PlantCore::PlantCore(const PlantCoreOptions& options)
    : options_(options),
      model_(makeModel(options)),
      failsafe_u_(options.params.m * options.params.g, 0.0, 0.0, 0.0) {
  state_.seq = 0;
  state_.t = 0.0;
  state_.x = options_.x0;
  state_.flags = options_.lockstep ? kFlagLockstep : 0u;
  if (options_.state_deadline_ns > 0) state_deadline_.emplace(options_.state_deadline_ns);
}

model::Input PlantCore::failsafeInput() const {
  return failsafe_u_;
}

bool PlantCore::answeredLocked(uint64_t s) const {
  if (!any_answered_ || s > max_answered_) return false;
  const uint64_t back = max_answered_ - s;
  if (back >= kAnsweredWindow) return true;  // beyond the window: s <= the newest answered
  return ((answered_bits_ >> back) & 1u) != 0;
}

void PlantCore::markAnsweredLocked(uint64_t s) {
  if (!any_answered_) {
    any_answered_ = true;
    max_answered_ = s;
    answered_bits_ = 1;
    return;
  }
  if (s > max_answered_) {
    const uint64_t shift = s - max_answered_;
    answered_bits_ = shift >= kAnsweredWindow ? 0 : answered_bits_ << shift;
    answered_bits_ |= 1;
    max_answered_ = s;
    return;
  }
  const uint64_t back = max_answered_ - s;
  if (back < kAnsweredWindow) answered_bits_ |= uint64_t{1} << back;
}

void PlantCore::recordSampleLocked(const LoopSampleData& sample) {
  latency_.record(sample.loop_latency_ns);
  if (sample_count_ < kMaxReportSamples) {
    sample_buffers_[active_buffer_][sample_count_++] = sample;
  } else {
    ++counters_.samples_dropped;
  }
}

ControlResult PlantCore::onControl(const ControlSample& c, int64_t steady_now_ns,
                                   int64_t system_now_ns) {
  ControlResult r = checkControlValues(c);
  bool notify = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    r.open_seq = open_seq_;
    if (stopped_) {
      r.verdict = Verdict::kIgnored;
      return r;
    }
    if (c.vehicle_id != options_.vehicle_id) {
      r.verdict = Verdict::kWrongVehicle;
      ++counters_.wrong_vehicle;
      return r;
    }
    if (r.verdict == Verdict::kRejectedValue) {
      ++counters_.controls_rejected;
      return r;
    }
    const uint64_t s = c.state_seq;
    if (s > open_seq_) {
      r.verdict = Verdict::kRejectedFuture;
      ++counters_.controls_rejected;
      return r;
    }
    if (answeredLocked(s)) {
      r.verdict = Verdict::kDuplicate;
      ++counters_.controls_duplicate;
      return r;
    }
    markAnsweredLocked(s);
    LoopSampleData sample;
    sample.seq = s;
    // The echoed stamp comes from the network: a value that is not one of our past stamps gives
    // no latency (-1, rejected by the histogram and counted there), never an overflow.
    sample.loop_latency_ns = (c.state_stamp_ns > 0 && c.state_stamp_ns <= steady_now_ns)
                                 ? steady_now_ns - c.state_stamp_ns
                                 : -1;
    int64_t one_way = 0;
    sample.control_one_way_ns =
        __builtin_sub_overflow(system_now_ns, c.source_time_ns, &one_way) ? -1 : one_way;
    sample.solve_time_ns = c.solve_time_ns;
    sample.controller = c.controller;
    if (s == open_seq_) {
      r.verdict = Verdict::kOnTime;
      slot_.valid = true;
      slot_.seq = s;
      slot_.u = model::Input(c.u[0], c.u[1], c.u[2], c.u[3]);
      slot_.controller = c.controller;
      sample.late = false;
      notify = true;
    } else {
      r.verdict = Verdict::kLate;
      ++counters_.controls_late;
      sample.late = true;
    }
    recordSampleLocked(sample);
  }
  if (notify) answered_cv_.notify_all();
  return r;
}

bool PlantCore::hasAnswer() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return slot_.valid && slot_.seq == open_seq_;
}

bool PlantCore::waitForAnswer(std::chrono::steady_clock::time_point deadline) {
  std::unique_lock<std::mutex> lock(mutex_);
  return answered_cv_.wait_until(lock, deadline,
                                 [this] { return slot_.valid && slot_.seq == open_seq_; });
}

StepEvents PlantCore::step() {
  StepEvents ev;
  Slot taken;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const uint64_t n = open_seq_;
    ev.seq = n;
    // The loop runs from the first step: from here on, a silent writer is a deadline miss (the
    // start-up resends of state 0 are 10 ms apart, longer than the deadline).
    if (n == 0 && !stopped_) counting_deadlines_.store(true, std::memory_order_relaxed);
    if (slot_.valid && slot_.seq == n) {
      taken = slot_;
      ev.on_time = true;
      ++counters_.controls_on_time;
      missing_run_ = 0;
      if (failsafe_) {
        failsafe_ = false;
        ++counters_.failsafe_exits;
        ev.failsafe_left = true;
      }
    } else {
      ++counters_.controls_missing;
      ++missing_run_;
      if (!options_.lockstep && !failsafe_ && missing_run_ >= options_.failsafe_after_periods) {
        failsafe_ = true;
        ++counters_.failsafe_entries;
        ev.failsafe_entered = true;
      }
    }
    ev.missing_run = missing_run_;
    slot_.valid = false;
    if (failsafe_) ++counters_.failsafe_cycles;
    open_seq_ = n + 1;
    counters_.cycles = n + 1;
    counters_.sim_time_s = static_cast<double>(n + 1) * options_.dt_s;
    // Real time: nobody answers the final state; the run is over once it is published.
    if (!options_.lockstep && options_.steps > 0 &&
        open_seq_ >= static_cast<uint64_t>(options_.steps)) {
      stopped_ = true;
      counting_deadlines_.store(false, std::memory_order_relaxed);
    }
  }

  if (ev.on_time) held_ = {true, taken.seq, taken.u, taken.controller};
  if (ev.failsafe_left) {
    ev.failsafe_run = failsafe_run_;
    failsafe_run_ = 0;
  }
  ev.held_answered_seq = held_.valid ? static_cast<int64_t>(held_.seq) : -1;

  TrajectoryRow row;
  row.seq = ev.seq;
  row.t = state_.t;
  row.x = state_.x;
  if (failsafe_) {
    ++failsafe_run_;
    row.u = failsafe_u_;
    row.failsafe = true;
  } else if (held_.valid) {
    row.u = held_.u;
    row.answered_seq = static_cast<int64_t>(held_.seq);
    row.controller = held_.controller;
  } else {
    row.u = failsafe_u_;  // no control ever received: hover thrust (not reached from the runner)
  }
  if (sink_ != nullptr) sink_->append(row);

  // The same calls, in the same order, as sim::simulate.
  const model::Actuation act = model_.actuate(row.u);
  state_.x = model_.step(state_.x, act, options_.dt_s);
  state_.seq = ev.seq + 1;
  state_.t = static_cast<double>(state_.seq) * options_.dt_s;
  state_.u_applied = act.u;
  state_.answered_seq = held_.valid ? held_.seq : 0;
  state_.flags = (failsafe_ ? kFlagFailsafe : 0u) | (act.saturated ? kFlagSaturated : 0u) |
                 (options_.lockstep ? kFlagLockstep : 0u);
  return ev;
}

bool PlantCore::finish() {
  Slot taken;
  bool took = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (finished_) return false;
    stopped_ = true;
    finished_ = true;
    counting_deadlines_.store(false, std::memory_order_relaxed);
    if (options_.lockstep && slot_.valid && slot_.seq == open_seq_) {
      taken = slot_;
      took = true;
      ++counters_.controls_on_time;
      slot_.valid = false;
    }
  }
  TrajectoryRow row;
  row.seq = state_.seq;
  row.t = state_.t;
  row.x = state_.x;
  if (took) {
    row.u = taken.u;
    row.answered_seq = static_cast<int64_t>(taken.seq);
    row.controller = taken.controller;
  } else if (failsafe_) {
    row.u = failsafe_u_;
    row.failsafe = true;
  } else if (held_.valid) {
    row.u = held_.u;
    row.answered_seq = static_cast<int64_t>(held_.seq);
    row.controller = held_.controller;
  } else {
    row.u = failsafe_u_;
  }
  if (sink_ != nullptr) sink_->append(row);
  return took;
}

void PlantCore::noteOverrun() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++counters_.overruns;
}

void PlantCore::statePublished(int64_t steady_now_ns, int64_t run_queue_wait_ns,
                               int64_t wake_lateness_ns) {
  if (!state_deadline_) return;
  const services::DeadlineCounter::Gap g = state_deadline_->published(steady_now_ns);
  if (g.missed > 0 && run_queue_wait_ns >= 0 && last_run_queue_ns_ >= 0) {
    const int64_t queued = run_queue_wait_ns - last_run_queue_ns_;
    if (2 * queued >= g.gap_ns) {
      deadline_misses_queued_.fetch_add(g.missed, std::memory_order_relaxed);
    } else if (2 * (wake_lateness_ns - std::max<int64_t>(0, queued)) >= g.gap_ns) {
      deadline_misses_timer_late_.fetch_add(g.missed, std::memory_order_relaxed);
    }
  }
  last_run_queue_ns_ = run_queue_wait_ns;
}

void PlantCore::noteResend() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++counters_.states_resent;
}

Counters PlantCore::countersLocked() const {
  Counters c = counters_;
  c.failsafe_active = failsafe_;
  c.dds_deadline_misses = dds_deadline_misses_.load(std::memory_order_relaxed);
  if (state_deadline_) {
    c.deadline_misses = state_deadline_->misses();
    c.state_gap_max_ns = state_deadline_->maxGapNs();
    c.deadline_misses_queued = deadline_misses_queued_.load(std::memory_order_relaxed);
    c.deadline_misses_timer_late = deadline_misses_timer_late_.load(std::memory_order_relaxed);
  }
  return c;
}

Counters PlantCore::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return countersLocked();
}

ReportBatch PlantCore::takeReport() {
  std::lock_guard<std::mutex> lock(mutex_);
  ReportBatch batch;
  batch.samples = sample_buffers_[active_buffer_].data();
  batch.count = sample_count_;
  batch.counters = countersLocked();
  active_buffer_ ^= 1u;
  sample_count_ = 0;
  return batch;
}

stats::Summary PlantCore::latency() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats::summarize(latency_);
}

}  // namespace quad::plant
