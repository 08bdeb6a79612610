#include "services/monitor/monitor_stats.h"

#include <spdlog/spdlog.h>
#include <cstdio>

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "services/monitor/sequence_tracker.h"
#include "services/runtime/summary.h"

namespace quad::monitor {

struct MonitorStats::Vehicle {
  Vehicle(uint32_t vehicle_id, const MonitorStatsOptions& options)
      : figures(vehicle_id), sequence(options.every_nth_cycle), transient(options.transient_s) {}

  VehicleFigures figures;
  SequenceTracker sequence;
  PlantTotals plant;
  StatusTracker status;
  StateRing ring;
  TransientMeter transient;   // of swaps_[transient.swapIndex()] while open
  int active_controller = 0;  // law the records are attributed to
  bool controller_from_control = false;
  // Exclusive ownership, from the plant's reports: the controller in command ("" until known),
  // the plant's takeover count, its longest gap across one, its ownership conflicts. Swaps are
  // tracked from the status of the controller in command only (before it is known, of the
  // first controller heard), so that a standby running another law is no swap.
  std::string in_command;
  uint64_t plant_takeovers = 0;
  uint64_t takeover_max_gap = 0;
  uint64_t plant_conflicts = 0;
  std::string status_source;
  // The plant's newest estimate of the controller's clock minus its own (PlantReport.clock_*).
  struct {
    bool valid = false;
    double offset_ns = 0;
    double bound_ns = 0;
    bool drift_valid = false;
    double drift_ppm = 0;
  } clock;
};

MonitorStats::MonitorStats(const MonitorStatsOptions& options) : options_(options) {
  if (!(options.transient_s > 0.0) || !std::isfinite(options.transient_s)) {
    throw std::invalid_argument("MonitorStats: transient_s must be finite and > 0 [s]");
  }
  if (options.every_nth_cycle < 1) {
    throw std::invalid_argument("MonitorStats: every_nth_cycle must be >= 1");
  }
  if (options.max_vehicles < 1) {
    throw std::invalid_argument("MonitorStats: max_vehicles must be >= 1");
  }
}

MonitorStats::~MonitorStats() = default;

MonitorStats::Vehicle& MonitorStats::vehicle(uint32_t id) {
  auto it = vehicles_.find(id);
  if (it == vehicles_.end()) {
    it = vehicles_.emplace(id, std::make_unique<Vehicle>(id, options_)).first;
  }
  return *it->second;
}

const MonitorStats::Vehicle* MonitorStats::findVehicle(uint32_t id) const {
  const auto it = vehicles_.find(id);
  return it == vehicles_.end() ? nullptr : it->second.get();
}

VehicleList MonitorStats::vehicleList() const {
  VehicleList list;
  list.reserve(vehicles_.size());
  for (const auto& [id, v] : vehicles_) list.push_back(&v->figures);
  return list;
}

bool MonitorStats::admit(const pb::Record& record, uint32_t* refused_vehicle) {
  uint32_t id = 0;
  switch (record.body_case()) {
    case pb::Record::kState: id = record.state().vehicle_id(); break;
    case pb::Record::kControl: id = record.control().vehicle_id(); break;
    case pb::Record::kStatus: id = record.status().vehicle_id(); break;
    case pb::Record::kPlantReport: id = record.plant_report().vehicle_id(); break;
    case pb::Record::kEvent:
      if (record.event().kind() != kEventDeadlineMissedState &&
          record.event().kind() != kEventDeadlineMissedControl) {
        return true;  // derived: creates no vehicle
      }
      id = record.event().vehicle_id();
      break;
    default: return true;
  }
  if (vehicles_.count(id) != 0) return true;
  const auto& own = options_.own_vehicle_id;
  if (own.has_value() && id == *own) return true;
  const std::size_t reserved = own.has_value() && vehicles_.count(*own) == 0 ? 1 : 0;
  if (vehicles_.size() + reserved < options_.max_vehicles) return true;

  ++refused_samples_;
  if (refused_vehicle != nullptr) *refused_vehicle = id;
  if (refused_ids_.size() < kMaxRefusedIdsTracked && refused_ids_.insert(id).second) {
    pb::Record rec;
    rec.set_monitor_time_ns(record.monitor_time_ns());
    auto* ev = rec.mutable_event();
    ev->set_vehicle_id(id);
    ev->set_kind("vehicle_refused");
    ev->set_count(1);
    ev->set_detail("monitor.max_vehicles = " + std::to_string(options_.max_vehicles) +
                   " vehicles tracked: the samples of this vehicle are dropped");
    derived_.push_back(std::move(rec));
  }
  return false;
}

bool MonitorStats::add(const pb::Record& record, uint32_t* refused_vehicle) {
  if (!admit(record, refused_vehicle)) return false;
  const auto body = static_cast<std::size_t>(record.body_case());
  // Derived events are not counted: the live monitor does not feed them back, a replay does.
  if (body < records_by_body_.size() && record.body_case() != pb::Record::kEvent) {
    ++records_by_body_[body];
  }
  if (record.monitor_time_ns() != 0) last_monitor_time_ns_ = record.monitor_time_ns();
  Vehicle* touched = nullptr;
  switch (record.body_case()) {
    case pb::Record::kRunInfo: {
      const auto& ri = record.run_info();
      if (!run_.present) {
        run_.present = true;
        run_.format_version = ri.format_version();
        run_.start_time_ns = ri.start_time_ns();
        run_.hostname = ri.hostname();
        run_.domain_id = ri.domain_id();
        run_.window_s = ri.window_s();
      }
      break;
    }
    case pb::Record::kState: touched = onState(record.state(), record.monitor_time_ns()); break;
    case pb::Record::kControl: touched = onControl(record.control()); break;
    case pb::Record::kStatus: touched = onStatus(record.status(), record.monitor_time_ns()); break;
    case pb::Record::kPlantReport: touched = onPlantReport(record.plant_report()); break;
    case pb::Record::kEvent: touched = onEvent(record.event()); break;
    // Derived by an aggregator: recomputed here, never counted twice.
    case pb::Record::kSwap:
    case pb::Record::kTransient:
    case pb::Record::BODY_NOT_SET: break;
  }
  if (touched != nullptr) touched->figures.attribute(touched->active_controller);
  return true;
}

MonitorStats::Vehicle* MonitorStats::onState(const pb::StateRecord& s, int64_t monitor_time_ns) {
  Vehicle& v = vehicle(s.vehicle_id());
  if (s.source_time_ns() != 0 && s.reception_time_ns() != 0) {
    v.figures.record(v.active_controller, Figure::kStateOneWayMonitor,
                     s.reception_time_ns() - s.source_time_ns());
  }
  const bool final_state = (s.flags() & contract::kStateFinal) != 0;
  if (v.sequence.onState(s.seq(), final_state, v.figures.counters, s.writer_guid())) {
    v.ring.clear();  // the old run's states must not seed a transient of the new one
    if (v.transient.open()) closeTransient(v, false, monitor_time_ns);
  }
  StateSample& sample = v.ring.push();
  fillSample(s, sample);
  if (v.transient.open()) feedTransient(v, sample, monitor_time_ns);
  return &v;
}

MonitorStats::Vehicle* MonitorStats::onControl(const pb::ControlRecord& c) {
  Vehicle& v = vehicle(c.vehicle_id());
  const int ctl = static_cast<int>(lawIndex(static_cast<int>(c.controller())));
  v.active_controller = ctl;
  v.controller_from_control = true;
  v.figures.record(ctl, Figure::kSolveTime, c.solve_time_ns());
  if (c.state_source_time_ns() != 0 && c.state_reception_time_ns() != 0) {
    v.figures.record(ctl, Figure::kStateOneWayController,
                     c.state_reception_time_ns() - c.state_source_time_ns());
  }
  if (c.source_time_ns() != 0 && c.reception_time_ns() != 0) {
    v.figures.record(ctl, Figure::kControlOneWayMonitor,
                     c.reception_time_ns() - c.source_time_ns());
  }
  v.sequence.onControl(c.state_seq(), v.figures.counters, c.writer_guid());
  return &v;
}

MonitorStats::Vehicle* MonitorStats::onStatus(const pb::StatusRecord& s, int64_t monitor_time_ns) {
  Vehicle& v = vehicle(s.vehicle_id());
  if (!s.instance_name().empty()) {
    if (v.status_source.empty()) v.status_source = s.instance_name();
    if (s.instance_name() != v.status_source) return &v;  // not in command: no swap of the flight
  }
  const int idx = controllerIndex(s.active_controller());
  if (!v.controller_from_control && idx >= 0) v.active_controller = idx;

  std::string from;
  if (!v.status.update(s, v.figures.counters, from)) return &v;

  ++v.figures.counters.swap_events;
  if (idx >= 0) {  // to the law swapped to, whatever the active one is at this moment
    ++v.figures.by_law[static_cast<std::size_t>(idx)].swap_events;
    ++v.figures.attributed.swap_events;
  }
  if (v.transient.open()) closeTransient(v, false, monitor_time_ns);  // cut short by this swap

  SwapSummary sw;
  sw.vehicle_id = v.figures.id;
  sw.from_controller = std::move(from);
  sw.to_controller = s.active_controller();
  sw.since_seq = s.active_since_seq();
  sw.law_generation = s.law_generation();
  const bool applied =
      s.last_request_result() == static_cast<uint32_t>(contract::RequestResult::kApplied);
  sw.request_id = applied ? s.last_request_id() : 0;
  sw.monitor_time_ns = monitor_time_ns;
  swaps_.push_back(std::move(sw));
  derived_.push_back(swapRecord(swaps_.back(), monitor_time_ns));

  v.transient.start(swaps_.size() - 1, s);
  // The states of the new law received before this status.
  for (std::size_t k = 0; k < v.ring.size() && v.transient.open(); ++k) {
    feedTransient(v, v.ring.at(k), monitor_time_ns);
  }
  return &v;
}

void MonitorStats::feedTransient(Vehicle& v, const StateSample& st, int64_t monitor_time_ns) {
  if (v.transient.feed(st, swaps_[v.transient.swapIndex()])) {
    closeTransient(v, true, monitor_time_ns);
  }
}

void MonitorStats::closeTransient(Vehicle& v, bool complete, int64_t monitor_time_ns) {
  SwapSummary& sw = swaps_[v.transient.swapIndex()];
  v.transient.close(sw, complete);
  derived_.push_back(transientRecord(sw, monitor_time_ns));
  if (!complete)
    derived_.push_back(partialTransientEvent(sw, options_.transient_s, monitor_time_ns));
}

MonitorStats::Vehicle* MonitorStats::onPlantReport(const pb::PlantReportRecord& r) {
  Vehicle& v = vehicle(r.vehicle_id());
  for (const auto& s : r.samples()) {
    const int ctl = static_cast<int>(s.controller());
    v.figures.record(ctl, Figure::kLoopLatency, s.loop_latency_ns());
    v.figures.record(ctl, Figure::kControlOneWayPlant, s.control_one_way_ns());
    // -1: the plant had no estimate yet (not a measurement, so not counted as a rejected value);
    // absent: a log written before the fields existed.
    if (s.has_one_way_to_controller_ns() && s.one_way_to_controller_ns() >= 0) {
      v.figures.record(ctl, Figure::kOneWayToController, s.one_way_to_controller_ns());
    }
    if (s.has_one_way_to_plant_ns() && s.one_way_to_plant_ns() >= 0) {
      v.figures.record(ctl, Figure::kOneWayToPlant, s.one_way_to_plant_ns());
    }
  }
  if (r.clock_offset_valid()) {
    v.clock.valid = true;
    v.clock.offset_ns = r.clock_offset_ns();
    v.clock.bound_ns = r.clock_offset_bound_ns();
    v.clock.drift_valid = r.clock_drift_valid();
    v.clock.drift_ppm = r.clock_drift_ppm();
  }
  v.plant.update(r, v.figures.counters);
  v.plant_takeovers = std::max(v.plant_takeovers, r.takeovers());
  v.takeover_max_gap = std::max(v.takeover_max_gap, r.takeover_max_cycles_without_control());
  v.plant_conflicts = std::max(v.plant_conflicts, r.ownership_conflicts());
  if (!r.in_command().empty() && r.in_command() != v.in_command) {
    if (!v.in_command.empty()) {
      spdlog::warn(
          "takeover on vehicle {}: controller '{}' (strength {}) in command from state {}, "
          "after '{}' ({} takeovers so far, the plant says)",
          v.figures.id, r.in_command(), r.in_command_strength(), r.in_command_since_seq(),
          v.in_command, r.takeovers());
      if (takeovers_.size() < kMaxTakeoversKept) {
        takeovers_.push_back({v.figures.id, v.in_command, r.in_command(),
                              r.in_command_strength(), r.in_command_since_seq(),
                              r.in_command_since_ns()});
      }
    } else {
      spdlog::info("vehicle {}: controller '{}' (strength {}) in command since state {}",
                   v.figures.id, r.in_command(), r.in_command_strength(),
                   r.in_command_since_seq());
    }
    v.in_command = r.in_command();
    v.status_source = v.in_command;
  }
  return &v;
}

MonitorStats::Vehicle* MonitorStats::onEvent(const pb::MonitorEvent& e) {
  const bool state = e.kind() == kEventDeadlineMissedState;
  const bool control = e.kind() == kEventDeadlineMissedControl;
  if (!state && !control) return nullptr;  // derived: recomputed, not counted twice
  ++records_by_body_[static_cast<std::size_t>(pb::Record::kEvent)];
  Vehicle& v = vehicle(e.vehicle_id());
  v.sequence.onDeadlineMissed(state, e.count(), v.figures.counters);
  return &v;
}

void MonitorStats::drainDerived(const std::function<void(const pb::Record&)>& sink) {
  for (const auto& r : derived_) sink(r);
  derived_.clear();
}

void MonitorStats::finish() {
  if (finished_) return;
  finished_ = true;
  for (auto& [id, v] : vehicles_) {
    if (v->transient.open()) closeTransient(*v, false, last_monitor_time_ns_);
  }
}

std::string MonitorStats::windowLine() {
  ++window_index_;
  const std::string line = formatWindowLine(window_index_, vehicleList());
  for (auto& [id, v] : vehicles_) {
    const Counters d = v->figures.counters - v->figures.window_start;
    // The monitor's own abnormal counts of this window, for the run log.
    const std::pair<const char*, uint64_t> kinds[] = {
        {"lost_states", d.lost_states},
        {"lost_controls", d.lost_controls},
        {"stale_controls", d.stale_controls_monitor},
        {"duplicate_states", d.duplicate_states},
        {"duplicate_controls", d.duplicate_controls},
    };
    for (const auto& [kind, count] : kinds) {
      if (count == 0) continue;
      pb::Record rec;
      rec.set_monitor_time_ns(last_monitor_time_ns_);
      auto* ev = rec.mutable_event();
      ev->set_vehicle_id(id);
      ev->set_kind(kind);
      ev->set_count(count);
      ev->set_detail("window " + std::to_string(window_index_));
      derived_.push_back(std::move(rec));
    }
    v->figures.startWindow();
  }
  return line;
}

std::vector<uint32_t> MonitorStats::vehicles() const {
  std::vector<uint32_t> ids;
  for (const auto& [id, v] : vehicles_) ids.push_back(id);
  return ids;
}

Counters MonitorStats::counters(uint32_t vehicle_id) const {
  const Vehicle* v = findVehicle(vehicle_id);
  return v == nullptr ? Counters{} : v->figures.counters;
}

Counters MonitorStats::countersOfLaw(uint32_t vehicle_id, int controller) const {
  const Vehicle* v = findVehicle(vehicle_id);
  return v == nullptr ? Counters{} : v->figures.by_law[lawIndex(controller)];
}

Counters MonitorStats::totalCounters() const {
  Counters sum;
  for (const auto& [id, v] : vehicles_) sum += v->figures.counters;
  return sum;
}

stats::Summary MonitorStats::total(uint32_t vehicle_id, int controller, Figure figure) const {
  const Vehicle* v = findVehicle(vehicle_id);
  if (v == nullptr) return {};
  return stats::summarize(v->figures.total[lawIndex(controller)][static_cast<std::size_t>(figure)]);
}

stats::Summary MonitorStats::window(uint32_t vehicle_id, int controller, Figure figure) const {
  const Vehicle* v = findVehicle(vehicle_id);
  if (v == nullptr) return {};
  return stats::summarize(
      v->figures.window[lawIndex(controller)][static_cast<std::size_t>(figure)]);
}

uint64_t MonitorStats::recordsOf(pb::Record::BodyCase body) const {
  const auto i = static_cast<std::size_t>(body);
  return i < records_by_body_.size() ? records_by_body_[i] : 0;
}

std::string MonitorStats::finalSummary() const {
  const RecordCounts records{recordsOf(pb::Record::kState), recordsOf(pb::Record::kControl),
                             recordsOf(pb::Record::kStatus), recordsOf(pb::Record::kPlantReport),
                             recordsOf(pb::Record::kEvent)};
  const VehicleList list = vehicleList();
  std::string table = formatFinalSummary(
      {run_, records, options_.every_nth_cycle, options_.transient_s, swaps_, list});
  if (refused_samples_ > 0) {
    table += "refused: " + std::to_string(refused_samples_) + " samples of " +
             std::to_string(vehiclesRefused()) +
             (vehiclesRefused() >= kMaxRefusedIdsTracked ? " or more" : "") +
             " further vehicle ids, dropped (monitor.max_vehicles = " +
             std::to_string(options_.max_vehicles) + ")\n";
  }
  for (const auto& [id, v] : vehicles_) {
    if (v->in_command.empty()) continue;
    table += "vehicle " + std::to_string(id) + ": controller in command '" + v->in_command +
             "', " + std::to_string(v->plant_takeovers) + " takeovers (longest " +
             std::to_string(v->takeover_max_gap) + " cycles without a control), " +
             std::to_string(v->plant_conflicts) + " ownership conflicts\n";
  }
  for (const auto& [id, v] : vehicles_) {
    if (!v->clock.valid) continue;
    char drift[32] = "-";
    if (v->clock.drift_valid) std::snprintf(drift, sizeof drift, "%.3f", v->clock.drift_ppm);
    char line[160];
    std::snprintf(line, sizeof line,
                  "vehicle %u: controller clock - plant clock %.3f ms +- %.1f us, drift %s ppm\n",
                  id, v->clock.offset_ns * 1e-6, v->clock.bound_ns * 1e-3, drift);
    table += line;
  }
  for (const TakeoverSummary& t : takeovers_) {
    char when[32];
    std::snprintf(when, sizeof when, "%.3f", static_cast<double>(t.since_ns) * 1e-9);
    table += "takeover: vehicle " + std::to_string(t.vehicle_id) + " '" + t.from + "' -> '" +
             t.to + "' (strength " + std::to_string(t.strength) + ") from state " +
             std::to_string(t.since_seq) + " at t " + when + " s (Unix)\n";
  }
  return table;
}

std::string MonitorStats::keyValues(uint64_t records_written) const {
  services::KeyValueSummary refused;
  refused.count("max_vehicles", options_.max_vehicles)
      .count("vehicles_refused", vehiclesRefused())
      .count("vehicles_refused_samples", refused_samples_);
  uint64_t takeovers = 0, conflicts = 0, gap = 0;
  std::string in_command = "none";
  const Vehicle* first_clock = nullptr;  // the first vehicle with an estimate, as in_command
  for (const auto& [id, v] : vehicles_) {
    if (first_clock == nullptr && v->clock.valid) first_clock = v.get();
    takeovers += v->plant_takeovers;
    conflicts += v->plant_conflicts;
    gap = std::max(gap, v->takeover_max_gap);
    if (!v->in_command.empty() && in_command == "none") in_command = v->in_command;
  }
  refused.count("takeovers", takeovers)
      .count("takeovers_logged", takeovers_.size())
      .count("takeover_max_cycles_without_control", gap)
      .count("ownership_conflicts_plant", conflicts)
      .text("controller_in_command", in_command);
  if (first_clock != nullptr) {
    refused.fixed("clock_offset_us", first_clock->clock.offset_ns * 1e-3, 3)
        .fixed("clock_offset_bound_us", first_clock->clock.bound_ns * 1e-3, 3);
  } else {
    refused.text("clock_offset_us", "-").text("clock_offset_bound_us", "-");
  }
  return formatKeyValues(vehicleList(), run_.present, records_written) + refused.str();
}

}  // namespace quad::monitor
