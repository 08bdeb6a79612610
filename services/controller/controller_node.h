#pragma once

// The quad_controller service's DDS shell around ControlLoop: states in (listener thread, the
// control path), controls out, swap requests and status on a supervisor thread.

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include <fastdds/dds/core/condition/GuardCondition.hpp>
#include <fastdds/dds/core/condition/WaitSet.hpp>

#include "services/dds/dds_node.h"
#include "services/runtime/deadline_counter.h"
#include "services/runtime/injection_stage.h"
#include "services/runtime/rate_limit.h"
#include "common/config/system_config.h"
#include "services/controller/answer_watches.h"
#include "services/controller/control_loop.h"
#include "services/controller/recent_requests.h"
#include "services/controller/state_writers.h"
#include "idl/control_command.h"
#include "idl/controller_swap.h"
#include "idl/vehicle_state.h"

namespace quad::controller {

class ControllerNode {
 public:
  /// Builds both laws of the configured weights (throws std::invalid_argument /
  /// math::RiccatiError if they cannot be built) and the DDS entities (throws DdsError).
  ControllerNode(const config::SystemConfig& config, control::ControllerKind initial,
                 const services::DdsOptions& dds);
  ~ControllerNode();
  ControllerNode(const ControllerNode&) = delete;
  ControllerNode& operator=(const ControllerNode&) = delete;

  /// Publishes the start-up status and starts the supervisor thread.
  void start();
  /// Stops the supervisor, then every DDS entity (no callback runs after it). Idempotent.
  void stop();

  ControlLoopStatus status() const { return loop_.status(); }
  /// Control writer DEADLINE (loop.deadline_s) on the controller's steady clock: deadlines that
  /// passed between two controls answering one state writer's real-time run, summed over the
  /// writers (answer_watches.h: from the answer to its state 1 to the one to its final state;
  /// a writer whose seq goes back starts a new watch of its own). Lockstep states are not
  /// watched: there the pace is the controller's own.
  uint64_t deadlineMisses() const { return answer_watches_.misses(); }
  /// Longest time between two controls of one such run [ns].
  int64_t controlGapMaxNs() const { return answer_watches_.maxGapNs(); }
  /// Malformed state and swap samples dropped; participants of another IDL contract (DdsNode).
  uint64_t malformedSamples() const { return dds_->malformedSamples(); }
  uint64_t contractMismatches() const { return dds_->contractMismatches(); }
  uint64_t withoutContract() const { return dds_->withoutContract(); }
  uint64_t unauthorizedParticipants() const { return dds_->unauthorizedParticipants(); }
  uint64_t participantsLeftUnauthenticated() const {
    return dds_->participantsLeftUnauthenticated();
  }
  uint64_t participantsRateLimited() const { return dds_->participantsRateLimited(); }
  /// The control writer's offered-deadline misses as Fast DDS 2.9 counts them while a plant
  /// flies (off both ways: services/runtime/deadline_counter.h).
  uint64_t ddsDeadlineMisses() const {
    return dds_deadline_misses_.load(std::memory_order_relaxed);
  }
  /// This controller's instance name (controller.instance_name, or "<host>-<pid>").
  const std::string& instanceName() const { return instance_name_; }
  /// Control writers of this vehicle with the same strength as another (this one's included),
  /// as pairs found in discovery (each logged as a warning naming both).
  uint64_t ownershipConflicts() const { return dds_->controlWriters()->conflicts(); }
  /// Control writers discovered, this controller's own included.
  uint64_t controlWritersSeen() const { return dds_->controlWriters()->seen(); }
  /// The state writers heard and what their admission dropped (state_writers.h).
  const StateWriters& stateWriters() const { return writers_; }
  /// Swap request accounting since start (read after stop(), or approximately while running).
  struct SwapCounts {
    uint64_t received = 0;      ///< distinct requests for this vehicle (resends not counted)
    uint64_t resent = 0;        ///< requests received again with an id already handled
    uint64_t rate_limited = 0;  ///< answered REJECTED "too many requests"
    uint64_t superseded = 0;    ///< accepted, then replaced before they took effect
    uint64_t forgotten = 0;     ///< handled ids that left the table of kHandledRequests
    uint64_t dds_lost = 0;      ///< the swap reader's sample_lost count
    uint64_t dds_rejected = 0;  ///< the swap reader's sample_rejected count (held back, resent)
  };
  SwapCounts swapCounts() const;
  /// The state injection stage's counts (injection.state_to_controller); nullopt without one.
  std::optional<services::InjectionReport> injectionReport() const;

 private:
  class StateListener : public eprosima::fastdds::dds::DataReaderListener {
   public:
    explicit StateListener(ControllerNode* node) : node_(node) {}
    void on_data_available(eprosima::fastdds::dds::DataReader* reader) override;
    void on_subscription_matched(
        eprosima::fastdds::dds::DataReader* reader,
        const eprosima::fastdds::dds::SubscriptionMatchedStatus& info) override;

   private:
    ControllerNode* node_;
  };
  // Counts and logs what the swap reader reports lost or rejected (resource limits).
  class SwapReaderListener : public eprosima::fastdds::dds::DataReaderListener {
   public:
    explicit SwapReaderListener(ControllerNode* node) : node_(node) {}
    void on_sample_lost(eprosima::fastdds::dds::DataReader* reader,
                        const eprosima::fastdds::dds::SampleLostStatus& status) override;
    void on_sample_rejected(eprosima::fastdds::dds::DataReader* reader,
                            const eprosima::fastdds::dds::SampleRejectedStatus& status) override;

   private:
    ControllerNode* node_;
    services::RateLimiter lost_warning_, rejected_warning_;
  };
  // Counts Fast DDS's offered-deadline misses of the control writer while a plant is flying
  // (between its first state and its final one).
  class ControlWriterListener : public eprosima::fastdds::dds::DataWriterListener {
   public:
    explicit ControlWriterListener(ControllerNode* node) : node_(node) {}
    void on_offered_deadline_missed(
        eprosima::fastdds::dds::DataWriter* writer,
        const eprosima::fastdds::dds::OfferedDeadlineMissedStatus& status) override;

   private:
    ControllerNode* node_;
  };

  // Control path (the state reader's listener thread; with injection, the stage's release
  // thread from handleState on).
  void onStates(eprosima::fastdds::dds::DataReader* reader);
  /// A state as taken from DDS, held by the injection stage.
  struct ReceivedState {
    msg::VehicleState state;
    eprosima::fastdds::dds::SampleInfo info;
  };
  /// Injection release thread: the held state becomes state_ and is handled now.
  void deliverState(const ReceivedState& r);
  /// controller.control_thread_priority on the calling thread, once per thread.
  void raiseControlPathPriority();
  void handleState(int64_t reception_ns);
  /// After a control for state_ (of writer slot `slot`) was written: feeds answer_watches_.
  void watchDeadline(std::size_t slot);
  /// state_ was a seq anomaly of `writer`: demotes its admission (state_writers.h), logs it.
  void demoteWriter(std::size_t slot, const WriterKey& writer, int64_t now_ns);

  // Supervisor thread.
  void supervise();
  void handleSwapRequest(const msg::SwapRequest& request);
  /// The outcome of request `id` became `result`: the recent list, the table of handled ids.
  void recordOutcome(uint64_t id, uint32_t result);
  /// Puts `id`'s outcome at the front of the recent list, publishing the status first if the
  /// list holds kRecentRequests outcomes not yet published (none drops out unseen).
  void listOutcome(uint64_t id, uint32_t result);
  std::size_t unpublished_outcomes_ = 0;  ///< outcomes listed since the last status
  /// Takes a token of the swap request rate limit at `now_ns` (steady clock).
  bool takeSwapToken(int64_t now_ns);
  /// Publishes `s` (a loop_.status() snapshot) with the request bookkeeping.
  void publishStatus(const ControlLoopStatus& s);

  const config::SystemConfig config_;
  const std::string instance_name_;  ///< controller.instance_name, or defaultInstanceName()
  ControlLoop loop_;

  // Control path state, preallocated.
  msg::VehicleState state_;
  eprosima::fastdds::dds::SampleInfo state_info_;
  msg::ControlCommand command_;
  StepResult result_;
  uint64_t cycle_ = 0;
  services::RateLimiter vehicle_warning_, finite_warning_, failure_warning_, write_warning_,
      deadline_warning_, flood_warning_, writer_log_, demotion_log_;
  StateWriters writers_;  ///< control path: the state writers, their slots and admission
  std::atomic<uint64_t> dds_deadline_misses_{0};
  AnswerWatches answer_watches_;  ///< per writer slot; written by the control path only

  // Supervisor state.
  msg::SwapRequest swap_;
  eprosima::fastdds::dds::SampleInfo swap_info_;
  msg::ControllerStatus status_msg_;
  uint64_t last_request_id_ = 0;
  uint32_t last_request_result_ = msg::REQUEST_NONE;
  std::string last_request_message_;
  bool awaiting_apply_ = false;  ///< pending_request_id_ accepted, not yet picked up
  uint64_t pending_request_id_ = 0;
  bool since_valid_published_ = false;
  RecentRequests outcomes_;  ///< ControllerStatus.recent_request_*
  /// Ids handled lately with their outcome, so that a resent request (same id) is answered
  /// again instead of handled twice. A ring: the oldest entry makes room (counted).
  struct Handled {
    uint64_t id = 0;
    uint32_t result = 0;
    int64_t answered_ns = 0;  ///< when its outcome was last put at the front of the status
  };
  static constexpr std::size_t kHandledRequests = 1024;
  std::array<Handled, kHandledRequests> handled_{};
  std::size_t handled_next_ = 0;
  std::size_t handled_count_ = 0;
  Handled* findHandled(uint64_t id);
  // Rate limit of new swap requests (token bucket, controller.max_swap_requests_per_s and
  // swap_request_burst).
  double swap_tokens_ = 0.0;
  int64_t swap_tokens_ns_ = 0;
  services::RateLimiter rate_limit_warning_;
  std::atomic<uint64_t> requests_received_{0}, requests_resent_{0}, requests_rate_limited_{0},
      requests_superseded_{0}, requests_forgotten_{0};
  std::atomic<uint64_t> swap_dds_lost_{0}, swap_dds_rejected_{0};
  std::atomic<bool> stop_{false};
  eprosima::fastdds::dds::WaitSet waitset_;       ///< swap requests and wake_
  eprosima::fastdds::dds::GuardCondition wake_;   ///< stop()
  std::thread supervisor_;

  StateListener state_listener_{this};
  ControlWriterListener control_listener_{this};
  SwapReaderListener swap_listener_{this};
  /// injection.state_to_controller, or none: onStates hands states to handleState itself.
  /// Outlives dds_, whose state listener pushes into it.
  std::unique_ptr<services::InjectionStage<ReceivedState>> injection_;
  ReceivedState received_;  ///< state listener thread, with injection
  std::unique_ptr<services::DdsNode> dds_;
  eprosima::fastdds::dds::DataReader* state_reader_ = nullptr;
  eprosima::fastdds::dds::DataWriter* control_writer_ = nullptr;
  eprosima::fastdds::dds::DataReader* swap_reader_ = nullptr;
  eprosima::fastdds::dds::DataWriter* status_writer_ = nullptr;
  bool stopped_ = false;
};

}  // namespace quad::controller
