#pragma once

// The plant's DDS shell: one participant with the VehicleState writer (which offers the loop's
// DDS DEADLINE and counts its offered-deadline misses), the ControlCommand reader (its listener
// hands every sample to PlantCore::onControl) and the PlantReport writer. Entities are created
// in the constructor (DdsError on failure) and deleted by shutdown() or the destructor.

#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "idl/plant_report.h"
#include "idl/vehicle_state.h"
#include "common/impair/impairment.h"
#include "services/dds/dds_node.h"
#include "services/dds/in_command.h"
#include "services/plant/plant_core.h"
#include "services/runtime/injection_stage.h"
#include "services/runtime/rate_limit.h"

namespace quad::plant {

struct PlantNodeOptions {
  services::DdsOptions dds;
  uint32_t vehicle_id = 1;
  /// DDS DEADLINE offered by the state writer [s] (<= 0: none). An offer never prevents a match,
  /// so it is set in both modes: a reader that requests the deadline (the monitor does, from the
  /// shared config, whatever the plant's --mode) still matches a lockstep plant.
  double state_deadline_s = 0.0;
  /// Whether the state writer's offered-deadline misses count (PlantCore::addDeadlineMisses):
  /// real time only; in lockstep the pace is the controller's.
  bool count_deadline_misses = false;
  /// Injected latency, jitter and loss of the controls received (injection.control_to_plant);
  /// none: the listener hands every control to the core itself.
  std::optional<impair::ImpairmentConfig> control_injection;
  uint64_t injection_seed = 1;
  /// DDS DEADLINE requested by the control reader [s] (<= 0: none); real time only. Under
  /// exclusive ownership it is what hands the vehicle to a hot standby: a controller whose
  /// controls stop for this long loses ownership to the strongest other live controller
  /// (docs/architecture.md, Exclusive ownership). It costs a timer restart per control received.
  double control_deadline_s = 0.0;
  /// SCHED_FIFO priority of the thread that hands the controls to the core, set on it at its
  /// first control (plant.loop_thread_priority; 0 = normal scheduling): with the loop thread and
  /// the controller's control path it makes the whole loop preempt the DDS-Security handshakes
  /// of participants that join (docs/benchmarks.md, Participants that come and go).
  int control_thread_priority = 0;
};

/// What the plant knows of the controllers in command (exclusive ownership).
struct CommandReport {
  services::InCommand in_command;
  std::string name;       ///< instance name of in_command.writer (its GUID text if unnamed)
  uint32_t strength = 0;  ///< its strength, 0 if not discovered
  uint64_t control_writers_seen = 0;
  uint64_t ownership_conflicts = 0;
};

class PlantNode {
 public:
  /// `core` must outlive the node. @throws services::DdsError.
  PlantNode(const PlantNodeOptions& options, PlantCore& core);
  ~PlantNode();
  PlantNode(const PlantNode&) = delete;
  PlantNode& operator=(const PlantNode&) = delete;

  /// Publishes a state stamped with the steady clock now; `extra_flags` is or-ed into its flags
  /// (contract::kStateFinal). Loop thread only. Returns false if the write failed.
  bool publishState(const StateOut& state, uint32_t extra_flags = 0);
  /// Publishes one PlantReport. Report thread only.
  bool publishReport(uint64_t report_index, const ReportBatch& batch);
  /// Waits up to timeout_s for matched readers to acknowledge the reports.
  void flushReports(double timeout_s);

  /// Stops the injection stage, then deletes every entity; no listener callback runs
  /// afterwards. Safe to call twice. If a final state (contract::kStateFinal) was published,
  /// first waits until kFinalLinger after it: that state is best-effort, and a receiver that
  /// handles this participant's departure (a discovery socket, its own thread) before the
  /// state's datagram (a data socket) drops it.
  static constexpr int64_t kFinalLingerNs = 200'000'000;
  void shutdown();

  /// The control injection stage's counts; nullopt without one.
  std::optional<services::InjectionReport> injectionReport() const;

  /// Who is in command now, and the takeovers so far (any thread).
  CommandReport commandReport() const;
  /// The newest takeovers, oldest first (InCommandTracker::recent()).
  std::vector<services::Takeover> recentTakeovers() const { return in_command_->recent(); }
  /// The name of a control writer (services::ControlWriterRegistry::nameOf).
  std::string writerName(const services::WriterId& id) const {
    return node_.controlWriters()->nameOf(id);
  }

  int domainId() const { return node_.domainId(); }
  /// DdsNode::aloneHint(): empty once any remote participant was discovered.
  std::string aloneHint() const { return node_.aloneHint(); }
  /// Malformed control samples dropped; participants of another IDL contract (DdsNode).
  uint64_t malformedSamples() const { return node_.malformedSamples(); }
  uint64_t contractMismatches() const { return node_.contractMismatches(); }
  uint64_t withoutContract() const { return node_.withoutContract(); }
  uint64_t unauthorizedParticipants() const { return node_.unauthorizedParticipants(); }
  uint64_t participantsLeftUnauthenticated() const {
    return node_.participantsLeftUnauthenticated();
  }
  uint64_t participantsRateLimited() const { return node_.participantsRateLimited(); }

 private:
  class ControlListener;
  class StateWriterListener;

  /// Written by listener_ for each applied control; outlives it.
  std::shared_ptr<services::InCommandTracker> in_command_;
  std::unique_ptr<ControlListener> listener_;            // outlives node_ (declared first)
  std::unique_ptr<StateWriterListener> state_listener_;  // likewise
  /// Delivers to listener_; outlives node_, whose listener pushes into it.
  std::unique_ptr<services::InjectionStage<ControlSample>> injection_;
  services::DdsNode node_;
  eprosima::fastdds::dds::DataWriter* state_writer_ = nullptr;
  eprosima::fastdds::dds::DataWriter* report_writer_ = nullptr;
  msg::VehicleState state_msg_;  // loop thread
  msg::PlantReport report_msg_;  // report thread
  services::RateLimiter write_fail_warn_;
  std::atomic<int64_t> final_sent_ns_{0};  ///< steady clock; 0: no final state published
};

}  // namespace quad::plant
