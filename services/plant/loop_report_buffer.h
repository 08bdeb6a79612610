#pragma once

// The loop samples and loop-latency histogram the plant reports: one sample per answered
// (on-time or late) control, gathered in one of two fixed buffers while the report thread reads
// the other, so that neither side allocates or copies a batch.
//
// Threads: not synchronised. PlantCore calls record() from the DDS listener thread and take(),
// dropped() and latency() from the report thread and any reader of the counters, all under its
// mutex. The samples take() points to are written again only by the record() calls after the
// next take().

#include <array>
#include <cstddef>
#include <cstdint>

#include "common/stats/histogram.h"
#include "services/plant/control_classifier.h"

namespace quad::plant {

/// Samples a PlantReport can carry (idl/plant_report.idl: sequence<LoopSample, 512>).
inline constexpr std::size_t kMaxReportSamples = 512;

/// One answered cycle, as in idl/plant_report.idl LoopSample.
struct LoopSampleData {
  uint64_t seq = 0;
  int64_t loop_latency_ns = 0;     ///< plant steady clock: state published -> control received
  int64_t control_one_way_ns = 0;  ///< plant system clock at reception - control source time
  /// One-way delays corrected with the clock-offset estimate (stats::OneWayLatency): the state,
  /// plant -> controller, and the control, controller -> plant [ns]; -1 when none.
  int64_t to_controller_ns = -1;
  int64_t to_plant_ns = -1;
  int64_t solve_time_ns = 0;
  uint8_t controller = 0;
  bool late = false;
};

/// The sample of an answered control received at `steady_now_ns` / `system_now_ns` (plant
/// clocks) [ns]; a time the control's fields cannot give is -1.
LoopSampleData makeLoopSample(const ControlSample& c, bool late, int64_t steady_now_ns,
                              int64_t system_now_ns);

class LoopReportBuffer {
 public:
  struct Batch {
    const LoopSampleData* samples = nullptr;  ///< valid until the next take()
    std::size_t count = 0;
  };

  /// Adds the sample's latency to the histogram and the sample to the batch being gathered;
  /// beyond kMaxReportSamples per batch the sample is dropped (counted).
  void record(const LoopSampleData& sample);
  /// The samples since the previous take(); gathering continues in the other buffer.
  Batch take();
  /// Samples dropped since the start.
  uint64_t dropped() const { return dropped_; }
  /// Loop latencies of every recorded sample since the start.
  stats::Summary latency() const { return stats::summarize(latency_); }

 private:
  stats::LatencyHistogram latency_;
  std::array<std::array<LoopSampleData, kMaxReportSamples>, 2> buffers_{};
  std::size_t active_ = 0;
  std::size_t count_ = 0;
  uint64_t dropped_ = 0;
};

}  // namespace quad::plant
