#include "services/plant/plant_node.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <thread>

#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "common/config/system_config.h"
#include "idl/control_command.h"
#include "idl/control_commandPubSubTypes.h"
#include "idl/plant_reportPubSubTypes.h"
#include "idl/vehicle_statePubSubTypes.h"
#include "services/contract/codes.h"
#include "services/runtime/clock.h"
#include "services/runtime/realtime.h"

namespace quad::plant {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

/// Runs on a DDS thread: converts each sample and classifies it; logs (rate-limited) what was
/// discarded. Holds no lock of its own.
// Passes on Fast DDS's count of the state writer's offered-deadline misses (reported as
// dds_deadline_misses beside the plant's own count; see services/runtime/deadline_counter.h).
class PlantNode::StateWriterListener : public dds::DataWriterListener {
 public:
  explicit StateWriterListener(PlantCore& core) : core_(core) {}
  void on_offered_deadline_missed(dds::DataWriter*,
                                  const dds::OfferedDeadlineMissedStatus& status) override {
    if (status.total_count_change > 0) {
      core_.addDdsDeadlineMisses(static_cast<uint64_t>(status.total_count_change));
    }
  }

 private:
  PlantCore& core_;
};

class PlantNode::ControlListener : public dds::DataReaderListener {
 public:
  ControlListener(PlantCore& core, std::shared_ptr<services::InCommandTracker> in_command,
                  int thread_priority)
      : core_(core), in_command_(std::move(in_command)), thread_priority_(thread_priority) {}
  /// Names the writers in takeover logs; set once the node exists, before any control.
  void setWriters(std::shared_ptr<const services::ControlWriterRegistry> writers) {
    writers_ = std::move(writers);
  }

  /// With injection: samples go to the stage, which calls deliver() at their release time.
  void setInjection(services::InjectionStage<ControlSample>* stage) { injection_ = stage; }

  void on_data_available(dds::DataReader* reader) override {
    msg::ControlCommand cmd;
    dds::SampleInfo info;
    while (reader->take_next_sample(&cmd, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      ControlSample s;
      s.vehicle_id = cmd.vehicle_id();
      s.state_seq = cmd.state_seq();
      s.state_stamp_ns = cmd.state_stamp_ns();
      s.u = cmd.u();
      s.solve_time_ns = cmd.solve_time_ns();
      const auto controller = static_cast<uint32_t>(cmd.controller());
      s.controller = controller <= 0xffu ? static_cast<uint8_t>(controller) : uint8_t{0xfe};
      s.source_time_ns = services::toNanoseconds(info.source_timestamp);
      s.state_source_time_ns = cmd.state_source_time_ns();
      s.state_reception_time_ns = cmd.state_reception_time_ns();
      s.writer = services::writerIdOf(info.publication_handle);
      if (injection_ != nullptr) {
        injection_->push(s);
      } else {
        deliver(s);
      }
    }
  }

  /// The control arrives at the core now (its loop latency ends here).
  void deliver(const ControlSample& s) {
    // Whichever thread delivers controls (a DDS receive thread, or the injection stage's)
    // closes the cycles.
    services::applyFifoPriorityOncePerThread(thread_priority_, "plant.loop_thread_priority",
                                             "control receive thread");
    const int64_t steady_now = services::steadyNowNs();
    const int64_t system_now = services::systemNowNs();
    const ControlResult r = core_.onControl(s, steady_now, system_now);
    if (r.verdict == Verdict::kOnTime || r.verdict == Verdict::kLateTaken) {
      if (auto t = in_command_->onApplied(s.writer, s.state_seq, system_now)) logCommand(*t);
    }
    report(s, r, steady_now);
  }

 private:
  void report(const ControlSample& s, const ControlResult& r, int64_t now) {
    uint64_t suppressed = 0;
    switch (r.verdict) {
      case Verdict::kRejectedValue:
        if (reject_warn_.allow(now, &suppressed)) {
          const std::string field =
              r.field >= 0 ? "u" + std::to_string(r.field + 1) : std::string("controller");
          spdlog::warn(
              "control answering state {} rejected: {} = {} ({}){}", s.state_seq, field, r.value,
              rejectRule(r.reason),
              suppressed > 0 ? fmt::format(" [{} more warnings suppressed]", suppressed) : "");
        }
        break;
      case Verdict::kRejectedFuture:
        if (future_warn_.allow(now, &suppressed)) {
          spdlog::warn(
              "control answering state {} rejected: only states up to {} have been published{}",
              s.state_seq, r.open_seq,
              suppressed > 0 ? fmt::format(" [{} more warnings suppressed]", suppressed) : "");
        }
        break;
      case Verdict::kLate:
        if (late_warn_.allow(now, &suppressed)) {
          spdlog::warn("late control: answers state {}, plant already at state {}{}", s.state_seq,
                       r.open_seq,
                       suppressed > 0 ? fmt::format(" [{} more late controls]", suppressed) : "");
        }
        break;
      case Verdict::kWrongVehicle:
        if (vehicle_log_.allow(now, &suppressed)) {
          spdlog::debug("control for vehicle {} ignored ({} more suppressed)", s.vehicle_id,
                        suppressed);
        }
        break;
      case Verdict::kDuplicate:
        if (duplicate_log_.allow(now, &suppressed)) {
          spdlog::debug("duplicate control for state {} discarded ({} more suppressed)",
                        s.state_seq, suppressed);
        }
        break;
      case Verdict::kOnTime:
      case Verdict::kLateTaken:
      case Verdict::kIgnored: break;
    }
  }

  // The first controller in command, and every takeover (from, to, seq, time), logged; takeovers
  // faster than the rate limit are counted (and in the report) but not each logged.
  void logCommand(const services::Takeover& t) {
    const std::string to = writers_ ? writers_->nameOf(t.to) : services::writerIdText(t.to);
    if (!t.had_previous) {
      spdlog::info("controller '{}' in command from state {}", to, t.seq);
      return;
    }
    uint64_t suppressed = 0;
    if (!takeover_log_.allow(services::steadyNowNs(), &suppressed)) return;
    const std::string from = writers_ ? writers_->nameOf(t.from) : services::writerIdText(t.from);
    spdlog::warn(
        "takeover: controller '{}' in command from state {} (t = {:.6f} s Unix), after '{}'; {} "
        "cycles without a control{}",
        to, t.seq, static_cast<double>(t.time_ns) * 1e-9, from, t.cycles_without_control,
        suppressed > 0 ? fmt::format(" [{} more takeovers not logged]", suppressed) : "");
  }

  PlantCore& core_;
  std::shared_ptr<services::InCommandTracker> in_command_;
  const int thread_priority_;
  std::shared_ptr<const services::ControlWriterRegistry> writers_;
  services::RateLimiter takeover_log_;
  services::InjectionStage<ControlSample>* injection_ = nullptr;
  services::RateLimiter reject_warn_;
  services::RateLimiter future_warn_;
  services::RateLimiter late_warn_;
  services::RateLimiter vehicle_log_;
  services::RateLimiter duplicate_log_;
};

PlantNode::PlantNode(const PlantNodeOptions& options, PlantCore& core)
    : in_command_(std::make_shared<services::InCommandTracker>()),
      listener_(std::make_unique<ControlListener>(core, in_command_,
                                                  options.control_thread_priority)),
      state_listener_(std::make_unique<StateWriterListener>(core)),
      injection_(options.control_injection
                     ? std::make_unique<services::InjectionStage<ControlSample>>(
                           *options.control_injection, options.injection_seed,
                           config::kControlToPlantStream, "control_to_plant",
                           [l = listener_.get()](const ControlSample& s) { l->deliver(s); })
                     : nullptr),
      node_(options.dds, "quad_plant", services::VehicleScope::of(options.vehicle_id)) {
  listener_->setInjection(injection_.get());
  state_writer_ =
      node_.createWriter(services::kVehicleStateTopic, {options.state_deadline_s},
                         options.count_deadline_misses ? state_listener_.get() : nullptr,
                         options.count_deadline_misses ? dds::StatusMask::offered_deadline_missed()
                                                       : dds::StatusMask::none());
  report_writer_ =
      node_.createWriter(services::kPlantReportTopic, {}, nullptr, dds::StatusMask::none());
  listener_->setWriters(node_.controlWriters());
  node_.createReader(services::kControlCommandTopic, {options.control_deadline_s}, listener_.get(),
                     dds::StatusMask::data_available());
  state_msg_.vehicle_id(options.vehicle_id);
  report_msg_.vehicle_id(options.vehicle_id);
  report_msg_.samples().reserve(kMaxReportSamples);
}

PlantNode::~PlantNode() {
  shutdown();
}

void PlantNode::shutdown() {
  if (const int64_t sent = final_sent_ns_.exchange(0); sent != 0) {
    const int64_t left = sent + kFinalLingerNs - services::steadyNowNs();
    if (left > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(left));
  }
  if (injection_) injection_->stop();
  node_.shutdown();
}

std::optional<services::InjectionReport> PlantNode::injectionReport() const {
  if (!injection_) return std::nullopt;
  return injection_->report();
}

bool PlantNode::publishState(const StateOut& state, uint32_t extra_flags) {
  state_msg_.seq(state.seq);
  state_msg_.sim_time_s(state.t);
  for (int i = 0; i < 12; ++i) state_msg_.x()[static_cast<std::size_t>(i)] = state.x(i);
  for (int i = 0; i < 4; ++i)
    state_msg_.u_applied()[static_cast<std::size_t>(i)] = state.u_applied(i);
  state_msg_.answered_seq(state.answered_seq);
  state_msg_.flags(state.flags | extra_flags);
  // Stamped last: the loop latency starts when the sample leaves.
  state_msg_.stamp_ns(services::steadyNowNs());
  if (state_writer_->write(&state_msg_)) {
    if (extra_flags & contract::kStateFinal) final_sent_ns_ = state_msg_.stamp_ns();
    return true;
  }
  uint64_t suppressed = 0;
  if (write_fail_warn_.allow(services::steadyNowNs(), &suppressed)) {
    spdlog::warn("writing state {} failed ({} more failures suppressed)", state.seq, suppressed);
  }
  return false;
}

bool PlantNode::publishReport(uint64_t report_index, const ReportBatch& batch) {
  report_msg_.report_index(report_index);
  auto& samples = report_msg_.samples();
  samples.resize(batch.count);
  for (std::size_t i = 0; i < batch.count; ++i) {
    const LoopSampleData& d = batch.samples[i];
    msg::LoopSample& m = samples[i];
    m.seq(d.seq);
    m.loop_latency_ns(d.loop_latency_ns);
    m.control_one_way_ns(d.control_one_way_ns);
    m.one_way_to_controller_ns(d.to_controller_ns);
    m.one_way_to_plant_ns(d.to_plant_ns);
    m.solve_time_ns(d.solve_time_ns);
    m.controller(d.controller);
    m.late(d.late);
  }
  const Counters& c = batch.counters;
  report_msg_.cycles(c.cycles);
  report_msg_.controls_on_time(c.controls_on_time);
  report_msg_.controls_late(c.controls_late);
  report_msg_.controls_missing(c.controls_missing);
  report_msg_.controls_duplicate(c.controls_duplicate);
  report_msg_.controls_rejected(c.controls_rejected);
  report_msg_.samples_dropped(c.samples_dropped);
  report_msg_.failsafe_entries(c.failsafe_entries);
  report_msg_.failsafe_cycles(c.failsafe_cycles);
  report_msg_.failsafe_active(c.failsafe_active);
  report_msg_.overruns(c.overruns);
  report_msg_.deadline_misses(c.deadline_misses);
  report_msg_.dds_deadline_misses(c.dds_deadline_misses);
  report_msg_.sim_time_s(c.sim_time_s);
  report_msg_.clock_offset_valid(batch.clock.valid);
  report_msg_.clock_offset_ns(batch.clock.offset_ns);
  report_msg_.clock_offset_bound_ns(batch.clock.bound_ns);
  report_msg_.clock_drift_valid(batch.clock.drift_valid);
  report_msg_.clock_drift_ppm(batch.clock.drift_ppm);
  report_msg_.clock_exchanges(batch.clock.exchanges);
  const CommandReport command = commandReport();
  report_msg_.in_command(command.in_command.valid ? command.name : std::string());
  report_msg_.in_command_strength(command.strength);
  report_msg_.in_command_since_seq(command.in_command.since_seq);
  report_msg_.in_command_since_ns(command.in_command.since_ns);
  report_msg_.takeovers(command.in_command.takeovers);
  report_msg_.takeover_max_cycles_without_control(command.in_command.max_cycles_without_control);
  report_msg_.ownership_conflicts(command.ownership_conflicts);
  if (report_writer_->write(&report_msg_)) return true;
  spdlog::warn("writing plant report {} failed", report_index);
  return false;
}

CommandReport PlantNode::commandReport() const {
  CommandReport r;
  r.in_command = in_command_->current();
  const auto writers = node_.controlWriters();
  if (r.in_command.valid) {
    if (const auto w = writers->find(r.in_command.writer)) {
      r.name = w->name;
      r.strength = w->strength;
    } else {
      r.name = services::writerIdText(r.in_command.writer);
    }
  }
  r.control_writers_seen = writers->seen();
  r.ownership_conflicts = writers->conflicts();
  return r;
}

void PlantNode::flushReports(double timeout_s) {
  report_writer_->wait_for_acknowledgments(services::toDuration(timeout_s));
}

}  // namespace quad::plant
