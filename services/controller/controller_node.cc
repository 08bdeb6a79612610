#include "services/controller/controller_node.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <tuple>
#include <type_traits>
#include <utility>

#include "idl/control_commandPubSubTypes.h"
#include "idl/controller_swapPubSubTypes.h"
#include "idl/vehicle_statePubSubTypes.h"
#include "services/dds/idl_codes.h"
#include "services/runtime/clock.h"
#include "services/runtime/realtime.h"

namespace quad::controller {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

// Names of the 12 states of eq. (75), for messages.
constexpr const char* kStateNames[12] = {"x",   "xdot",   "y",     "ydot",     "z",   "zdot",
                                         "phi", "phidot", "theta", "thetadot", "psi", "psidot"};

// The supervisor sleeps until a swap request arrives, stop() wakes it, or the heartbeat is due;
// it polls the control path only while it waits for something the control path will do: a
// request to be applied (every 2 ms, the delay of the APPLIED status) or the first state (20 ms).
// An idle controller thus wakes at the heartbeat, not 500 times a second.
constexpr auto kApplyPollPeriod = std::chrono::milliseconds(2);
// A resent request whose outcome is known is answered again (its outcome put at the front of the
// recent list and a status published) at most this often per id [ns].
constexpr int64_t kReanswerPeriodNs = 100'000'000;

// A writer GUID in hex, for messages.
std::string writerName(const WriterKey& key) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  for (std::size_t i = 0; i < key.size(); ++i) {
    if (i == 12) out += '|';
    out += kHex[key[i] >> 4];
    out += kHex[key[i] & 0xf];
  }
  return out;
}
constexpr auto kFirstStatePollPeriod = std::chrono::milliseconds(20);
// A controller that has answered no state this long after its start says so, and again at every
// further period while it still has none: a standby that never matched its plant is not hot.
constexpr auto kNoStateWarnAfter = std::chrono::seconds(5);
constexpr auto kNoStateWarnEvery = std::chrono::seconds(30);

}  // namespace

ControllerNode::ControllerNode(const config::SystemConfig& config, control::ControllerKind initial,
                               const services::DdsOptions& dds)
    : config_(config),
      instance_name_(config.controller.instance_name.empty() ? config::defaultInstanceName()
                                                             : config.controller.instance_name),
      loop_(config.params, config.controller.altitude, initial,
            WeightDiagonals{config.controller.q_diag, config.controller.r_diag},
            control::LawAcceptance{config.loop.rate_hz, config.plant.x0,
                                   control::LawAcceptance{}.min_decay_fraction}),
      writers_(kStateRateFactor * config.loop.rate_hz,
               std::max(1.0, kStateRateFactor * config.loop.rate_hz * kStateBurstS),
               kDemotedRateFactor * config.loop.rate_hz),
      answer_watches_(services::secondsToNs(config.loop.deadline_s)),
      swap_tokens_(static_cast<double>(config.controller.swap_request_burst)) {
  if (config_.injection.state_to_controller) {
    injection_ = std::make_unique<services::InjectionStage<ReceivedState>>(
        *config_.injection.state_to_controller, config_.injection.seed,
        config::kStateToControllerStream, "state_to_controller",
        [this](const ReceivedState& r) { deliverState(r); });
  }
  // The participant's name carries the instance name, so that discovery tools name it too.
  dds_ = std::make_unique<services::DdsNode>(dds, "quad_controller/" + instance_name_,
                                             services::VehicleScope::of(config_.vehicle_id));
  const services::Deadline deadline{config_.loop.deadline_s};
  command_.vehicle_id(config_.vehicle_id);  // before the state listener can run
  // The control writer offers the loop's DEADLINE (the monitor requests it) and counts its misses.
  // The state reader requests none: a reader deadline costs a timer restart per sample on the
  // control path (docs/architecture.md, Deadlines); a silent plant shows in the plant's and the
  // monitor's figures.
  // Exclusive ownership: the writer offers controller.ownership_strength; the plant applies the
  // strongest live controller's commands only (docs/architecture.md, Exclusive ownership).
  control_writer_ = dds_->createControlWriter(
      {instance_name_, config_.vehicle_id, config_.controller.ownership_strength}, deadline,
      &control_listener_, dds::StatusMask::offered_deadline_missed());
  status_writer_ = dds_->createWriter(services::kControllerStatusTopic);
  dds::StatusMask swap_mask = dds::StatusMask::sample_lost();
  swap_mask << dds::StatusMask::sample_rejected();
  swap_reader_ =
      dds_->createReader(services::kSwapRequestTopic, {}, &swap_listener_, swap_mask);
  // Last: its listener may run (the control path) as soon as it exists.
  dds::StatusMask mask = dds::StatusMask::data_available();
  mask << dds::StatusMask::subscription_matched();
  state_reader_ = dds_->createReader(services::kVehicleStateTopic, {}, &state_listener_, mask);
}

ControllerNode::~ControllerNode() {
  stop();
}

void ControllerNode::start() {
  stop_.store(false);
  auto& swap_condition = swap_reader_->get_statuscondition();
  swap_condition.set_enabled_statuses(dds::StatusMask::data_available());
  waitset_.attach_condition(swap_condition);
  waitset_.attach_condition(wake_);
  publishStatus(loop_.status());  // active_since_valid = false until the first state
  supervisor_ = std::thread([this] { supervise(); });
}

void ControllerNode::stop() {
  if (stopped_) return;
  stopped_ = true;
  stop_.store(true);
  wake_.set_trigger_value(true);
  if (supervisor_.joinable()) supervisor_.join();
  // The stage first: its release thread writes controls through dds_'s writer.
  if (injection_) injection_->stop();
  dds_->shutdown();
}

std::optional<services::InjectionReport> ControllerNode::injectionReport() const {
  if (!injection_) return std::nullopt;
  return injection_->report();
}

// ---- control path ----

void ControllerNode::StateListener::on_data_available(dds::DataReader* reader) {
  node_->onStates(reader);
}

void ControllerNode::ControlWriterListener::on_offered_deadline_missed(
    dds::DataWriter*, const dds::OfferedDeadlineMissedStatus& status) {
  if (status.total_count_change > 0 && node_->answer_watches_.flying()) {
    node_->dds_deadline_misses_.fetch_add(static_cast<uint64_t>(status.total_count_change),
                                          std::memory_order_relaxed);
  }
}

void ControllerNode::SwapReaderListener::on_sample_lost(dds::DataReader*,
                                                        const dds::SampleLostStatus& status) {
  if (status.total_count_change <= 0) return;
  node_->swap_dds_lost_.fetch_add(static_cast<uint64_t>(status.total_count_change),
                                  std::memory_order_relaxed);
  uint64_t suppressed = 0;
  if (lost_warning_.allow(services::steadyNowNs(), &suppressed)) {
    spdlog::warn("{} swap requests lost before the controller took them ({} in all; {} more "
                 "warnings suppressed)",
                 status.total_count_change, status.total_count, suppressed);
  }
}

void ControllerNode::SwapReaderListener::on_sample_rejected(
    dds::DataReader*, const dds::SampleRejectedStatus& status) {
  if (status.total_count_change == 0) return;
  node_->swap_dds_rejected_.fetch_add(status.total_count_change, std::memory_order_relaxed);
  uint64_t suppressed = 0;
  if (rejected_warning_.allow(services::steadyNowNs(), &suppressed)) {
    spdlog::warn("{} swap requests refused by the swap reader's resource limits (its history is "
                 "full; the reliable writer holds and resends them; {} in all; {} more warnings "
                 "suppressed)",
                 status.total_count_change, status.total_count, suppressed);
  }
}

ControllerNode::SwapCounts ControllerNode::swapCounts() const {
  SwapCounts c;
  c.received = requests_received_.load(std::memory_order_relaxed);
  c.resent = requests_resent_.load(std::memory_order_relaxed);
  c.rate_limited = requests_rate_limited_.load(std::memory_order_relaxed);
  c.superseded = requests_superseded_.load(std::memory_order_relaxed);
  c.forgotten = requests_forgotten_.load(std::memory_order_relaxed);
  c.dds_lost = swap_dds_lost_.load(std::memory_order_relaxed);
  c.dds_rejected = swap_dds_rejected_.load(std::memory_order_relaxed);
  return c;
}

void ControllerNode::StateListener::on_subscription_matched(
    dds::DataReader*, const dds::SubscriptionMatchedStatus& info) {
  if (info.current_count_change > 0) {
    spdlog::info("state writer matched ({} now)", info.current_count);
  } else if (info.current_count_change < 0) {
    spdlog::info("state writer gone ({} left)", info.current_count);
  }
}

void ControllerNode::raiseControlPathPriority() {
  // Whichever thread delivers states runs the control path.
  services::applyFifoPriorityOncePerThread(config_.controller.control_thread_priority,
                                           "controller.control_thread_priority",
                                           "control path thread");
}

void ControllerNode::onStates(dds::DataReader* reader) {
  raiseControlPathPriority();
  if (injection_) {
    while (reader->take_next_sample(&received_.state, &received_.info) ==
           ReturnCode_t::RETCODE_OK) {
      if (received_.info.valid_data) injection_->push(received_);
    }
    return;
  }
  // Keep-last 1 history: normally one sample per callback; take everything there is anyway.
  while (reader->take_next_sample(&state_, &state_info_) == ReturnCode_t::RETCODE_OK) {
    if (!state_info_.valid_data) continue;
    handleState(services::systemNowNs() + config_.controller.test_clock_shift_ns);
  }
}

void ControllerNode::deliverState(const ReceivedState& r) {
  raiseControlPathPriority();
  state_ = r.state;
  state_info_ = r.info;
  // Received, for the loop, when released.
  handleState(services::systemNowNs() + config_.controller.test_clock_shift_ns);
}

void ControllerNode::handleState(int64_t reception_ns) {
  if (state_.vehicle_id() != config_.vehicle_id) {
    loop_.countRejectedState();
    uint64_t suppressed = 0;
    if (vehicle_warning_.allow(services::steadyNowNs(), &suppressed)) {
      spdlog::warn("state seq {} for vehicle {} ignored: this controller is vehicle {} ({} more)",
                   state_.seq(), state_.vehicle_id(), config_.vehicle_id, suppressed);
    }
    return;
  }
  // Each writer's seqs are accounted on their own, and a writer beyond its admitted rate is
  // dropped here, before any solve, so a second writer of this vehicle can neither corrupt the
  // plant's accounting nor take the control path's time from it (state_writers.h).
  WriterKey writer;
  const auto& handle = state_info_.publication_handle;
  for (std::size_t i = 0; i < writer.size(); ++i) writer[i] = handle.value[i];
  const int64_t steady_now = services::steadyNowNs();
  const StateWriters::Admission admission = writers_.onState(writer, steady_now);
  if (admission.fresh) {
    loop_.forgetWriter(admission.slot);
    answer_watches_.forget(admission.slot);
    uint64_t suppressed = 0;
    if (writer_log_.allow(steady_now, &suppressed)) {
      spdlog::info("state writer {} of vehicle {} heard (slot {}; {} writers so far, {} states "
                   "of writers beyond {} slots)",
                   writerName(writer), config_.vehicle_id, admission.slot, writers_.writersSeen(),
                   writers_.overflows(), kMaxStateWriters);
    }
  }
  if (!admission.admitted) {
    uint64_t suppressed = 0;
    if (flood_warning_.allow(steady_now, &suppressed)) {
      spdlog::warn("state seq {} from writer {} dropped unsolved: the writer sends faster than "
                   "{:.0f} states/s ({} dropped in all)",
                   state_.seq(), writerName(writer), kStateRateFactor * config_.loop.rate_hz,
                   writers_.dropped());
    }
    return;
  }
  answer_watches_.stateArrived(admission.slot, (state_.flags() & msg::STATE_FLAG_FINAL) != 0);
  const auto& xs = state_.x();
  for (int i = 0; i < 12; ++i) {
    if (!std::isfinite(xs[i])) {
      if (loop_.countRejectedState(state_.seq(), admission.slot)) {
        demoteWriter(admission.slot, writer, steady_now);
      }
      uint64_t suppressed = 0;
      if (finite_warning_.allow(services::steadyNowNs(), &suppressed)) {
        spdlog::warn("state seq {} rejected: x[{}] ({}) = {} is not finite ({} more rejected)",
                     state_.seq(), i, kStateNames[i], xs[i], suppressed);
      }
      return;
    }
  }
  const model::State x = Eigen::Map<const model::State>(xs.data());
  const bool stepped = loop_.step(state_.seq(), x, &result_, admission.slot);
  if (result_.seq_anomaly) demoteWriter(admission.slot, writer, steady_now);
  if (!stepped) {
    uint64_t suppressed = 0;
    if (failure_warning_.allow(services::steadyNowNs(), &suppressed)) {
      spdlog::warn("no control for state seq {} ({} law): {} ({} more failures)", state_.seq(),
                   control::toString(result_.kind), result_.error, suppressed);
    }
    return;
  }
  command_.state_seq(state_.seq());
  command_.state_stamp_ns(state_.stamp_ns());
  command_.state_source_time_ns(services::toNanoseconds(state_info_.source_timestamp));
  command_.state_reception_time_ns(reception_ns);
  for (int i = 0; i < 4; ++i) command_.u()[i] = result_.u(i);
  command_.solve_time_ns(result_.solve_time_ns);
  command_.controller(services::toMsg(result_.kind));
  command_.law_generation(result_.generation);
  // A resent state gets the same answer with the same cycle number: one cycle, sent again.
  if (!result_.repeated) ++cycle_;
  command_.cycle(cycle_);
  uint64_t suppressed = 0;
  // A test's clock shift moves the control's source timestamp too (Fast DDS stamps it otherwise).
  bool written = false;
  if (config_.controller.test_clock_shift_ns == 0) {
    written = control_writer_->write(&command_);
  } else {
    const int64_t stamp_ns = services::systemNowNs() + config_.controller.test_clock_shift_ns;
    written = control_writer_->write_w_timestamp(
                  &command_, eprosima::fastrtps::rtps::c_InstanceHandle_Unknown,
                  services::toDdsTime(stamp_ns)) == ReturnCode_t::RETCODE_OK;
  }
  if (!written) {
    if (write_warning_.allow(services::steadyNowNs(), &suppressed)) {
      spdlog::warn("cannot write the control for state seq {} ({} more)", state_.seq(), suppressed);
    }
    return;
  }
  watchDeadline(admission.slot);
}

void ControllerNode::demoteWriter(std::size_t slot, const WriterKey& writer, int64_t now_ns) {
  const uint64_t before = writers_.demotions();
  writers_.demote(slot, now_ns);
  uint64_t suppressed = 0;
  if (writers_.demotions() != before && demotion_log_.allow(now_ns, &suppressed)) {
    spdlog::warn("state writer {} of vehicle {} demoted for {} s: its seq jumped or went back "
                 "(state seq {}); its states are admitted at {:.0f}/s meanwhile ({} demotions in "
                 "all; {} more not logged)",
                 writerName(writer), config_.vehicle_id, static_cast<double>(kDemotionNs) * 1e-9,
                 state_.seq(), kDemotedRateFactor * config_.loop.rate_hz, writers_.demotions(),
                 suppressed);
  }
}

void ControllerNode::watchDeadline(std::size_t slot) {
  if ((state_.flags() & msg::STATE_FLAG_LOCKSTEP) != 0) return;
  const int64_t now = services::steadyNowNs();
  const services::DeadlineCounter::Gap g = answer_watches_.answered(
      slot, state_.seq(), (state_.flags() & msg::STATE_FLAG_FINAL) != 0, now);
  if (g.missed > 0) {
    uint64_t suppressed = 0;
    if (deadline_warning_.allow(now, &suppressed)) {
      spdlog::warn(
          "no control for {:.3f} ms before the one for state seq {} of writer slot {} (deadline "
          "{} ms; {} more not logged)",
          static_cast<double>(g.gap_ns) * 1e-6, state_.seq(), slot,
          config_.loop.deadline_s * 1e3, suppressed);
    }
  }
}

// ---- supervisor ----

void ControllerNode::supervise() {
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(config_.controller.status_period_s));
  const auto started = std::chrono::steady_clock::now();
  auto next_heartbeat = started + period;
  auto next_no_state_warn = started + kNoStateWarnAfter;
  while (!stop_.load()) {
    while (swap_reader_->take_next_sample(&swap_, &swap_info_) == ReturnCode_t::RETCODE_OK) {
      if (swap_info_.valid_data) handleSwapRequest(swap_);
    }
    // Every outcome goes out in a status: at once for the requests just taken (one status per
    // kRecentRequests outcomes at most, see listOutcome), so a reader keeping 16 statuses holds
    // the outcomes of 128 requests.
    bool publish = unpublished_outcomes_ > 0;
    const ControlLoopStatus s = loop_.status();
    if (awaiting_apply_ && s.applied_request_id == pending_request_id_) {
      awaiting_apply_ = false;
      last_request_id_ = pending_request_id_;
      last_request_result_ = msg::REQUEST_APPLIED;
      last_request_message_ = std::string("applied: ") + control::toString(s.active) +
                              " (weight generation " + std::to_string(s.generation) +
                              ") from seq " + std::to_string(s.active_since_seq);
      recordOutcome(last_request_id_, msg::REQUEST_APPLIED);
      spdlog::info("request {} {}", last_request_id_, last_request_message_);
      publish = true;
    }
    if (!since_valid_published_ && s.active_since_valid) {
      since_valid_published_ = true;
      spdlog::info("first state seq {} answered by the {} law", s.active_since_seq,
                   control::toString(s.active));
      publish = true;
    }
    const auto now = std::chrono::steady_clock::now();
    if (!since_valid_published_ && now >= next_no_state_warn) {
      dds::SubscriptionMatchedStatus matched;
      (void)state_reader_->get_subscription_matched_status(matched);
      spdlog::warn(
          "no state of vehicle {} answered in {:.0f} s since start ({} state writers matched): "
          "not controlling and not a hot standby; is the vehicle's plant running on DDS domain "
          "{}, and do both hold keystores of one CA that allow this vehicle?{}",
          config_.vehicle_id, std::chrono::duration<double>(now - started).count(),
          matched.current_count, dds_->domainId(), dds_->aloneHint());
      next_no_state_warn = now + kNoStateWarnEvery;
    }
    if (publish || now >= next_heartbeat) {
      publishStatus(s);
      next_heartbeat = now + period;
    }
    auto wait = std::chrono::duration_cast<std::chrono::nanoseconds>(next_heartbeat - now);
    if (awaiting_apply_) {
      wait = kApplyPollPeriod;
    } else if (!since_valid_published_) {
      wait = std::min<std::chrono::nanoseconds>(wait, kFirstStatePollPeriod);
    }
    if (wait.count() > 0) {
      // Returns on a swap request, on stop() or at the timeout; which one does not matter.
      dds::ConditionSeq active;
      (void)waitset_.wait(active,
                          services::toDuration(std::chrono::duration<double>(wait).count()));
    }
  }
}

ControllerNode::Handled* ControllerNode::findHandled(uint64_t id) {
  for (std::size_t i = 0; i < handled_count_; ++i) {
    if (handled_[i].id == id) return &handled_[i];
  }
  return nullptr;
}

void ControllerNode::listOutcome(uint64_t id, uint32_t result) {
  // The recent list holds kRecentRequests outcomes: publish before one would drop out unseen.
  if (unpublished_outcomes_ >= kRecentRequests) publishStatus(loop_.status());
  outcomes_.record(id, result);
  ++unpublished_outcomes_;
}

void ControllerNode::recordOutcome(uint64_t id, uint32_t result) {
  listOutcome(id, result);
  if (result == msg::REQUEST_SUPERSEDED) {
    requests_superseded_.fetch_add(1, std::memory_order_relaxed);
  }
  const int64_t now = services::steadyNowNs();
  if (Handled* h = findHandled(id)) {
    h->result = result;
    h->answered_ns = now;
    return;
  }
  if (handled_count_ == handled_.size()) {
    requests_forgotten_.fetch_add(1, std::memory_order_relaxed);  // the oldest makes room
  }
  handled_[handled_next_] = {id, result, now};
  handled_next_ = (handled_next_ + 1) % handled_.size();
  handled_count_ = std::min(handled_count_ + 1, handled_.size());
}

bool ControllerNode::takeSwapToken(int64_t now_ns) {
  const double burst = static_cast<double>(config_.controller.swap_request_burst);
  const double elapsed_s = static_cast<double>(std::max<int64_t>(0, now_ns - swap_tokens_ns_)) * 1e-9;
  swap_tokens_ = std::min(burst, swap_tokens_ + elapsed_s * config_.controller.max_swap_requests_per_s);
  swap_tokens_ns_ = now_ns;
  if (swap_tokens_ < 1.0) return false;
  swap_tokens_ -= 1.0;
  return true;
}

void ControllerNode::handleSwapRequest(const msg::SwapRequest& request) {
  if (request.vehicle_id() != config_.vehicle_id) {
    spdlog::debug("swap request {} for vehicle {} ignored", request.request_id(),
                  request.vehicle_id());
    return;
  }
  const uint64_t id = request.request_id();
  if (id == 0) {
    // 0 names the initial law in the status; an answer to it would be ambiguous.
    spdlog::warn("swap request with request_id 0 ignored: request ids must be non-zero");
    return;
  }
  const int64_t now = services::steadyNowNs();
  // A requester resends until it hears its outcome; handle each id once, and answer a resend
  // again (its outcome back at the front of the recent list): the status that carried the
  // first answer may have been replaced before the requester read it.
  if (Handled* h = findHandled(id)) {
    requests_resent_.fetch_add(1, std::memory_order_relaxed);
    if (now - h->answered_ns >= kReanswerPeriodNs) {
      h->answered_ns = now;
      listOutcome(id, h->result);
      spdlog::debug("swap request {} repeated; answered again: {}", id,
                    contract::requestResultName(h->result));
    }
    return;
  }
  requests_received_.fetch_add(1, std::memory_order_relaxed);

  const std::string name = request.controller().to_string();
  std::optional<WeightDiagonals> weights;
  if (request.has_weights()) weights = WeightDiagonals{request.q_diag(), request.r_diag()};
  if (!takeSwapToken(now)) {
    // Before any validation: a flood costs no ARE solve and never switches the law.
    requests_rate_limited_.fetch_add(1, std::memory_order_relaxed);
    last_request_id_ = id;
    last_request_result_ = msg::REQUEST_REJECTED;
    char why[160];
    std::snprintf(why, sizeof why,
                  "too many requests: at most %g per s and %u at once "
                  "(controller.max_swap_requests_per_s, swap_request_burst); try again later",
                  config_.controller.max_swap_requests_per_s,
                  config_.controller.swap_request_burst);
    last_request_message_ = why;
    recordOutcome(id, msg::REQUEST_REJECTED);
    uint64_t suppressed = 0;
    if (rate_limit_warning_.allow(now, &suppressed)) {
      spdlog::warn("swap request {} ('{}'{}) rejected: {} ({} more rejected so)", id, name,
                   weights ? ", new weights" : "", last_request_message_, suppressed);
    }
    return;
  }

  const uint64_t previous_pending = awaiting_apply_ ? pending_request_id_ : 0;
  const SwapOutcome o = loop_.requestSwap(id, name, weights);
  last_request_id_ = id;
  last_request_message_ = o.message;
  if (o.result == SwapOutcome::Result::kRejected) {
    // A request still pending stays pending; its APPLIED is reported when it comes.
    last_request_result_ = msg::REQUEST_REJECTED;
    recordOutcome(id, msg::REQUEST_REJECTED);
    spdlog::warn("swap request {} ('{}'{}) rejected: {}", id, name, weights ? ", new weights" : "",
                 o.message);
  } else {
    last_request_result_ = msg::REQUEST_PENDING;
    if (previous_pending != 0) {
      // requestSwap took the pending selection back, or found that the control path had
      // already installed it (the supervisor had not polled since): either way its outcome is
      // final now.
      recordOutcome(previous_pending,
                    o.superseded ? msg::REQUEST_SUPERSEDED : msg::REQUEST_APPLIED);
      if (!o.superseded) {
        spdlog::info("request {} applied before request {} arrived", previous_pending, id);
      }
    }
    recordOutcome(id, msg::REQUEST_PENDING);
    awaiting_apply_ = true;
    pending_request_id_ = id;
    if (o.superseded) {
      spdlog::info("swap request {} superseded request {} before it applied", id,
                   o.superseded_request_id);
    }
    spdlog::info("swap request {} ('{}'{}) {}", id, name, weights ? ", new weights" : "",
                 o.message);
  }
}

void ControllerNode::publishStatus(const ControlLoopStatus& s) {
  unpublished_outcomes_ = 0;
  status_msg_.vehicle_id(config_.vehicle_id);
  status_msg_.active_controller(control::toString(s.active));
  status_msg_.law_generation(s.generation);
  status_msg_.active_since_seq(s.active_since_seq);
  status_msg_.active_since_valid(s.active_since_valid);
  status_msg_.q_diag(s.q_diag);
  status_msg_.r_diag(s.r_diag);
  status_msg_.last_request_id(last_request_id_);
  for (std::size_t i = 0; i < kRecentRequests; ++i) {
    status_msg_.recent_request_ids()[i] = outcomes_.entries()[i].id;
    status_msg_.recent_request_results()[i] = outcomes_.entries()[i].result;
  }
  status_msg_.last_request_result(last_request_result_);
  // string<256>: say so when the message does not fit.
  constexpr std::size_t kMaxMessage = 256;
  if (last_request_message_.size() > kMaxMessage) {
    status_msg_.last_request_message(last_request_message_.substr(0, kMaxMessage - 3) + "...");
  } else {
    status_msg_.last_request_message(last_request_message_);
  }
  status_msg_.states_received(s.states);
  status_msg_.controls_published(s.controls);
  status_msg_.states_rejected(s.states_rejected);
  status_msg_.solve_failures(s.solve_failures);
  status_msg_.seq_gaps(s.seq_gaps);
  status_msg_.swaps_applied(s.swaps_applied);
  const SwapCounts sc = swapCounts();
  status_msg_.swaps_rejected(s.swaps_rejected + sc.rate_limited);
  status_msg_.swaps_rate_limited(sc.rate_limited);
  status_msg_.swaps_superseded(sc.superseded);
  status_msg_.seq_jumps(s.seq_jumps);
  status_msg_.seq_regressions(s.seq_regressions);
  status_msg_.states_flood_dropped(writers_.dropped());
  status_msg_.deadline_misses(deadlineMisses());
  status_msg_.dds_deadline_misses(ddsDeadlineMisses());
  status_msg_.instance_name(instance_name_);
  status_msg_.ownership_strength(config_.controller.ownership_strength);
  status_msg_.ownership_conflicts(ownershipConflicts());
  status_msg_.stamp_ns(services::systemNowNs());
  if (!status_writer_->write(&status_msg_)) {
    spdlog::warn("cannot write the controller status");
  }
  spdlog::debug("status: {} gen {} since {} request {} {}", control::toString(s.active),
                s.generation, s.active_since_seq, last_request_id_,
                contract::requestResultName(last_request_result_));
}

}  // namespace quad::controller
