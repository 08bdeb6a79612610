#pragma once

// The plant's cycle logic without middleware: the quadrotor model and its state, the
// classification of every received control against the cycle the plant is in, the zero-order
// hold, the failsafe state machine and the counters and loop-latency samples the service
// reports. The DDS shell (plant_node.h, plant_runner.h) only moves data in and out.
//
// Cycle n: state x_n has been (or is about to be) published and not yet stepped; it is "open".
// A control answering state s, received while cycle n is open, is
//   * rejected      if u is not finite, u1 < 0, |u_i| > kMaxAbsInput, the controller id is
//                   unknown, or s > n (it answers a state never published);
//   * a duplicate   if state s was already answered (on time or late);
//   * on time       if s == n (the first answer; it becomes the input for stepping n -> n+1);
//   * late          if s < n (the plant has stepped past s; discarded).
// A control for another vehicle is ignored (counted in Counters::wrong_vehicle only).
// "Already answered" is exact for the last kAnsweredWindow states (a bitmap) and, further back,
// means s <= the highest answered seq.
//
// Threads: onControl() and addDdsDeadlineMisses() may be called from any thread (the DDS
// listener); step(), finish(), waitForAnswer(), statePublished() and the state accessors from
// the one loop thread
// that owns the state; takeReport() from one report thread. The internal mutex is held only to
// classify a control or to exchange a few numbers, never while integrating.

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>

#include "services/runtime/deadline_counter.h"
#include "common/model/quadrotor.h"
#include "common/model/quadrotor_params.h"
#include "common/stats/histogram.h"

namespace quad::plant {

/// Samples a PlantReport can carry (idl/plant_report.idl: sequence<LoopSample, 512>).
inline constexpr std::size_t kMaxReportSamples = 512;
/// Largest accepted |u_i| of a control [N or N m]: anything beyond is a broken controller.
inline constexpr double kMaxAbsInput = 1e6;
/// States whose "already answered" bit is kept exactly (duplicate vs late).
inline constexpr uint64_t kAnsweredWindow = 64;

/// ControlCommand.controller values (idl/control_command.idl), plus "none" for trajectory rows
/// without a control (failsafe, or before any).
inline constexpr uint8_t kControllerClassic = 0;
inline constexpr uint8_t kControllerModified = 1;
inline constexpr uint8_t kControllerNone = 255;
/// "classic", "modified" or "none".
const char* controllerName(uint8_t controller);

/// VehicleState.flags bits (idl/vehicle_state.idl), repeated here to keep the core DDS-free.
inline constexpr uint32_t kFlagFailsafe = 1;
inline constexpr uint32_t kFlagSaturated = 2;
inline constexpr uint32_t kFlagLockstep = 4;
inline constexpr uint32_t kFlagFinal = 8;

/// One received ControlCommand, as far as the plant needs it.
struct ControlSample {
  uint32_t vehicle_id = 0;
  uint64_t state_seq = 0;      ///< VehicleState.seq the control answers
  int64_t state_stamp_ns = 0;  ///< echoed VehicleState.stamp_ns (plant steady clock) [ns]
  std::array<double, 4> u{};   ///< commanded [u1 u2 u3 u4] [N, N, N, N m]
  int64_t solve_time_ns = 0;   ///< controller's compute() time [ns]
  uint8_t controller = 0;      ///< kControllerClassic / kControllerModified
  int64_t source_time_ns = 0;  ///< DDS source timestamp (controller system clock) [ns, Unix]
};

enum class Verdict {
  kOnTime,          ///< answers the open cycle; will be applied
  kLate,            ///< answers a state already stepped past; discarded
  kDuplicate,       ///< answers a state already answered; discarded
  kRejectedFuture,  ///< answers a state not yet published; discarded
  kRejectedValue,   ///< non-finite or out-of-range u, unknown controller; discarded
  kWrongVehicle,    ///< addressed to another vehicle; ignored
  kIgnored,         ///< received after the run ended (finish(), or the final realtime state)
};

/// Why a value was rejected (Verdict::kRejectedValue).
enum class RejectReason { kNone, kNotFinite, kNegativeThrust, kTooLarge, kUnknownController };

struct ControlResult {
  Verdict verdict = Verdict::kIgnored;
  uint64_t open_seq = 0;  ///< the cycle open at reception
  RejectReason reason = RejectReason::kNone;
  int field = -1;      ///< index into u of the rejected entry (0 = u1); -1 for the controller
  double value = 0.0;  ///< the rejected value
};

/// Checks a control's values (not its seq). Pure; used by onControl().
ControlResult checkControlValues(const ControlSample& c);
/// What the rule is, for messages: e.g. "must be finite", "must be >= 0 [N]".
const char* rejectRule(RejectReason reason);

/// One answered cycle, as in idl/plant_report.idl LoopSample.
struct LoopSampleData {
  uint64_t seq = 0;
  int64_t loop_latency_ns = 0;     ///< plant steady clock: state published -> control received
  int64_t control_one_way_ns = 0;  ///< plant system clock at reception - control source time
  int64_t solve_time_ns = 0;
  uint8_t controller = 0;
  bool late = false;
};

/// Counters since the plant started.
struct Counters {
  uint64_t cycles = 0;            ///< steps taken n -> n+1 (= seq of the newest state)
  uint64_t controls_on_time = 0;  ///< applied (plus, in lockstep, the final state's answer)
  uint64_t controls_late = 0;
  uint64_t controls_missing = 0;  ///< steps without an on-time control (held or failsafe input)
  uint64_t controls_duplicate = 0;  ///< answers to a state already answered (see states_resent)
  uint64_t states_resent = 0;  ///< states published again while waiting for their answer
  uint64_t controls_rejected = 0;  ///< bad values or future seqs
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
  /// deadline_misses split by what took the loop thread's time in the gap (each gap goes to the
  /// part that took at least half of it): queued = it waited on the run queue (CPU contention
  /// inside this OS); timer_late = its wake-up came late beyond that wait (the timer fired late:
  /// interrupts held off, or the host did not run the VM); the rest (deadline_misses minus both)
  /// = it ran or was blocked (step, publication, logging) or nothing took half the gap.
  uint64_t deadline_misses_queued = 0;
  uint64_t deadline_misses_timer_late = 0;
  int64_t state_gap_max_ns = 0;  ///< longest time between two states published (real time)
  double sim_time_s = 0.0;  ///< t of the newest state [s]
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
};

/// A state to publish (VehicleState without the DDS-only fields).
struct StateOut {
  uint64_t seq = 0;
  double t = 0.0;  ///< n * dt [s]
  model::State x = model::State::Zero();
  model::Input u_applied = model::Input::Zero();  ///< over [t_{n-1}, t_n) after the actuator
  uint64_t answered_seq = 0;  ///< seq the applied input answered (failsafe: the last one)
  uint32_t flags = 0;         ///< kFlag* (kFlagFinal is the shell's business)
};

/// One trajectory row (see the CSV format in trajectory_writer.h).
struct TrajectoryRow {
  uint64_t seq = 0;
  double t = 0.0;
  model::State x = model::State::Zero();
  model::Input u = model::Input::Zero();  ///< commanded input over [t_n, t_{n+1})
  int64_t answered_seq = -1;              ///< -1: none / failsafe
  uint8_t controller = kControllerNone;
  bool failsafe = false;
};

/// Receives the trajectory rows, in order, on the loop thread.
class TrajectorySink {
 public:
  virtual ~TrajectorySink() = default;
  virtual void append(const TrajectoryRow& row) = 0;
};

/// What happened in one step() (for the shell's logs).
struct StepEvents {
  uint64_t seq = 0;  ///< the cycle that was stepped (n of n -> n+1)
  bool on_time = false;
  bool failsafe_entered = false;
  bool failsafe_left = false;
  uint64_t missing_run = 0;   ///< consecutive steps without an on-time control, this one included
  uint64_t failsafe_run = 0;  ///< on failsafe_left: failsafe steps just ended
  int64_t held_answered_seq = -1;  ///< on a missing step: seq the held input answered
};

struct ReportBatch {
  const LoopSampleData* samples = nullptr;  ///< valid until the next takeReport()
  std::size_t count = 0;
  Counters counters;
};

class PlantCore {
 public:
  /// @throws std::invalid_argument for bad params (model::validate), dt <= 0, a non-finite x0,
  ///         failsafe_after_periods == 0, steps < 0 or state_deadline_ns < 0.
  explicit PlantCore(const PlantCoreOptions& options);
  PlantCore(const PlantCore&) = delete;
  PlantCore& operator=(const PlantCore&) = delete;

  // ---- any thread -------------------------------------------------------------------------
  /// Classifies a received control (steady_now_ns / system_now_ns: plant clocks at reception)
  /// and, for on-time and late ones, records a loop sample. Never allocates.
  ControlResult onControl(const ControlSample& c, int64_t steady_now_ns, int64_t system_now_ns);
  /// Fast DDS's offered-deadline misses of the state writer (Counters::dds_deadline_misses).
  /// Counted only while the run lasts (from the first step() to finish() or the final real-time
  /// state), so that the silence before the first control and after the end does not count.
  void addDdsDeadlineMisses(uint64_t n) {
    if (counting_deadlines_.load(std::memory_order_relaxed)) {
      dds_deadline_misses_.fetch_add(n, std::memory_order_relaxed);
    }
  }

  // ---- loop thread ------------------------------------------------------------------------
  /// The newest state (seq n, the open cycle), for publication.
  const StateOut& state() const { return state_; }
  const model::Quadrotor& model() const { return model_; }
  /// True once the on-time answer to the open cycle has arrived.
  bool hasAnswer() const;
  /// Waits until the open cycle is answered or `deadline` passes; returns hasAnswer().
  bool waitForAnswer(std::chrono::steady_clock::time_point deadline);
  /// Closes cycle n with its input (the on-time control, else the held one, else the failsafe),
  /// opens cycle n+1, appends row n to the sink, integrates x_{n+1} = step(x_n, actuate(u), dt)
  /// and updates state(). Exactly sim::simulate's actuate/step calls for the same inputs.
  StepEvents step();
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
  /// Hover input [m g, 0, 0, 0] used in the failsafe.
  model::Input failsafeInput() const;

 private:
  struct Slot {
    bool valid = false;
    uint64_t seq = 0;
    model::Input u = model::Input::Zero();
    uint8_t controller = 0;
  };
  struct Held {
    bool valid = false;
    uint64_t seq = 0;
    model::Input u = model::Input::Zero();
    uint8_t controller = kControllerNone;
  };

  bool answeredLocked(uint64_t s) const;
  void markAnsweredLocked(uint64_t s);
  void recordSampleLocked(const LoopSampleData& sample);
  Counters countersLocked() const;

  const PlantCoreOptions options_;
  const model::Quadrotor model_;
  const model::Input failsafe_u_;

  // Loop thread only.
  StateOut state_;
  Held held_;
  uint64_t failsafe_run_ = 0;
  TrajectorySink* sink_ = nullptr;

  // Guarded by mutex_ (failsafe_ and the loop-side counters are written by the loop thread under
  // the mutex and may be read by it without).
  mutable std::mutex mutex_;
  std::condition_variable answered_cv_;
  uint64_t open_seq_ = 0;
  bool stopped_ = false;
  bool finished_ = false;
  Slot slot_;
  bool any_answered_ = false;
  uint64_t max_answered_ = 0;
  uint64_t answered_bits_ = 0;  // bit i: state max_answered_ - i answered
  bool failsafe_ = false;
  uint64_t missing_run_ = 0;
  Counters counters_;
  stats::LatencyHistogram latency_;
  std::array<std::array<LoopSampleData, kMaxReportSamples>, 2> sample_buffers_{};
  std::size_t active_buffer_ = 0;
  std::size_t sample_count_ = 0;

  std::atomic<uint64_t> dds_deadline_misses_{0};
  std::atomic<bool> counting_deadlines_{false};  ///< from the first step() to the end
  std::optional<services::DeadlineCounter> state_deadline_;  ///< loop thread writes
  int64_t last_run_queue_ns_ = -1;  ///< loop thread: its run-queue wait then
  std::atomic<uint64_t> deadline_misses_queued_{0};
  std::atomic<uint64_t> deadline_misses_timer_late_{0};
};

}  // namespace quad::plant
