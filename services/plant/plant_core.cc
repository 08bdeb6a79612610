#include "services/plant/plant_core.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "services/contract/codes.h"

namespace quad::plant {

namespace {

model::Quadrotor makeModel(const PlantCoreOptions& o) {
  if (!(o.dt_s > 0.0) || !std::isfinite(o.dt_s)) {
    throw std::invalid_argument("PlantCore: dt_s must be finite and > 0");
  }
  if (!o.x0.allFinite()) throw std::invalid_argument("PlantCore: x0 must be finite");
  model::validate(o.envelope);
  if (const model::EnvelopeViolation v = model::checkEnvelope(o.x0, o.envelope)) {
    throw std::invalid_argument("PlantCore: x0 outside the state envelope: " + model::describe(v));
  }
  if (o.failsafe_after_periods == 0) {
    throw std::invalid_argument("PlantCore: failsafe_after_periods must be >= 1");
  }
  if (o.steps < 0) throw std::invalid_argument("PlantCore: steps must be >= 0");
  if (o.delay_periods != 0 && !o.lockstep) {
    throw std::invalid_argument("PlantCore: delay_periods needs lockstep");
  }
  if (o.max_control_age_periods < 0 || o.max_control_age_periods > kMaxControlAgePeriods) {
    throw std::invalid_argument("PlantCore: max_control_age_periods must be in [0, " +
                                std::to_string(kMaxControlAgePeriods) + "]");
  }
  if (o.max_control_age_periods != 0 && o.lockstep) {
    throw std::invalid_argument("PlantCore: max_control_age_periods needs real time");
  }
  if (o.state_deadline_ns < 0) {
    throw std::invalid_argument("PlantCore: state_deadline_ns must be >= 0");
  }
  return model::Quadrotor(o.params, o.actuator);
}

}  // namespace

PlantCore::PlantCore(const PlantCoreOptions& options)
    : options_(options),
      model_(makeModel(options)),
      delay_(options.delay_periods),
      classifier_(options.vehicle_id, static_cast<uint64_t>(options.max_control_age_periods)),
      hold_(model::Input(options.params.m * options.params.g, 0.0, 0.0, 0.0),
            options.failsafe_after_periods, options.lockstep),
      deadline_(options.state_deadline_ns) {
  state_.seq = 0;
  state_.t = 0.0;
  state_.x = options_.x0;
  state_.flags = options_.lockstep ? contract::kStateLockstep : 0u;
}

model::Input PlantCore::failsafeInput() const {
  return hold_.failsafeInput();
}

ControlResult PlantCore::onControl(const ControlSample& c, int64_t steady_now_ns,
                                   int64_t system_now_ns) {
  ControlResult r;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopped_) {
      r = checkControlValues(c);
      r.open_seq = open_seq_;
      r.verdict = Verdict::kIgnored;
      return r;
    }
    // newest_taken matters only with a max age (the classifier ignores it otherwise).
    r = classifier_.classify(c, open_seq_, newestTakenLocked());
    const bool on_time = r.verdict == Verdict::kOnTime;
    const bool late_taken = r.verdict == Verdict::kLateTaken;
    if (!on_time && !late_taken && r.verdict != Verdict::kLate) return r;
    if (on_time || late_taken) {
      // Only a taken late answer can be replaced (by a newer one; an on-time slot is newest).
      if (slot_.valid) ++late_dropped_;
      slot_.valid = true;
      slot_.seq = c.state_seq;
      slot_.u = model::Input(c.u[0], c.u[1], c.u[2], c.u[3]);
      slot_.controller = c.controller;
    }
    LoopSampleData sample = makeLoopSample(c, !on_time, steady_now_ns, system_now_ns);
    // Another control writer answers on its own host's clock (a standby that took over).
    if (!clock_writer_ || *clock_writer_ != c.writer) {
      if (clock_writer_) one_way_.restartClock();
      clock_writer_ = c.writer;
    }
    one_way_.add(stats::TimeExchange{c.state_source_time_ns, c.state_reception_time_ns,
                                     c.source_time_ns, system_now_ns},
                 &sample.to_controller_ns, &sample.to_plant_ns);
    report_.record(sample);
    if (!on_time) return r;
  }
  answered_cv_.notify_all();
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

TrajectoryRow PlantCore::openRow(const Answer& answer) const {
  const CycleInput in = hold_.input(answer);
  return TrajectoryRow{state_.seq,      state_.t,      state_.x,   in.u,
                       in.answered_seq, in.controller, in.failsafe};
}

StepEvents PlantCore::step() {
  StepEvents ev;
  Answer taken;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const uint64_t n = open_seq_;
    // The loop runs from the first step: from here on, a silent writer is a deadline miss (the
    // start-up resends of state 0 are further apart than the deadline).
    if (n == 0 && !stopped_) deadline_.setCounting(true);
    if (slot_.valid && slot_.seq == n) taken = slot_;
    // A late answer taken in this cycle (max_control_age_periods > 0): the newest fresh one.
    const bool late = slot_.valid && slot_.seq < n;
    if (late) taken = slot_;
    if (options_.delay_periods > 0) taken = delay_.push(taken);
    ev = hold_.close(n, taken, late);
    slot_.valid = false;
    open_seq_ = n + 1;
    // Real time: nobody answers the final state; the run is over once it is published.
    if (!options_.lockstep && options_.steps > 0 &&
        open_seq_ >= static_cast<uint64_t>(options_.steps)) {
      stopped_ = true;
      deadline_.setCounting(false);
    }
  }

  const TrajectoryRow row = openRow(taken);
  if (sink_ != nullptr) sink_->append(row);

  // The same calls, in the same order, as sim::simulate.
  const model::Actuation act = model_.actuate(row.u);
  const model::State next = model_.step(state_.x, act, options_.dt_s);
  if (const model::EnvelopeViolation v = model::checkEnvelope(next, options_.envelope)) {
    // Terminal safe state: x_{n+1} is dropped, x_n stays the newest (and last) state.
    terminal_ = TerminalState{ev.seq, v, act.u};
    std::lock_guard<std::mutex> lock(mutex_);
    open_seq_ = ev.seq;
    envelope_exceeded_ = true;
    stopped_ = true;
    finished_ = true;
    deadline_.setCounting(false);
    return ev;
  }
  state_.x = next;
  state_.seq = ev.seq + 1;
  state_.t = static_cast<double>(state_.seq) * options_.dt_s;
  state_.u_applied = act.u;
  state_.answered_seq = hold_.held().valid ? hold_.held().seq : 0;
  state_.flags = (hold_.failsafe() ? contract::kStateFailsafe : 0u) |
                 (act.saturated ? contract::kStateSaturated : 0u) |
                 (options_.lockstep ? contract::kStateLockstep : 0u);
  return ev;
}

bool PlantCore::finish() {
  Answer taken;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (finished_) return false;
    stopped_ = true;
    finished_ = true;
    deadline_.setCounting(false);
    if (options_.lockstep && slot_.valid && slot_.seq == open_seq_) {
      taken = options_.delay_periods > 0 ? delay_.push(slot_) : slot_;
      hold_.acceptFinal();
      slot_.valid = false;
    } else if (slot_.valid && slot_.seq < open_seq_) {
      ++late_dropped_;  // a late answer taken for a cycle that is never stepped
      slot_.valid = false;
    }
  }
  if (sink_ != nullptr) sink_->append(openRow(taken));
  return taken.valid;
}

void PlantCore::noteOverrun() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++overruns_;
}

void PlantCore::statePublished(int64_t steady_now_ns, int64_t run_queue_wait_ns,
                               int64_t wake_lateness_ns) {
  deadline_.statePublished(steady_now_ns, run_queue_wait_ns, wake_lateness_ns);
}

void PlantCore::noteResend() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++states_resent_;
}

Counters PlantCore::countersLocked() const {
  Counters c;
  c.cycles = open_seq_;
  c.sim_time_s = static_cast<double>(open_seq_) * options_.dt_s;
  const ControlClassifier::Counts& verdicts = classifier_.counts();
  c.controls_late = verdicts.late + late_dropped_;
  c.controls_duplicate = verdicts.duplicate;
  c.controls_rejected = verdicts.rejected;
  c.wrong_vehicle = verdicts.wrong_vehicle;
  const InputHold::Counts& hold = hold_.counts();
  c.controls_on_time = hold.on_time;
  c.controls_applied_late = hold.applied_late;
  c.controls_missing = hold.missing;
  c.failsafe_entries = hold.failsafe_entries;
  c.failsafe_exits = hold.failsafe_exits;
  c.failsafe_cycles = hold.failsafe_cycles;
  c.failsafe_active = hold_.failsafe();
  c.states_resent = states_resent_;
  c.samples_dropped = report_.dropped();
  c.overruns = overruns_;
  const DeadlineWatch::Counts deadline = deadline_.counts();
  c.deadline_misses = deadline.misses;
  c.dds_deadline_misses = deadline.dds_misses;
  c.deadline_misses_queued = deadline.queued;
  c.deadline_misses_timer_late = deadline.timer_late;
  c.state_gap_max_ns = deadline.gap_max_ns;
  c.state_envelope_exceeded = envelope_exceeded_;
  return c;
}

int64_t PlantCore::newestTakenLocked() const {
  if (slot_.valid) return static_cast<int64_t>(slot_.seq);
  return hold_.held().valid ? static_cast<int64_t>(hold_.held().seq) : -1;
}

Counters PlantCore::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return countersLocked();
}

ReportBatch PlantCore::takeReport() {
  std::lock_guard<std::mutex> lock(mutex_);
  const LoopReportBuffer::Batch samples = report_.take();
  ReportBatch batch;
  batch.samples = samples.samples;
  batch.count = samples.count;
  batch.counters = countersLocked();
  batch.clock = one_way_.clock().estimate();
  return batch;
}

OneWayReport PlantCore::oneWay() const {
  std::lock_guard<std::mutex> lock(mutex_);
  OneWayReport r;
  const stats::ClockOffsetEstimator& clock = one_way_.clock();
  r.clock = clock.estimate();
  r.to_controller = stats::summarize(one_way_.forward());
  r.to_plant = stats::summarize(one_way_.backward());
  r.largest_bound_ns = one_way_.largestBoundUsedNs();
  r.exchanges_refused = clock.rejected(stats::ExchangeVerdict::kNotCausal) +
                        clock.rejected(stats::ExchangeVerdict::kTooOld) +
                        clock.rejected(stats::ExchangeVerdict::kOverflow);
  r.delays_negative = one_way_.forward().rejectedCount() + one_way_.backward().rejectedCount();
  r.clock_restarts = one_way_.clockRestarts();
  return r;
}

stats::Summary PlantCore::latency() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return report_.latency();
}

}  // namespace quad::plant
