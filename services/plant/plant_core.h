#pragma once

// The plant's cycle logic without middleware: the quadrotor model and its state, composed with
// the parts that classify every received control (control_classifier.h), choose each cycle's
// input (input_hold.h: zero-order hold and failsafe), gather the loop samples the service
// reports (loop_report_buffer.h) and watch the state writer's deadline (deadline_watch.h). The
// DDS shell (plant_node.h, plant_runner.h) only moves data in and out.
//
// Cycle n: state x_n has been (or is about to be) published and not yet stepped; it is "open".
// Its on-time answer (ControlClassifier) is the input for stepping n -> n+1. In real time with
// max_control_age_periods N > 0, a late answer (to s < n, n - s <= N) newer than the held one is
// taken instead when no newer answer comes in the cycle (zero-order hold of the newest answer;
// a taken one that a newer one replaces in the same cycle is counted late). A control for
// another vehicle is ignored (counted in Counters::wrong_vehicle only).
//
// Threads: onControl() and addDdsDeadlineMisses() may be called from any thread (the DDS
// listener); step(), finish(), waitForAnswer(), statePublished() and the state accessors from
// the one loop thread that owns the state; takeReport() from one report thread. The internal
// mutex is held only to classify a control or to exchange a few numbers, never while
// integrating.

#include <array>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>

#include "common/model/quadrotor.h"
#include "common/model/quadrotor_params.h"
#include "common/model/state_envelope.h"
#include "common/sim/delay_line.h"
#include "common/stats/clock_offset.h"
#include "common/stats/histogram.h"
#include "services/plant/control_classifier.h"
#include "services/plant/deadline_watch.h"
#include "services/plant/input_hold.h"
#include "services/plant/loop_report_buffer.h"

namespace quad::plant {

/// Counters since the plant started.
struct Counters {
  uint64_t cycles = 0;            ///< steps taken n -> n+1 (= seq of the newest state)
  uint64_t controls_on_time = 0;  ///< applied (plus, in lockstep, the final state's answer)
  /// Late controls discarded: beyond max_control_age_periods (all of them when it is 0), older
  /// than the held input, or taken and then replaced by a newer one before their step.
  uint64_t controls_late = 0;
  uint64_t controls_applied_late = 0;  ///< late controls that closed a cycle (became held)
  uint64_t controls_missing = 0;       ///< steps without a fresh control (held or failsafe input)
  uint64_t controls_duplicate = 0;     ///< answers to a state already answered (see states_resent)
  uint64_t states_resent = 0;          ///< states published again while waiting for their answer
  uint64_t controls_rejected = 0;      ///< bad values or future seqs
  uint64_t wrong_vehicle = 0;
  uint64_t samples_dropped = 0;  ///< loop samples beyond kMaxReportSamples per report
  uint64_t failsafe_entries = 0;
  uint64_t failsafe_exits = 0;
  uint64_t failsafe_cycles = 0;  ///< steps taken with the failsafe input
  bool failsafe_active = false;
  uint64_t overruns = 0;
  /// Real time: deadlines (PlantCoreOptions::state_deadline_ns) that passed without a state
  /// published, on the plant's steady clock (services::DeadlineCounter).
  uint64_t deadline_misses = 0;
  /// The state writer's offered-deadline misses as Fast DDS 2.9 counts them (off both ways; see
  /// services/runtime/deadline_counter.h).
  uint64_t dds_deadline_misses = 0;
  /// deadline_misses put down to the run queue or to a late timer (see deadline_watch.h); the
  /// rest (deadline_misses minus both) the loop thread ran or was blocked.
  uint64_t deadline_misses_queued = 0;
  uint64_t deadline_misses_timer_late = 0;
  int64_t state_gap_max_ns = 0;  ///< longest time between two states published (real time)
  double sim_time_s = 0.0;       ///< t of the newest state [s]
  /// A step integrated a state outside PlantCoreOptions::envelope: the run has ended in the
  /// terminal safe state (PlantCore::terminal()).
  bool state_envelope_exceeded = false;
};

struct PlantCoreOptions {
  uint32_t vehicle_id = 1;
  model::QuadrotorParams params;
  model::ActuatorModel actuator = model::ActuatorModel::kIdeal;
  double dt_s = 1e-3;                    ///< integration step [s], > 0
  unsigned failsafe_after_periods = 20;  ///< >= 1 (real-time only)
  model::State x0 = model::paperInitialState();
  bool lockstep = false;  ///< no failsafe; the final state may be answered
  /// Real time: the state writer's deadline (loop.deadline_s) [ns], watched by statePublished();
  /// 0 = none (lockstep, where the controller sets the pace). >= 0.
  int64_t state_deadline_ns = 0;
  /// Steps of the run (0 = unbounded). In real-time mode the final state (seq == steps) is not
  /// answered: controls arriving for it are ignored.
  long steps = 0;
  /// Every state the core holds (x0 and each integrated one) lies inside it; see step().
  model::StateEnvelope envelope;
  /// Lockstep only: cycle n takes the answer to state n - d (n < d: state 0's) instead of its
  /// own, d = delay_periods in [0, sim::kMaxDelayPeriods] (sim::DelayLine, the offline loop's
  /// delay). The answered_seq of rows and states names the answer applied.
  long delay_periods = 0;
  /// Real time only: N of the late controls taken (see above) [periods], in
  /// [0, kMaxControlAgePeriods]; 0 = on-time controls only.
  long max_control_age_periods = 0;
};

/// Bound of PlantCoreOptions::max_control_age_periods (plant.max_control_age_periods).
inline constexpr long kMaxControlAgePeriods = 10000;

/// Why the run ended in the terminal safe state: the state integrated from `from_seq` left the
/// envelope. state() stays the last valid state (seq from_seq).
struct TerminalState {
  uint64_t from_seq = 0;               ///< the step from_seq -> from_seq + 1 was refused
  model::EnvelopeViolation violation;  ///< the first component outside (value may be NaN/inf)
  model::Input u = model::Input::Zero();  ///< the input that step applied (after the actuator)
};

/// A state to publish (VehicleState without the DDS-only fields).
struct StateOut {
  uint64_t seq = 0;
  double t = 0.0;  ///< n * dt [s]
  model::State x = model::State::Zero();
  model::Input u_applied = model::Input::Zero();  ///< over [t_{n-1}, t_n) after the actuator
  uint64_t answered_seq = 0;  ///< seq the applied input answered (failsafe: the last one)
  uint32_t flags = 0;         ///< contract::kState* (kStateFinal is the shell's business)
};

/// One trajectory row (see the CSV format in trajectory_writer.h).
struct TrajectoryRow {
  uint64_t seq = 0;
  double t = 0.0;
  model::State x = model::State::Zero();
  model::Input u = model::Input::Zero();  ///< commanded input over [t_n, t_{n+1})
  int64_t answered_seq = -1;              ///< -1: none / failsafe
  uint8_t controller = kNoController;     ///< law code (contract::kLaw*) or kNoController
  bool failsafe = false;
};

/// Receives the trajectory rows, in order, on the loop thread.
class TrajectorySink {
 public:
  virtual ~TrajectorySink() = default;
  virtual void append(const TrajectoryRow& row) = 0;
};

/// One-way latency per direction and the clock offset behind it, since the start
/// (stats::OneWayLatency over the exchanges of every on-time or late control).
struct OneWayReport {
  stats::ClockOffsetEstimate clock;  ///< controller clock minus plant clock
  stats::Summary to_controller;      ///< state: plant -> controller, corrected [ns]
  stats::Summary to_plant;           ///< control: controller -> plant, corrected [ns]
  double largest_bound_ns = 0;       ///< largest offset bound a recorded delay was corrected with
  uint64_t exchanges_refused = 0;    ///< not causal, too old or overflowing stamps
  uint64_t delays_negative = 0;      ///< corrected delays below 0 (both directions), not recorded
  uint64_t clock_restarts = 0;       ///< estimates started again for another control writer
};

struct ReportBatch {
  const LoopSampleData* samples = nullptr;  ///< valid until the next takeReport()
  std::size_t count = 0;
  Counters counters;
  stats::ClockOffsetEstimate clock;  ///< the offset estimate now (cheap: no percentile)
};

class PlantCore {
 public:
  /// @throws std::invalid_argument for bad params (model::validate), dt <= 0, an invalid
  ///         envelope, an x0 outside it (or not finite), failsafe_after_periods == 0, steps < 0,
  ///         state_deadline_ns < 0, or max_control_age_periods outside its range or nonzero in
  ///         lockstep.
  explicit PlantCore(const PlantCoreOptions& options);
  PlantCore(const PlantCore&) = delete;
  PlantCore& operator=(const PlantCore&) = delete;

  // ---- any thread -------------------------------------------------------------------------
  /// Classifies a received control (steady_now_ns / system_now_ns: plant clocks at reception)
  /// and, for on-time and late ones (taken or not), records a loop sample. Never allocates.
  ControlResult onControl(const ControlSample& c, int64_t steady_now_ns, int64_t system_now_ns);
  /// Fast DDS's offered-deadline misses of the state writer (Counters::dds_deadline_misses).
  /// Counted only while the run lasts (from the first step() to finish() or the final real-time
  /// state), so that the silence before the first control and after the end does not count.
  void addDdsDeadlineMisses(uint64_t n) { deadline_.addDdsMisses(n); }

  // ---- loop thread ------------------------------------------------------------------------
  /// The newest state (seq n, the open cycle), for publication.
  const StateOut& state() const { return state_; }
  const model::Quadrotor& model() const { return model_; }
  /// True once the on-time answer to the open cycle has arrived.
  bool hasAnswer() const;
  /// Waits until the open cycle is answered or `deadline` passes; returns hasAnswer().
  bool waitForAnswer(std::chrono::steady_clock::time_point deadline);
  /// Closes cycle n with its input (the on-time control, else a late one taken in the cycle
  /// (max_control_age_periods), else the held one, else the failsafe; with delay_periods d, the
  /// on-time control of cycle n - d, else the held one),
  /// opens cycle n+1, appends row n to the sink, integrates x_{n+1} = step(x_n, actuate(u), dt)
  /// and updates state(). Exactly sim::simulate's actuate/step calls for the same inputs.
  /// If x_{n+1} is not finite or leaves options.envelope, the core enters its terminal safe
  /// state instead: state() stays x_n (seq n; x_{n+1} is never exposed), cycle n+1 is not
  /// opened (counters().cycles stays n), the run is over as after finish() (controls are ignored,
  /// finish() appends nothing more) and terminal() says why. Must not be called after that.
  StepEvents step();
  /// Set once step() has refused a state outside the envelope; empty otherwise.
  const std::optional<TerminalState>& terminal() const { return terminal_; }
  /// Ends the run: controls received afterwards are ignored, and the last row (the open cycle)
  /// is appended with, in lockstep mode, the on-time answer if it has arrived (counted on time),
  /// else the held input. Returns whether that answer was taken.
  bool finish();
  void noteOverrun();
  /// The real-time loop has published a state at `steady_now_ns` [ns]. `run_queue_wait_ns` is
  /// the loop thread's services::currentThreadRunQueueWaitNs() then (-1: unknown) and
  /// `wake_lateness_ns` how late it woke from its last sleep (0 if it did not sleep). The
  /// deadline is watched from the first call (Counters::deadline_misses and their split,
  /// state_gap_max_ns). No-op without a state_deadline_ns.
  void statePublished(int64_t steady_now_ns, int64_t run_queue_wait_ns = -1,
                      int64_t wake_lateness_ns = 0);
  /// The open state was published again (its answer may then arrive twice).
  void noteResend();
  /// Rows go here (may be null: no trajectory). Set before the first step().
  void setTrajectorySink(TrajectorySink* sink) { sink_ = sink; }

  // ---- report thread (one) ----------------------------------------------------------------
  /// The samples since the previous call and the counters. The buffer is valid until the next
  /// call (the two sample buffers alternate).
  ReportBatch takeReport();

  // ---- any thread -------------------------------------------------------------------------
  Counters counters() const;
  stats::Summary latency() const;
  /// Percentiles over every exchange so far: for the end of a run (O(histogram) under the lock
  /// the control path takes, so not per report).
  OneWayReport oneWay() const;
  /// Hover input [m g, 0, 0, 0] used in the failsafe.
  model::Input failsafeInput() const;

 private:
  /// Row `state_.seq` (the open cycle) with the input chosen for `answer`, its on-time answer.
  /// The one place a row's input is chosen, for step() and finish().
  TrajectoryRow openRow(const Answer& answer) const;
  Counters countersLocked() const;
  /// Seq of the newest answer held or taken for the open cycle, -1 for none.
  int64_t newestTakenLocked() const;

  const PlantCoreOptions options_;
  const model::Quadrotor model_;

  // Loop thread only.
  StateOut state_;
  std::optional<TerminalState> terminal_;
  TrajectorySink* sink_ = nullptr;

  // Guarded by mutex_ (hold_ is written by the loop thread under the mutex and may be read by it
  // without).
  mutable std::mutex mutex_;
  std::condition_variable answered_cv_;
  uint64_t open_seq_ = 0;
  bool stopped_ = false;
  bool finished_ = false;
  /// The open cycle's on-time answer once it has come, or (max_control_age_periods > 0) the
  /// newest late answer taken in it (slot_.seq < open_seq_).
  Answer slot_;
  sim::DelayLine<Answer> delay_;  ///< the on-time answers of the last d + 1 cycles (lockstep)
  ControlClassifier classifier_;
  InputHold hold_;
  LoopReportBuffer report_;
  stats::OneWayLatency one_way_;
  /// The control writer whose clock one_way_ estimates (ControlSample::writer).
  std::optional<std::array<uint8_t, 16>> clock_writer_;
  uint64_t states_resent_ = 0;
  uint64_t late_dropped_ = 0;  ///< taken late answers replaced or left unapplied (controls_late)
  uint64_t overruns_ = 0;
  bool envelope_exceeded_ = false;

  DeadlineWatch deadline_;  ///< synchronised itself
};

}  // namespace quad::plant
