#include "services/monitor/monitor_node.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <map>
#include <mutex>
#include <string>
#include <utility>

#include "idl/control_command.h"
#include "idl/control_commandPubSubTypes.h"
#include "idl/controller_swap.h"
#include "idl/controller_swapPubSubTypes.h"
#include "idl/plant_report.h"
#include "idl/plant_reportPubSubTypes.h"
#include "idl/vehicle_state.h"
#include "idl/vehicle_statePubSubTypes.h"
#include "services/dds/idl_codes.h"
#include "services/monitor/monitor_stats.h"
#include "services/runtime/clock.h"

namespace quad::monitor {
namespace {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;
using services::systemNowNs;
using services::toNanoseconds;

// proto3 rejects invalid UTF-8 in string fields: keep DDS strings to printable ASCII.
std::string asciiOnly(const char* text) {
  std::string s(text);
  for (char& ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    if (u >= 0x80 || (u < 0x20 && ch != '\t')) ch = '?';
  }
  return s;
}

// The run log's law of a wire law code; a code that names no law is recorded as classic.
pb::ControllerType lawOf(uint32_t code) {
  return services::toRunlog(code).value_or(pb::CLASSIC);
}

int64_t receptionNs(const dds::SampleInfo& info, int64_t monitor_time_ns) {
  const int64_t t = toNanoseconds(info.reception_timestamp);
  return t > 0 ? t : monitor_time_ns;
}

// The 16 bytes of the sample's writer GUID (its publication handle).
void setWriterGuid(const dds::SampleInfo& info, std::string* out) {
  const auto& v = info.publication_handle.value;
  out->resize(16);
  for (std::size_t i = 0; i < 16; ++i) (*out)[i] = static_cast<char>(v[i]);
}

void convert(const msg::VehicleState& m, const dds::SampleInfo& info, pb::Record* rec) {
  auto* s = rec->mutable_state();
  s->set_vehicle_id(m.vehicle_id());
  s->set_seq(m.seq());
  s->set_sim_time_s(m.sim_time_s());
  s->set_stamp_ns(m.stamp_ns());
  for (double x : m.x()) s->add_x(x);
  for (double u : m.u_applied()) s->add_u_applied(u);
  s->set_answered_seq(m.answered_seq());
  s->set_flags(m.flags());
  s->set_source_time_ns(toNanoseconds(info.source_timestamp));
  s->set_reception_time_ns(receptionNs(info, rec->monitor_time_ns()));
  setWriterGuid(info, s->mutable_writer_guid());
}

void convert(const msg::ControlCommand& m, const dds::SampleInfo& info, pb::Record* rec) {
  auto* c = rec->mutable_control();
  c->set_vehicle_id(m.vehicle_id());
  c->set_state_seq(m.state_seq());
  c->set_state_stamp_ns(m.state_stamp_ns());
  c->set_state_source_time_ns(m.state_source_time_ns());
  c->set_state_reception_time_ns(m.state_reception_time_ns());
  for (double u : m.u()) c->add_u(u);
  c->set_solve_time_ns(m.solve_time_ns());
  c->set_controller(lawOf(static_cast<uint32_t>(m.controller())));
  c->set_law_generation(m.law_generation());
  c->set_cycle(m.cycle());
  c->set_source_time_ns(toNanoseconds(info.source_timestamp));
  c->set_reception_time_ns(receptionNs(info, rec->monitor_time_ns()));
  setWriterGuid(info, c->mutable_writer_guid());
}

void convert(const msg::ControllerStatus& m, const dds::SampleInfo& info, pb::Record* rec) {
  auto* s = rec->mutable_status();
  s->set_vehicle_id(m.vehicle_id());
  s->set_active_controller(asciiOnly(m.active_controller().c_str()));
  s->set_instance_name(asciiOnly(m.instance_name().c_str()));
  s->set_ownership_strength(m.ownership_strength());
  s->set_law_generation(m.law_generation());
  s->set_active_since_seq(m.active_since_seq());
  s->set_active_since_valid(m.active_since_valid());
  for (double q : m.q_diag()) s->add_q_diag(q);
  for (double r : m.r_diag()) s->add_r_diag(r);
  s->set_last_request_id(m.last_request_id());
  s->set_last_request_result(m.last_request_result());
  s->set_last_request_message(asciiOnly(m.last_request_message().c_str()));
  s->set_states_received(m.states_received());
  s->set_controls_published(m.controls_published());
  s->set_states_rejected(m.states_rejected());
  s->set_solve_failures(m.solve_failures());
  s->set_seq_gaps(m.seq_gaps());
  s->set_swaps_applied(m.swaps_applied());
  s->set_swaps_rejected(m.swaps_rejected());
  s->set_deadline_misses(m.deadline_misses());
  s->set_dds_deadline_misses(m.dds_deadline_misses());
  s->set_stamp_ns(m.stamp_ns());
  s->set_source_time_ns(toNanoseconds(info.source_timestamp));
  s->set_reception_time_ns(receptionNs(info, rec->monitor_time_ns()));
}

void convert(const msg::PlantReport& m, const dds::SampleInfo& info, pb::Record* rec) {
  auto* r = rec->mutable_plant_report();
  r->set_vehicle_id(m.vehicle_id());
  r->set_report_index(m.report_index());
  for (const auto& s : m.samples()) {
    auto* o = r->add_samples();
    o->set_seq(s.seq());
    o->set_loop_latency_ns(s.loop_latency_ns());
    o->set_control_one_way_ns(s.control_one_way_ns());
    o->set_one_way_to_controller_ns(s.one_way_to_controller_ns());
    o->set_one_way_to_plant_ns(s.one_way_to_plant_ns());
    o->set_solve_time_ns(s.solve_time_ns());
    o->set_controller(lawOf(s.controller()));
    o->set_late(s.late());
  }
  r->set_cycles(m.cycles());
  r->set_controls_on_time(m.controls_on_time());
  r->set_controls_late(m.controls_late());
  r->set_controls_missing(m.controls_missing());
  r->set_controls_duplicate(m.controls_duplicate());
  r->set_controls_rejected(m.controls_rejected());
  r->set_samples_dropped(m.samples_dropped());
  r->set_failsafe_entries(m.failsafe_entries());
  r->set_failsafe_cycles(m.failsafe_cycles());
  r->set_failsafe_active(m.failsafe_active());
  r->set_overruns(m.overruns());
  r->set_deadline_misses(m.deadline_misses());
  r->set_dds_deadline_misses(m.dds_deadline_misses());
  r->set_sim_time_s(m.sim_time_s());
  r->set_in_command(asciiOnly(m.in_command().c_str()));
  r->set_in_command_strength(m.in_command_strength());
  r->set_in_command_since_seq(m.in_command_since_seq());
  r->set_in_command_since_ns(m.in_command_since_ns());
  r->set_takeovers(m.takeovers());
  // A plant's doubles may be anything: an estimate beyond what int64 ns stamps can give (about
  // 292 years), negative bounds and NaN are no estimate; a drift beyond 1e6 ppm is no drift.
  constexpr double kMaxOffsetNs = 9.2e18;
  const bool offset_ok = m.clock_offset_valid() && std::abs(m.clock_offset_ns()) <= kMaxOffsetNs &&
                         m.clock_offset_bound_ns() >= 0 &&
                         m.clock_offset_bound_ns() <= kMaxOffsetNs;
  r->set_clock_offset_valid(offset_ok);
  r->set_clock_offset_ns(offset_ok ? m.clock_offset_ns() : 0.0);
  r->set_clock_offset_bound_ns(offset_ok ? m.clock_offset_bound_ns() : 0.0);
  const bool drift_ok = offset_ok && m.clock_drift_valid() && std::abs(m.clock_drift_ppm()) <= 1e6;
  r->set_clock_drift_valid(drift_ok);
  r->set_clock_drift_ppm(drift_ok ? m.clock_drift_ppm() : 0.0);
  r->set_clock_exchanges(m.clock_exchanges());
  r->set_takeover_max_cycles_without_control(m.takeover_max_cycles_without_control());
  r->set_ownership_conflicts(m.ownership_conflicts());
  r->set_source_time_ns(toNanoseconds(info.source_timestamp));
  r->set_reception_time_ns(receptionNs(info, rec->monitor_time_ns()));
}

// The first sample a reader takes: logged for the controller status (deploy/run_system.sh
// waits for the line before it swaps, so that the monitor sees every swap), nothing otherwise.
template <typename Msg>
void logFirstSample(const Msg&) {}
void logFirstSample(const msg::ControllerStatus& m) {
  spdlog::info("controller status heard (vehicle {}, controller '{}')", m.vehicle_id(),
               asciiOnly(m.instance_name().c_str()));
}

/// Takes the samples of one reader, converts them and passes them on. Its members serve one
/// thread at a time: DDS serializes on_data_available per reader. The instance -> vehicle map
/// is also read by the deadline callback (locked).
template <typename Msg>
class TopicListener : public dds::DataReaderListener {
 public:
  TopicListener(const RecordSink* sink, const char* deadline_kind, uint32_t fallback_vehicle)
      : sink_(sink), deadline_kind_(deadline_kind), fallback_vehicle_(fallback_vehicle) {}

  void on_data_available(dds::DataReader* reader) override { drain(reader); }

  void drain(dds::DataReader* reader) {
    while (reader->take_next_sample(&msg_, &info_) == ReturnCode_t::RETCODE_OK) {
      if (!info_.valid_data) continue;  // dispose / unregister notifications
      if (!first_taken_) {
        first_taken_ = true;
        logFirstSample(msg_);
      }
      {
        std::lock_guard<std::mutex> lock(mutex_);
        remember(info_.instance_handle, msg_.vehicle_id());
        sample_since_event_ = true;
        if (pending_count_ > 0) emitPendingLocked(std::chrono::steady_clock::now());
      }
      record_.Clear();
      record_.set_monitor_time_ns(systemNowNs());
      convert(msg_, info_, &record_);
      (*sink_)(record_);
    }
  }

  /// Records the misses still summed up (at shutdown, once no callback runs any more).
  void flushPending() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (pending_count_ > 0) emitPendingLocked(std::chrono::steady_clock::now());
  }

  // A miss right after samples is recorded at once, so that it falls between the right
  // records (the aggregator counts only misses while the loop runs). Without samples (plant
  // stopped) the reader misses every period forever: those misses are summed into one event
  // per second, and the sum is recorded before the next sample at the latest.
  void on_requested_deadline_missed(
      dds::DataReader* reader,
      const eprosima::fastrtps::RequestedDeadlineMissedStatus& status) override {
    if (deadline_kind_ == nullptr || status.total_count_change == 0) return;
    std::lock_guard<std::mutex> lock(mutex_);
    const uint32_t vehicle = vehicleOf(status.last_instance_handle);
    const auto now = std::chrono::steady_clock::now();
    if (pending_count_ > 0 && vehicle != pending_vehicle_) emitPendingLocked(now);
    if (topic_name_.empty()) topic_name_ = reader->get_topicdescription()->get_name();
    pending_vehicle_ = vehicle;
    pending_count_ += status.total_count_change;
    pending_total_ = status.total_count;
    if (sample_since_event_ || now - last_event_ >= std::chrono::seconds(1)) {
      emitPendingLocked(now);
    }
  }

 private:
  // Callers hold mutex_.
  void remember(const dds::InstanceHandle_t& handle, uint32_t vehicle) {
    auto it = vehicles_.find(handle);
    if (it == vehicles_.end()) {
      vehicles_.emplace(handle, vehicle);  // once per vehicle
    } else {
      it->second = vehicle;
    }
  }
  uint32_t vehicleOf(const dds::InstanceHandle_t& handle) const {
    const auto it = vehicles_.find(handle);
    return it == vehicles_.end() ? fallback_vehicle_ : it->second;
  }
  void emitPendingLocked(std::chrono::steady_clock::time_point now) {
    pb::Record rec;
    rec.set_monitor_time_ns(systemNowNs());
    auto* ev = rec.mutable_event();
    ev->set_vehicle_id(pending_vehicle_);
    ev->set_kind(deadline_kind_);
    ev->set_count(pending_count_);
    ev->set_detail("no sample on " + topic_name_ + " within the deadline (reader total " +
                   std::to_string(pending_total_) + ")");
    pending_count_ = 0;
    sample_since_event_ = false;
    last_event_ = now;
    (*sink_)(rec);
  }

  const RecordSink* sink_;
  const char* deadline_kind_;
  uint32_t fallback_vehicle_;
  Msg msg_;
  bool first_taken_ = false;  // one sample taken (logFirstSample)
  dds::SampleInfo info_;
  pb::Record record_;  // reused: its repeated fields keep their capacity
  // Shared by the data and deadline callbacks (different DDS threads).
  std::mutex mutex_;
  std::map<dds::InstanceHandle_t, uint32_t> vehicles_;
  std::string topic_name_;
  bool sample_since_event_ = true;
  uint32_t pending_vehicle_ = 0;
  uint64_t pending_count_ = 0;
  uint32_t pending_total_ = 0;
  std::chrono::steady_clock::time_point last_event_{};
};

}  // namespace

class MonitorNode::Listeners {
 public:
  Listeners(const RecordSink* sink, uint32_t fallback)
      : state(sink, kEventDeadlineMissedState, fallback),
        control(sink, kEventDeadlineMissedControl, fallback),
        status(sink, nullptr, fallback),
        report(sink, nullptr, fallback) {}
  TopicListener<msg::VehicleState> state;
  TopicListener<msg::ControlCommand> control;
  TopicListener<msg::ControllerStatus> status;
  TopicListener<msg::PlantReport> report;
};

MonitorNode::MonitorNode(const services::DdsOptions& dds_options, const MonitorNodeOptions& options,
                         RecordSink sink)
    : sink_(std::move(sink)),
      listeners_(std::make_unique<Listeners>(&sink_, options.fallback_vehicle_id)),
      node_(std::make_unique<services::DdsNode>(dds_options, "quad_monitor",
                                               services::VehicleScope::every())),
      input_(node_->inputCounters()),
      control_writers_(node_->controlWriters()) {
  const services::Deadline deadline{options.deadline_s *
                                    static_cast<double>(options.every_nth_cycle)};
  const dds::StatusMask data_and_deadline = dds::StatusMask::data_available()
                                            << dds::StatusMask::requested_deadline_missed();
  node_->createReader(services::kVehicleStateTopic, deadline, &listeners_->state, data_and_deadline,
                      options.every_nth_cycle);
  node_->createReader(services::kControlCommandTopic, deadline, &listeners_->control,
                      data_and_deadline, options.every_nth_cycle);
  node_->createReader(services::kControllerStatusTopic, {}, &listeners_->status,
                      dds::StatusMask::data_available());
  node_->createReader(services::kPlantReportTopic, {}, &listeners_->report,
                      dds::StatusMask::data_available());
}

MonitorNode::~MonitorNode() {
  shutdown();
}

void MonitorNode::shutdown() {
  if (!node_) return;
  node_->shutdown();
  node_.reset();
  listeners_->state.flushPending();
  listeners_->control.flushPending();
}

}  // namespace quad::monitor
