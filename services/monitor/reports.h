#pragma once

// The monitor's three text reports, read by process tests and scripts (keep them byte-stable):
// the window line, the final table and the key=value lines. Pure formatting of what MonitorStats
// aggregated; latencies in [us] with one decimal.

#include <cstdint>
#include <string>
#include <vector>

#include "services/monitor/figures.h"
#include "services/monitor/swap_tracker.h"

namespace quad::monitor {

/// RunInfo seen in the records (the first record of a log).
struct RunSummary {
  bool present = false;
  uint32_t format_version = 0;
  int64_t start_time_ns = 0;
  std::string hostname;
  uint32_t domain_id = 0;
  double window_s = 0.0;
};

/// Records consumed, by kind (events: only the counted deadline-miss events).
struct RecordCounts {
  uint64_t state = 0;
  uint64_t control = 0;
  uint64_t status = 0;
  uint64_t plant_report = 0;
  uint64_t deadline_events = 0;
};

/// The vehicles of a report, ordered by id.
using VehicleList = std::vector<const VehicleFigures*>;

/// "window <index>:" then, per vehicle and law with samples in the window,
/// count/p50/p90/p99/max of every figure ("*" = needs synced clocks), then per vehicle the
/// counters as window/total. One line, no newline.
std::string formatWindowLine(uint64_t window_index, const VehicleList& vehicles);

struct FinalSummaryInputs {
  const RunSummary& run;
  RecordCounts records;
  uint64_t every_nth_cycle;
  double transient_s;  ///< [s]
  const std::vector<SwapSummary>& swaps;
  const VehicleList& vehicles;
};
/// The run totals as a table (layout in reports.cc); no '=' anywhere.
std::string formatFinalSummary(const FinalSummaryInputs& in);

/// key=value lines, see MonitorStats::keyValues.
std::string formatKeyValues(const VehicleList& vehicles, bool run_info_present,
                            uint64_t records_written);

}  // namespace quad::monitor
