#pragma once

// Controller swaps of one vehicle and the transient after each: StatusTracker detects a swap in
// the controller's statuses, StateRing keeps the newest states so that a transient can start
// before the status that announced it, and TransientMeter measures cost and peaks over the
// transient. The functions at the end build the derived records the monitor logs for them.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "common/runlog/runlog.pb.h"
#include "services/monitor/counters.h"

namespace quad::monitor {

/// A detected swap and the transient that followed it.
struct SwapSummary {
  uint32_t vehicle_id = 0;
  std::string from_controller;
  std::string to_controller;
  uint64_t since_seq = 0;
  uint32_t law_generation = 0;
  uint64_t request_id = 0;  ///< 0 if the status did not report the request as applied
  int64_t monitor_time_ns = 0;
  // The transient over the next transient_s of simulated time from the first state with
  // seq >= since_seq: cost = sum_k (x_I' Q x_I + u_I' R u_I)(t_k) * (t_k - t_{k-1}) with
  // x_I = [phi phidot theta thetadot psi psidot] of the state and u_I = [u2 u3 u4] applied over
  // [t_{k-1}, t_k) (the first sample adds no time), Q = diag(q_diag), R = diag(r_diag) of the
  // status that announced the swap.
  double duration_s = 0.0;  ///< simulated time covered [s]
  double cost = 0.0;
  double peak_attitude_deviation_rad = 0.0;  ///< max |phi|, |theta|, |psi| [rad]
  double peak_state_inf = 0.0;               ///< max ||x_I||_inf (rates included)
  uint64_t samples = 0;
  bool complete = false;  ///< false: ended by the next swap or by the end of the run (partial)
  bool transient_done = false;  ///< the TransientRecord was emitted
};

/// Follows one vehicle's controller statuses: its writer deadline misses and its swaps.
class StatusTracker {
 public:
  /// Folds in one status: sets the controller_* deadline counters of `counters`, summed over
  /// controller restarts (fewer controls_published than before: a new process, whose first
  /// status is a baseline). Returns true if the status announces a swap, a valid
  /// (active_controller, law_generation, active_since_seq) other than the previous valid one (or,
  /// for the first valid one, than the previous status's law), and then sets `from` to the law
  /// swapped from.
  bool update(const pb::StatusRecord& s, Counters& counters, std::string& from);

 private:
  // The newest status.
  bool have_status_ = false;
  std::string status_controller_;
  uint32_t status_generation_ = 0;
  uint64_t status_controls_published_ = 0;
  // The controller's deadline counts before the running process.
  uint64_t base_misses_ = 0;
  uint64_t base_dds_misses_ = 0;
  // The newest status with a valid active_since_seq.
  bool have_valid_ = false;
  std::string valid_controller_;
  uint32_t valid_generation_ = 0;
  uint64_t valid_since_ = 0;
};

/// The part of a state a transient needs.
struct StateSample {
  uint64_t seq = 0;
  double t = 0.0;             ///< simulated time [s]
  std::array<double, 6> x{};  ///< x_I = x[6..11]
  std::array<double, 3> u{};  ///< u_I = u_applied[1..3]
};
/// x_I and u_I of `s`, zeros if it does not carry 12 states and 4 inputs.
void fillSample(const pb::StateRecord& s, StateSample& out);

/// The newest states of a vehicle in reception order, so that a swap announced after the first
/// states of the new law (the status follows the first control of the new law) still measures
/// its transient from since_seq. Allocated once.
class StateRing {
 public:
  /// 0.5 s at the 1 kHz loop, far more than the status's delay [samples].
  static constexpr std::size_t kCapacity = 512;

  StateRing() : samples_(kCapacity) {}
  /// The slot of a new newest state (overwriting the oldest when full).
  StateSample& push();
  void clear() { next_ = size_ = 0; }
  std::size_t size() const { return size_; }
  /// The k-th oldest state, k < size().
  const StateSample& at(std::size_t k) const;

 private:
  std::vector<StateSample> samples_;
  std::size_t next_ = 0;
  std::size_t size_ = 0;
};

/// Measures the transient of one swap at a time (see SwapSummary for the cost).
class TransientMeter {
 public:
  /// @param transient_s  simulated time measured after a swap [s], > 0.
  explicit TransientMeter(double transient_s) : transient_s_(transient_s) {}

  /// Starts the transient of swap number `swap_index`, weighted with the status's Q and R
  /// (identity if it does not carry 6 and 3 weights).
  void start(std::size_t swap_index, const pb::StatusRecord& s);
  bool open() const { return open_; }
  std::size_t swapIndex() const { return swap_index_; }

  /// Adds one state to the transient of `sw`; states before since_seq or not newer than the
  /// previous sample are skipped. Returns true when the transient is over (complete): either
  /// this sample reached transient_s or it lies beyond (then it is not added).
  bool feed(const StateSample& st, SwapSummary& sw);

  /// Ends the transient of `sw`, complete or partial (cut short by a swap or the run's end).
  void close(SwapSummary& sw, bool complete);

 private:
  double transient_s_;
  bool open_ = false;
  std::size_t swap_index_ = 0;
  bool have_sample_ = false;
  uint64_t last_seq_ = 0;
  double t0_ = 0.0;      // first sample's time [s]
  double t_prev_ = 0.0;  // previous sample's time [s]
  std::array<double, 6> q_{};
  std::array<double, 3> r_{};
};

// Derived records, stamped with the monitor time [ns] of the record that caused them.
/// SwapEvent of `sw`.
pb::Record swapRecord(const SwapSummary& sw, int64_t monitor_time_ns);
/// TransientRecord of `sw`'s (closed) transient.
pb::Record transientRecord(const SwapSummary& sw, int64_t monitor_time_ns);
/// The "transient_partial" MonitorEvent that follows the TransientRecord of a partial transient
/// (TransientRecord has no field for it).
pb::Record partialTransientEvent(const SwapSummary& sw, double transient_s,
                                 int64_t monitor_time_ns);

}  // namespace quad::monitor
