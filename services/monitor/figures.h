#pragma once

// The monitor's latency figures and the per-vehicle store of them: histograms per law (classic /
// modified) for the run and for the current window, and the counters with their split by law.
//
// Figures (LatencyHistogram, [ns]; printed in [us]):
//   loop latency               PlantReport LoopSample.loop_latency_ns (plant steady clock; valid
//                              across machines)
//   control one-way @plant     LoopSample.control_one_way_ns                 needs synced clocks
//   state one-way @controller  ControlRecord.state_reception - state_source  needs synced clocks
//   state one-way @monitor     StateRecord.reception - source                needs synced clocks
//   control one-way @monitor   ControlRecord.reception - source              needs synced clocks
//   solve time                 ControlRecord.solve_time_ns (controller steady clock)
//   one-way plant->controller  LoopSample.one_way_to_controller_ns   offset-corrected by the plant
//   one-way controller->plant  LoopSample.one_way_to_plant_ns        offset-corrected by the plant

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/stats/histogram.h"
#include "services/contract/codes.h"
#include "services/monitor/counters.h"

namespace quad::monitor {

enum class Figure : int {
  kLoopLatency = 0,
  kControlOneWayPlant,
  kStateOneWayController,
  kStateOneWayMonitor,
  kControlOneWayMonitor,
  kSolveTime,
  kOneWayToController,
  kOneWayToPlant,
};
inline constexpr int kFigureCount = 8;

struct FigureInfo {
  const char* short_name;    ///< in the window line, e.g. "loop"
  const char* title;         ///< in the final table
  bool needs_synced_clocks;  ///< compares two hosts' system clocks
};
const FigureInfo& figureInfo(Figure figure);

/// "classic" / "modified" for the law codes 0 / 1 (contract::kLaw*); "classic" for any other.
const char* controllerName(int controller);
/// The law code of "classic" / "modified"; -1 for any other name.
int controllerIndex(const std::string& name);
/// The law index of a wire code: kLawModified's for it, kLawClassic's for any other code.
inline std::size_t lawIndex(int controller) {
  return controller == static_cast<int>(contract::kLawModified) ? contract::kLawModified
                                                                : contract::kLawClassic;
}

/// Histograms of every figure, per law.
using Histograms =
    std::array<std::array<stats::LatencyHistogram, kFigureCount>, contract::kLawCount>;

/// One vehicle's figures and counters (allocated once, with the vehicle).
struct VehicleFigures {
  explicit VehicleFigures(uint32_t vehicle_id) : id(vehicle_id) {}

  /// Records one value [ns] of `figure` under law `controller` (lawIndex) in both histograms.
  void record(int controller, Figure figure, int64_t value_ns);
  /// Adds the counter increments since the previous call to the share of law `controller`.
  void attribute(int controller);
  /// Starts a new window: the window histograms empty, the window counters from now on.
  void startWindow();

  uint32_t id;
  Histograms total;
  Histograms window;
  Counters counters;
  Counters window_start;                               // counters at the start of the window
  std::array<Counters, contract::kLawCount> by_law{};  // counters split by the active law
  Counters attributed;                                 // the counters already split into by_law
};

}  // namespace quad::monitor
