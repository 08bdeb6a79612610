#pragma once

// MonitorStats: the monitor's aggregator, free of DDS. It consumes run-log records
// (common/runlog/runlog.proto) one at a time, in the order the monitor received them, and keeps
// per vehicle and per controller (classic / modified) latency histograms and counters, detects
// controller swaps and measures the transient after each.
//
// One implementation serves both summaries: quad_monitor feeds every record it appends to the
// run log (the same Record object, in the same order, under one lock), and quad_runlog replays a
// log file into a fresh MonitorStats. Records the aggregator derives itself (SwapEvent,
// TransientRecord, and MonitorEvents other than the monitor's own deadline misses) are ignored
// when fed back, so a replay recomputes them exactly as the live monitor did.
//
// Figures (LatencyHistogram, [ns]; printed in [us]):
//   loop latency               PlantReport LoopSample.loop_latency_ns (plant steady clock; valid
//                              across machines)
//   control one-way @plant     LoopSample.control_one_way_ns                 needs synced clocks
//   state one-way @controller  ControlRecord.state_reception - state_source  needs synced clocks
//   state one-way @monitor     StateRecord.reception - source                needs synced clocks
//   control one-way @monitor   ControlRecord.reception - source              needs synced clocks
//   solve time                 ControlRecord.solve_time_ns (controller steady clock)
// A state record carries no controller: it is attributed to the law of the newest control (or,
// before any control, the newest status) of its vehicle. Negative one-way values (unsynchronized
// clocks) are not recorded but counted (Summary::rejected_count).
//
// Memory: each vehicle's histograms and its state ring are allocated once, when the vehicle's
// first record arrives; afterwards add() does not allocate per sample (only a swap or a derived
// record does).
//
// Not thread-safe: one caller at a time (the monitor holds a mutex around it).

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/runlog/runlog.pb.h"
#include "common/stats/histogram.h"

namespace quad::monitor {

namespace pb = quad::runlog::pb;

enum class Figure : int {
  kLoopLatency = 0,
  kControlOneWayPlant,
  kStateOneWayController,
  kStateOneWayMonitor,
  kControlOneWayMonitor,
  kSolveTime,
};
inline constexpr int kFigureCount = 6;
/// Controller index = pb::ControllerType value (0 classic, 1 modified).
inline constexpr int kControllerCount = 2;

struct FigureInfo {
  const char* short_name;    ///< in the window line, e.g. "loop"
  const char* title;         ///< in the final table
  bool needs_synced_clocks;  ///< compares two hosts' system clocks
};
const FigureInfo& figureInfo(Figure figure);
/// "classic" / "modified" for 0 / 1.
const char* controllerName(int controller);
/// 0 for "classic", 1 for "modified", -1 otherwise.
int controllerIndex(const std::string& name);

/// MonitorEvent kinds the DDS layer records (counted); every other kind is derived (ignored).
inline constexpr const char* kEventDeadlineMissedState = "deadline_missed_state";
inline constexpr const char* kEventDeadlineMissedControl = "deadline_missed_control";

struct MonitorStatsOptions {
  /// monitor.every_nth_cycle: the state and control samples are those of the cycles whose seq is a
  /// multiple of N (>= 1); only the multiples missing between two received seqs are lost.
  uint64_t every_nth_cycle = 1;
  /// monitor.transient_s: simulated time measured after each swap [s], > 0.
  double transient_s = 1.0;
};

/// Counters of one vehicle. "plant_*" are the plant's cumulative PlantReport counters (summed
/// over plant restarts); the others are the monitor's own.
struct Counters {
  uint64_t deadline_missed_state = 0;    ///< monitor's state reader, while the loop ran
  uint64_t deadline_missed_control = 0;  ///< monitor's control reader, while the loop ran
  /// Monitor deadline misses before the first control or after the final state (not a fault:
  /// the loop was not running).
  uint64_t deadline_missed_outside_loop = 0;
  /// Writer deadlines: the plant's state writer and the controller's control writer, each
  /// counted by its own process on its own steady clock (PlantReport / ControllerStatus
  /// deadline_misses, summed over process restarts).
  uint64_t plant_deadline_misses = 0;
  uint64_t controller_deadline_misses = 0;
  /// The same two as Fast DDS 2.9 counts them (dds_deadline_misses; off both ways, see
  /// services/runtime/deadline_counter.h, so shown beside the others, not in deadlineMisses()).
  uint64_t plant_dds_deadline_misses = 0;
  uint64_t controller_dds_deadline_misses = 0;
  /// States that should have come (seq a multiple of every_nth_cycle) but did not.
  uint64_t lost_states = 0;
  uint64_t lost_controls = 0;  ///< same for controls (by state_seq)
  uint64_t stale_controls_monitor = 0;  ///< answered a state older than the newest one seen
  uint64_t plant_controls_late = 0;
  uint64_t failsafe_entries = 0;  ///< plant's
  uint64_t duplicate_states = 0;  ///< same state seq again (e.g. a lockstep resend)
  /// The plant republishes its initial state until the first control arrives: not counted.
  uint64_t state_repeats_before_loop = 0;
  uint64_t duplicate_controls = 0;
  uint64_t plant_controls_duplicate = 0;
  /// Plant loop-latency samples that did not fit a PlantReport: not in the histograms.
  uint64_t plant_samples_dropped = 0;
  uint64_t swap_events = 0;

  uint64_t deadlineMisses() const {
    return deadline_missed_state + deadline_missed_control + plant_deadline_misses +
           controller_deadline_misses;
  }
  uint64_t lostSamples() const { return lost_states + lost_controls; }
  uint64_t staleControls() const { return stale_controls_monitor + plant_controls_late; }
  uint64_t duplicates() const {
    return duplicate_states + duplicate_controls + plant_controls_duplicate;
  }
  Counters& operator+=(const Counters& o);
  Counters operator-(const Counters& o) const;
};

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

/// RunInfo seen in the records (the first record of a log).
struct RunSummary {
  bool present = false;
  uint32_t format_version = 0;
  int64_t start_time_ns = 0;
  std::string hostname;
  uint32_t domain_id = 0;
  double window_s = 0.0;
};

class MonitorStats {
 public:
  explicit MonitorStats(const MonitorStatsOptions& options = {});
  ~MonitorStats();
  MonitorStats(const MonitorStats&) = delete;
  MonitorStats& operator=(const MonitorStats&) = delete;

  /// Consumes one record (any body). Swaps and completed transients become derived records.
  void add(const pb::Record& record);

  /// Hands every derived record produced since the last call (SwapEvent, TransientRecord,
  /// MonitorEvent) to `sink`, in order, and forgets them. The monitor appends them to its log.
  void drainDerived(const std::function<void(const pb::Record&)>& sink);

  /// One line for the window since the previous call: per vehicle and controller with samples,
  /// count/p50/p90/p99/max [us, 1 decimal] of every figure ("*" = needs synced clocks), then the
  /// counters as window/total. Resets the window histograms (the run totals keep accumulating)
  /// and derives one MonitorEvent per nonzero window counter of a vehicle.
  std::string windowLine();

  /// Ends every transient still open (partial) and emits its records. Idempotent.
  void finish();

  /// The run totals as a table (see finalSummary in monitor_stats.cc for the layout).
  std::string finalSummary() const;

  /// key=value lines (one per line): for controller c in {classic, modified}, over all
  /// vehicles: loop_samples_<c>, loop_latency_{p50,p99,max}_us_<c>, solve_samples_<c>,
  /// solve_time_{p50,p99}_us_<c>; then deadline_misses, lost_samples, stale_controls,
  /// failsafe_entries, duplicates, loop_samples_dropped, swap_events, and per law
  /// deadline_misses_<c>, lost_samples_<c>, stale_controls_<c>; then vehicles, run_info (1 if a
  /// RunInfo was seen), records_written (the caller's count). Latencies in [us] with one decimal.
  std::string keyValues(uint64_t records_written) const;

  // Queries (tests, tools).
  std::vector<uint32_t> vehicles() const;
  /// Zeros for an unknown vehicle.
  Counters counters(uint32_t vehicle_id) const;
  Counters totalCounters() const;
  /// The part of counters(vehicle_id) counted while `controller` (0 classic, 1 modified) was the
  /// active law: each record's increments go to the law active when it was consumed (the
  /// newest control's law, before the first control the status's), a swap event to the law
  /// swapped to. Zeros for an unknown vehicle.
  Counters countersOfLaw(uint32_t vehicle_id, int controller) const;
  stats::Summary total(uint32_t vehicle_id, int controller, Figure figure) const;
  stats::Summary window(uint32_t vehicle_id, int controller, Figure figure) const;
  const std::vector<SwapSummary>& swaps() const { return swaps_; }
  const RunSummary& runInfo() const { return run_; }
  /// Records consumed, by body; for kEvent only the counted deadline-miss events.
  uint64_t recordsOf(pb::Record::BodyCase body) const;
  const MonitorStatsOptions& options() const { return options_; }

 private:
  struct Vehicle;

  Vehicle& vehicle(uint32_t id);
  const Vehicle* findVehicle(uint32_t id) const;
  /// Adds v's counter increments since the previous call to the active law's share.
  static void attribute(Vehicle& v);
  void record(Vehicle& v, int controller, Figure figure, int64_t value_ns);
  // Each returns the vehicle whose counters it may have changed (null: none).
  Vehicle* onState(const pb::StateRecord& s, int64_t monitor_time_ns);
  Vehicle* onControl(const pb::ControlRecord& c);
  Vehicle* onStatus(const pb::StatusRecord& s, int64_t monitor_time_ns);
  Vehicle* onPlantReport(const pb::PlantReportRecord& r);
  Vehicle* onEvent(const pb::MonitorEvent& e);
  /// Multiples of every_nth_cycle strictly between seqs a < b: the samples missing between them.
  uint64_t missedBetween(uint64_t a, uint64_t b) const {
    const uint64_t n = options_.every_nth_cycle;
    return (b - 1) / n - a / n;
  }
  void feedTransient(Vehicle& v, uint64_t seq, double t, const double* x_i, const double* u_i,
                     int64_t monitor_time_ns);
  void closeTransient(Vehicle& v, bool complete, int64_t monitor_time_ns);

  MonitorStatsOptions options_;
  std::map<uint32_t, std::unique_ptr<Vehicle>> vehicles_;
  std::vector<SwapSummary> swaps_;
  std::vector<pb::Record> derived_;
  RunSummary run_;
  std::array<uint64_t, 16> records_by_body_{};
  int64_t last_monitor_time_ns_ = 0;
  uint64_t window_index_ = 0;
  bool finished_ = false;
};

}  // namespace quad::monitor
