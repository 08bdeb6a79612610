#pragma once

// The monitor's DDS shell: four readers (state, control, status, plant report) whose samples are
// converted to run-log records (common/runlog/runlog.proto) and handed to a sink; the monitor's
// own requested-deadline-missed events on the state and control readers become MonitorEvent
// records (kinds kEventDeadlineMissedState / kEventDeadlineMissedControl).
//
// Timestamps of every record: monitor_time_ns = the monitor's system clock when it took the
// sample; source_time_ns / reception_time_ns = the sample's DDS SampleInfo source timestamp
// (writer's system clock) and reception timestamp (monitor's system clock when the sample reached
// the reader; the take time if DDS did not fill it).
//
// The sink is called from DDS listener threads; it must be thread-safe. The monitor is not on
// the control path: a sink may block briefly.

#include <cstdint>
#include <functional>
#include <memory>

#include "services/dds/dds_node.h"
#include "common/runlog/runlog.pb.h"

namespace quad::monitor {

using RecordSink = std::function<void(const quad::runlog::pb::Record&)>;

struct MonitorNodeOptions {
  /// DEADLINE of the state and control readers [s]; 0 = none. Must not be shorter than the
  /// writers' offered deadline (equal in this system: both come from loop.deadline_s), and must
  /// be 0 when the writers offer none (lockstep), or the readers would not match.
  double deadline_s = 0.0;
  /// The state and control readers receive the cycles whose seq is a multiple of this (>= 1),
  /// filtered by the writers (services/dds/every_nth_filter.h). Their deadline is then
  /// deadline_s * every_nth_cycle (a sample every N periods).
  uint64_t every_nth_cycle = 1;
  /// Vehicle of a deadline miss on an instance whose first sample has not been seen.
  uint32_t fallback_vehicle_id = 0;
};

class MonitorNode {
 public:
  /// Joins the domain and creates the readers (profiles state_reader, control_reader,
  /// status_reader, report_reader). @throws services::DdsError.
  MonitorNode(const services::DdsOptions& dds, const MonitorNodeOptions& options, RecordSink sink);
  ~MonitorNode();
  MonitorNode(const MonitorNode&) = delete;
  MonitorNode& operator=(const MonitorNode&) = delete;

  /// Detaches the listeners and deletes the entities, then hands the deadline misses still
  /// being summed up (see on_requested_deadline_missed in monitor_node.cc) to the sink from the
  /// calling thread; no sink call follows. Idempotent.
  void shutdown();

  /// Samples dropped as malformed, participants of another IDL contract (DdsNode); also after
  /// shutdown().
  uint64_t malformedSamples() const { return input_->malformedSamples(); }
  uint64_t contractMismatches() const { return input_->contractMismatches(); }
  uint64_t withoutContract() const { return input_->withoutContract(); }
  /// Control writers discovered, and pairs of them of one vehicle with equal ownership strength
  /// (each logged as a warning naming both controllers); also after shutdown().
  uint64_t controlWritersSeen() const { return control_writers_->seen(); }
  uint64_t ownershipConflicts() const { return control_writers_->conflicts(); }
  uint64_t unauthorizedParticipants() const { return input_->unauthorizedParticipants(); }
  uint64_t participantsLeftUnauthenticated() const { return input_->leftUnauthenticated(); }
  uint64_t participantsRateLimited() const { return input_->rateLimited(); }

 private:
  class Listeners;
  RecordSink sink_;
  std::unique_ptr<Listeners> listeners_;  // must outlive node_ (destroyed after it)
  std::unique_ptr<services::DdsNode> node_;
  std::shared_ptr<const services::DdsInputCounters> input_;  // node_'s, kept after shutdown()
  std::shared_ptr<const services::ControlWriterRegistry> control_writers_;  // likewise
};

}  // namespace quad::monitor
