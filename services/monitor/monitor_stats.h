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
// The parts: figures.h (latency figures, per-vehicle store), counters.h, sequence_tracker.h (lost,
// duplicate and stale samples), swap_tracker.h (swaps and their transients) and reports.h (the
// three text reports). A state record carries no controller: it is attributed to the law of the
// newest control (or, before any control, the newest status) of its vehicle. Negative one-way
// values (unsynchronized clocks) are not recorded but counted (Summary::rejected_count).
//
// Memory: each vehicle's histograms and its state ring are allocated once, when the vehicle's
// first record arrives; afterwards add() does not allocate per sample (only a swap or a derived
// record does). At most options.max_vehicles vehicles are allocated: the records of further
// vehicle ids are refused, counted and dropped (a hostile participant cannot exhaust memory).
//
// Not thread-safe: one caller at a time (the monitor holds a mutex around it).

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <unordered_set>
#include <vector>

#include "common/runlog/runlog.pb.h"
#include "common/stats/histogram.h"
#include "services/monitor/counters.h"
#include "services/monitor/figures.h"
#include "services/monitor/reports.h"
#include "services/monitor/swap_tracker.h"

namespace quad::monitor {

namespace pb = quad::runlog::pb;

/// MonitorEvent kinds the DDS layer records (counted); every other kind is derived (ignored).
inline constexpr const char* kEventDeadlineMissedState = "deadline_missed_state";
inline constexpr const char* kEventDeadlineMissedControl = "deadline_missed_control";

struct MonitorStatsOptions {
  /// monitor.every_nth_cycle: the state and control samples are those of the cycles whose seq is a
  /// multiple of N (>= 1); only the multiples missing between two received seqs are lost.
  uint64_t every_nth_cycle = 1;
  /// monitor.transient_s: simulated time measured after each swap [s], > 0.
  double transient_s = 1.0;
  /// monitor.max_vehicles: at most this many vehicles are tracked (>= 1); the records of any
  /// further vehicle_id are refused and counted (each tracked vehicle costs a few MB of
  /// histograms, docs/benchmarks.md).
  uint32_t max_vehicles = 8;
  /// The configured vehicle_id: always accepted (one of the max_vehicles slots is kept for it
  /// until it is seen), so that foreign ids arriving first cannot lock it out.
  std::optional<uint32_t> own_vehicle_id;
};

/// At most this many distinct refused vehicle ids are remembered (vehiclesRefused() counts
/// them exactly up to this, then stays at it).
inline constexpr std::size_t kMaxRefusedIdsTracked = 4096;

class MonitorStats {
 public:
  explicit MonitorStats(const MonitorStatsOptions& options = {});
  ~MonitorStats();
  MonitorStats(const MonitorStats&) = delete;
  MonitorStats& operator=(const MonitorStats&) = delete;

  /// Consumes one record (any body). Swaps and completed transients become derived records.
  /// Returns false, with the id in *refused_vehicle (if not null), when the record belongs to a
  /// vehicle that is not tracked while max_vehicles are: the record is only counted
  /// (vehiclesRefusedSamples), and the first refusal of each id derives a "vehicle_refused"
  /// MonitorEvent.
  bool add(const pb::Record& record, uint32_t* refused_vehicle = nullptr);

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

  /// The run totals as a table (layout: formatFinalSummary in reports.cc).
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
  /// Distinct vehicle ids refused (saturates at kMaxRefusedIdsTracked).
  uint64_t vehiclesRefused() const { return refused_ids_.size(); }

  /// A change of the controller in command of a vehicle, seen in its plant's reports.
  struct TakeoverSummary {
    uint32_t vehicle_id = 0;
    std::string from;  ///< instance name in command before
    std::string to;    ///< instance name in command from since_seq on
    uint32_t strength = 0;
    uint64_t since_seq = 0;
    int64_t since_ns = 0;  ///< [ns, plant system clock, Unix]
  };
  /// Takeovers kept (the first kMaxTakeoversKept; the plants' own counts go on in keyValues).
  static constexpr std::size_t kMaxTakeoversKept = 64;
  const std::vector<TakeoverSummary>& takeovers() const { return takeovers_; }
  /// Records refused because their vehicle was not tracked (max_vehicles reached).
  uint64_t vehiclesRefusedSamples() const { return refused_samples_; }

 private:
  struct Vehicle;

  Vehicle& vehicle(uint32_t id);
  /// False if the record is of a vehicle that may not be tracked (counts the refusal).
  bool admit(const pb::Record& record, uint32_t* refused_vehicle);
  const Vehicle* findVehicle(uint32_t id) const;
  VehicleList vehicleList() const;
  // Each returns the vehicle whose counters it may have changed (null: none).
  Vehicle* onState(const pb::StateRecord& s, int64_t monitor_time_ns);
  Vehicle* onControl(const pb::ControlRecord& c);
  Vehicle* onStatus(const pb::StatusRecord& s, int64_t monitor_time_ns);
  Vehicle* onPlantReport(const pb::PlantReportRecord& r);
  Vehicle* onEvent(const pb::MonitorEvent& e);
  /// Feeds one state to v's open transient; closes it (complete) when it is over.
  void feedTransient(Vehicle& v, const StateSample& st, int64_t monitor_time_ns);
  /// Closes v's open transient and emits its derived records.
  void closeTransient(Vehicle& v, bool complete, int64_t monitor_time_ns);

  MonitorStatsOptions options_;
  std::map<uint32_t, std::unique_ptr<Vehicle>> vehicles_;
  std::unordered_set<uint32_t> refused_ids_;  // at most kMaxRefusedIdsTracked
  uint64_t refused_samples_ = 0;
  std::vector<SwapSummary> swaps_;
  std::vector<TakeoverSummary> takeovers_;  // <= kMaxTakeoversKept
  std::vector<pb::Record> derived_;
  RunSummary run_;
  std::array<uint64_t, 16> records_by_body_{};
  int64_t last_monitor_time_ns_ = 0;
  uint64_t window_index_ = 0;
  bool finished_ = false;
};

}  // namespace quad::monitor
