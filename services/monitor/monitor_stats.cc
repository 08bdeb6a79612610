#include "services/monitor/monitor_stats.h"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <utility>

namespace quad::monitor {
namespace {

constexpr std::array<FigureInfo, kFigureCount> kFigures = {{
    {"loop", "loop latency (plant steady clock)", false},
    {"ctl_ow_plant*", "control one-way @plant", true},
    {"state_ow_ctl*", "state one-way @controller", true},
    {"state_ow_mon*", "state one-way @monitor", true},
    {"ctl_ow_mon*", "control one-way @monitor", true},
    {"solve", "solve time (controller steady clock)", false},
}};

constexpr const char* kSyncedLabel = "[needs synced clocks]";

// States kept per vehicle so that a swap announced after the first states of the new law (the
// status follows the first control of the new law) still measures its transient from since_seq.
// 512 samples = 0.5 s at 1 kHz, far more than the status' delay.
constexpr std::size_t kStateRingSize = 512;

int clampController(int c) {
  return c == 1 ? 1 : 0;
}

std::string us1(int64_t ns) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", static_cast<double>(ns) / 1000.0);
  return buf;
}

std::string isoTime(int64_t unix_ns) {
  if (unix_ns <= 0) return "unknown";
  const time_t secs = static_cast<time_t>(unix_ns / 1000000000LL);
  struct tm tm_utc {};
  gmtime_r(&secs, &tm_utc);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm_utc);
  return buf;
}

pb::Record derivedRecord(int64_t monitor_time_ns) {
  pb::Record r;
  r.set_monitor_time_ns(monitor_time_ns);
  return r;
}

}  // namespace

const FigureInfo& figureInfo(Figure figure) {
  return kFigures.at(static_cast<std::size_t>(figure));
}

const char* controllerName(int controller) {
  return controller == 1 ? "modified" : "classic";
}

int controllerIndex(const std::string& name) {
  if (name == "classic") return 0;
  if (name == "modified") return 1;
  return -1;
}

Counters& Counters::operator+=(const Counters& o) {
  deadline_missed_state += o.deadline_missed_state;
  deadline_missed_control += o.deadline_missed_control;
  deadline_missed_outside_loop += o.deadline_missed_outside_loop;
  plant_deadline_misses += o.plant_deadline_misses;
  controller_deadline_misses += o.controller_deadline_misses;
  plant_dds_deadline_misses += o.plant_dds_deadline_misses;
  controller_dds_deadline_misses += o.controller_dds_deadline_misses;
  lost_states += o.lost_states;
  lost_controls += o.lost_controls;
  stale_controls_monitor += o.stale_controls_monitor;
  plant_controls_late += o.plant_controls_late;
  failsafe_entries += o.failsafe_entries;
  duplicate_states += o.duplicate_states;
  state_repeats_before_loop += o.state_repeats_before_loop;
  duplicate_controls += o.duplicate_controls;
  plant_controls_duplicate += o.plant_controls_duplicate;
  plant_samples_dropped += o.plant_samples_dropped;
  swap_events += o.swap_events;
  return *this;
}

// Saturating: a counter that went down (a process restart the monitor did not detect) gives 0,
// not 2^64.
Counters Counters::operator-(const Counters& o) const {
  const auto sub = [](uint64_t a, uint64_t b) { return a > b ? a - b : uint64_t{0}; };
  Counters d;
  d.deadline_missed_state = sub(deadline_missed_state, o.deadline_missed_state);
  d.deadline_missed_control = sub(deadline_missed_control, o.deadline_missed_control);
  d.deadline_missed_outside_loop =
      sub(deadline_missed_outside_loop, o.deadline_missed_outside_loop);
  d.plant_deadline_misses = sub(plant_deadline_misses, o.plant_deadline_misses);
  d.controller_deadline_misses = sub(controller_deadline_misses, o.controller_deadline_misses);
  d.plant_dds_deadline_misses = sub(plant_dds_deadline_misses, o.plant_dds_deadline_misses);
  d.controller_dds_deadline_misses =
      sub(controller_dds_deadline_misses, o.controller_dds_deadline_misses);
  d.lost_states = sub(lost_states, o.lost_states);
  d.lost_controls = sub(lost_controls, o.lost_controls);
  d.stale_controls_monitor = sub(stale_controls_monitor, o.stale_controls_monitor);
  d.plant_controls_late = sub(plant_controls_late, o.plant_controls_late);
  d.failsafe_entries = sub(failsafe_entries, o.failsafe_entries);
  d.duplicate_states = sub(duplicate_states, o.duplicate_states);
  d.state_repeats_before_loop = sub(state_repeats_before_loop, o.state_repeats_before_loop);
  d.duplicate_controls = sub(duplicate_controls, o.duplicate_controls);
  d.plant_controls_duplicate = sub(plant_controls_duplicate, o.plant_controls_duplicate);
  d.plant_samples_dropped = sub(plant_samples_dropped, o.plant_samples_dropped);
  d.swap_events = sub(swap_events, o.swap_events);
  return d;
}

// ---------------------------------------------------------------------------------------------

namespace {

struct StateLite {
  uint64_t seq = 0;
  double t = 0.0;
  std::array<double, 6> x{};  // x_I = x[6..11]
  std::array<double, 3> u{};  // u_I = u_applied[1..3]
};

// The plant's cumulative PlantReport counters that the monitor reports.
struct PlantCounters {
  uint64_t report_index = 0;
  uint64_t cycles = 0;
  uint64_t deadline_misses = 0;
  uint64_t dds_deadline_misses = 0;
  uint64_t controls_late = 0;
  uint64_t failsafe_entries = 0;
  uint64_t controls_duplicate = 0;
  uint64_t samples_dropped = 0;

  void add(const PlantCounters& o) {
    deadline_misses += o.deadline_misses;
    dds_deadline_misses += o.dds_deadline_misses;
    controls_late += o.controls_late;
    failsafe_entries += o.failsafe_entries;
    controls_duplicate += o.controls_duplicate;
    samples_dropped += o.samples_dropped;
  }
};

using Histograms = std::array<std::array<stats::LatencyHistogram, kFigureCount>, kControllerCount>;

}  // namespace

struct MonitorStats::Vehicle {
  explicit Vehicle(uint32_t vehicle_id) : id(vehicle_id), ring(kStateRingSize) {}

  uint32_t id;
  Histograms total;
  Histograms window;
  Counters counters;
  Counters window_start;  // counters at the start of the window
  std::array<Counters, kControllerCount> by_law{};  // counters split by the active law
  Counters attributed;                              // the counters already split into by_law

  // Sequence tracking.
  bool have_state = false;
  uint64_t last_state_seq = 0;  ///< also the newest: a lower seq starts a new run
  bool have_control = false;
  uint64_t last_control_seq = 0;
  int active_controller = 0;  // law states are attributed to
  bool controller_from_control = false;
  bool loop_started = false;  // a control was seen
  bool ended = false;         // the newest state was the plant's final one

  // Plant counters: those of the running plant and the sum over the previous runs.
  bool have_report = false;
  PlantCounters plant_last;
  PlantCounters plant_base;

  // Status tracking: the newest status, and the newest one with a valid active_since_seq.
  bool have_status = false;
  std::string status_controller;
  uint32_t status_generation = 0;
  uint64_t status_controls_published = 0;
  // The controllers' deadline counts before the running one (process restarts).
  uint64_t controller_base_misses = 0, controller_base_dds_misses = 0;
  bool have_valid = false;
  std::string valid_controller;
  uint32_t valid_generation = 0;
  uint64_t valid_since = 0;

  // Ring of the newest states (reception order).
  std::vector<StateLite> ring;
  std::size_t ring_next = 0;
  std::size_t ring_size = 0;

  // Transient being measured (swaps_[swap_index]).
  bool transient_open = false;
  std::size_t swap_index = 0;
  bool have_sample = false;
  uint64_t last_seq = 0;
  double t0 = 0.0;
  double t_prev = 0.0;
  std::array<double, 6> q{};
  std::array<double, 3> r{};
};

MonitorStats::MonitorStats(const MonitorStatsOptions& options) : options_(options) {
  if (!(options.transient_s > 0.0) || !std::isfinite(options.transient_s)) {
    throw std::invalid_argument("MonitorStats: transient_s must be finite and > 0 [s]");
  }
  if (options.every_nth_cycle < 1) {
    throw std::invalid_argument("MonitorStats: every_nth_cycle must be >= 1");
  }
}

MonitorStats::~MonitorStats() = default;

MonitorStats::Vehicle& MonitorStats::vehicle(uint32_t id) {
  auto it = vehicles_.find(id);
  if (it == vehicles_.end()) it = vehicles_.emplace(id, std::make_unique<Vehicle>(id)).first;
  return *it->second;
}

const MonitorStats::Vehicle* MonitorStats::findVehicle(uint32_t id) const {
  const auto it = vehicles_.find(id);
  return it == vehicles_.end() ? nullptr : it->second.get();
}

void MonitorStats::record(Vehicle& v, int controller, Figure figure, int64_t value_ns) {
  const auto c = static_cast<std::size_t>(clampController(controller));
  const auto f = static_cast<std::size_t>(figure);
  v.total[c][f].record(value_ns);
  v.window[c][f].record(value_ns);
}

void MonitorStats::add(const pb::Record& record) {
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
  if (touched != nullptr) attribute(*touched);
}

void MonitorStats::attribute(Vehicle& v) {
  v.by_law[static_cast<std::size_t>(clampController(v.active_controller))] +=
      v.counters - v.attributed;
  v.attributed = v.counters;
}

MonitorStats::Vehicle* MonitorStats::onState(const pb::StateRecord& s, int64_t monitor_time_ns) {
  Vehicle& v = vehicle(s.vehicle_id());
  if (s.source_time_ns() != 0 && s.reception_time_ns() != 0) {
    record(v, v.active_controller, Figure::kStateOneWayMonitor,
           s.reception_time_ns() - s.source_time_ns());
  }
  const uint64_t seq = s.seq();
  if (v.have_state) {
    if (seq == v.last_state_seq) {
      ++(v.loop_started ? v.counters.duplicate_states : v.counters.state_repeats_before_loop);
    } else if (seq > v.last_state_seq) {
      v.counters.lost_states += missedBetween(v.last_state_seq, seq);
    } else {
      // A best-effort reader drops older samples of one writer: a lower seq is a new plant run.
      v.ring_next = 0;
      v.ring_size = 0;  // the old run's states must not seed a transient of the new one
      v.have_control = false;
      v.loop_started = false;
      if (v.transient_open) closeTransient(v, false, monitor_time_ns);
    }
  }
  v.have_state = true;
  v.last_state_seq = seq;
  v.ended = (s.flags() & 8u) != 0;  // quad::msg::STATE_FLAG_FINAL

  StateLite& lite = v.ring[v.ring_next];
  lite.seq = seq;
  lite.t = s.sim_time_s();
  for (int i = 0; i < 6; ++i) lite.x[i] = s.x_size() == 12 ? s.x(6 + i) : 0.0;
  for (int i = 0; i < 3; ++i) lite.u[i] = s.u_applied_size() == 4 ? s.u_applied(1 + i) : 0.0;
  v.ring_next = (v.ring_next + 1) % v.ring.size();
  v.ring_size = std::min(v.ring_size + 1, v.ring.size());

  if (v.transient_open) {
    feedTransient(v, seq, lite.t, lite.x.data(), lite.u.data(), monitor_time_ns);
  }
  return &v;
}

MonitorStats::Vehicle* MonitorStats::onControl(const pb::ControlRecord& c) {
  Vehicle& v = vehicle(c.vehicle_id());
  const int ctl = clampController(static_cast<int>(c.controller()));
  v.active_controller = ctl;
  v.controller_from_control = true;
  v.loop_started = true;
  record(v, ctl, Figure::kSolveTime, c.solve_time_ns());
  if (c.state_source_time_ns() != 0 && c.state_reception_time_ns() != 0) {
    record(v, ctl, Figure::kStateOneWayController,
           c.state_reception_time_ns() - c.state_source_time_ns());
  }
  if (c.source_time_ns() != 0 && c.reception_time_ns() != 0) {
    record(v, ctl, Figure::kControlOneWayMonitor, c.reception_time_ns() - c.source_time_ns());
  }
  const uint64_t seq = c.state_seq();
  if (v.have_control) {
    if (seq == v.last_control_seq) {
      ++v.counters.duplicate_controls;
    } else if (seq > v.last_control_seq) {
      v.counters.lost_controls += missedBetween(v.last_control_seq, seq);
    }
    // seq < last: a new controller or plant run; resynchronize silently.
  }
  v.have_control = true;
  v.last_control_seq = seq;
  if (v.have_state && seq < v.last_state_seq) ++v.counters.stale_controls_monitor;
  return &v;
}

MonitorStats::Vehicle* MonitorStats::onStatus(const pb::StatusRecord& s, int64_t monitor_time_ns) {
  Vehicle& v = vehicle(s.vehicle_id());
  const int idx = controllerIndex(s.active_controller());
  if (!v.controller_from_control && idx >= 0) v.active_controller = idx;

  // Fewer controls than before: a new controller process, whose first status is a baseline.
  const bool restart = v.have_status && s.controls_published() < v.status_controls_published;
  if (restart) {
    v.have_valid = false;
    v.controller_base_misses = v.counters.controller_deadline_misses;
    v.controller_base_dds_misses = v.counters.controller_dds_deadline_misses;
  }
  v.counters.controller_deadline_misses = v.controller_base_misses + s.deadline_misses();
  v.counters.controller_dds_deadline_misses =
      v.controller_base_dds_misses + s.dds_deadline_misses();

  bool swap = false;
  std::string from;
  if (s.active_since_valid()) {
    if (v.have_valid) {
      swap = s.active_controller() != v.valid_controller ||
             s.law_generation() != v.valid_generation || s.active_since_seq() != v.valid_since;
      from = v.valid_controller;
    } else if (v.have_status && !restart) {
      swap =
          s.active_controller() != v.status_controller || s.law_generation() != v.status_generation;
      from = v.status_controller;
    }
    v.have_valid = true;
    v.valid_controller = s.active_controller();
    v.valid_generation = s.law_generation();
    v.valid_since = s.active_since_seq();
  }
  v.have_status = true;
  v.status_controller = s.active_controller();
  v.status_generation = s.law_generation();
  v.status_controls_published = s.controls_published();
  if (!swap) return &v;

  ++v.counters.swap_events;
  if (idx >= 0) {  // to the law swapped to, whatever the active one is at this moment
    ++v.by_law[static_cast<std::size_t>(idx)].swap_events;
    ++v.attributed.swap_events;
  }
  if (v.transient_open) closeTransient(v, false, monitor_time_ns);  // cut short by this swap

  SwapSummary sw;
  sw.vehicle_id = v.id;
  sw.from_controller = from;
  sw.to_controller = s.active_controller();
  sw.since_seq = s.active_since_seq();
  sw.law_generation = s.law_generation();
  sw.request_id = s.last_request_result() == 2 ? s.last_request_id() : 0;  // REQUEST_APPLIED
  sw.monitor_time_ns = monitor_time_ns;
  swaps_.push_back(sw);

  pb::Record rec = derivedRecord(monitor_time_ns);
  auto* ev = rec.mutable_swap();
  ev->set_vehicle_id(sw.vehicle_id);
  ev->set_from_controller(sw.from_controller);
  ev->set_to_controller(sw.to_controller);
  ev->set_since_seq(sw.since_seq);
  ev->set_law_generation(sw.law_generation);
  ev->set_request_id(sw.request_id);
  derived_.push_back(std::move(rec));

  v.transient_open = true;
  v.swap_index = swaps_.size() - 1;
  v.have_sample = false;
  for (int i = 0; i < 6; ++i) v.q[i] = s.q_diag_size() == 6 ? s.q_diag(i) : 1.0;
  for (int i = 0; i < 3; ++i) v.r[i] = s.r_diag_size() == 3 ? s.r_diag(i) : 1.0;
  // The states of the new law received before this status.
  const std::size_t n = v.ring.size();
  const std::size_t oldest = (v.ring_next + n - v.ring_size) % n;
  for (std::size_t k = 0; k < v.ring_size && v.transient_open; ++k) {
    const StateLite& st = v.ring[(oldest + k) % n];
    feedTransient(v, st.seq, st.t, st.x.data(), st.u.data(), monitor_time_ns);
  }
  return &v;
}

void MonitorStats::feedTransient(Vehicle& v, uint64_t seq, double t, const double* x_i,
                                 const double* u_i, int64_t monitor_time_ns) {
  SwapSummary& sw = swaps_[v.swap_index];
  if (seq < sw.since_seq) return;
  if (v.have_sample && seq <= v.last_seq) return;
  if (!v.have_sample) {
    v.t0 = t;
    v.t_prev = t;
  }
  const double end = v.t0 + options_.transient_s;
  const double eps = 1e-9 * std::max(1.0, std::abs(end));
  if (v.have_sample && t > end + eps) {  // a sparse sample beyond the window: it is over
    closeTransient(v, true, monitor_time_ns);
    return;
  }
  double stage = 0.0;
  double peak_angle = 0.0;
  double peak_inf = 0.0;
  for (int i = 0; i < 6; ++i) {
    stage += v.q[i] * x_i[i] * x_i[i];
    peak_inf = std::max(peak_inf, std::abs(x_i[i]));
    if (i % 2 == 0) peak_angle = std::max(peak_angle, std::abs(x_i[i]));
  }
  for (int i = 0; i < 3; ++i) stage += v.r[i] * u_i[i] * u_i[i];
  if (v.have_sample) sw.cost += stage * (t - v.t_prev);
  sw.peak_attitude_deviation_rad = std::max(sw.peak_attitude_deviation_rad, peak_angle);
  sw.peak_state_inf = std::max(sw.peak_state_inf, peak_inf);
  ++sw.samples;
  sw.duration_s = t - v.t0;
  v.t_prev = t;
  v.last_seq = seq;
  v.have_sample = true;
  if (t >= end - eps) closeTransient(v, true, monitor_time_ns);
}

void MonitorStats::closeTransient(Vehicle& v, bool complete, int64_t monitor_time_ns) {
  SwapSummary& sw = swaps_[v.swap_index];
  v.transient_open = false;
  sw.complete = complete;
  sw.transient_done = true;

  pb::Record rec = derivedRecord(monitor_time_ns);
  auto* tr = rec.mutable_transient();
  tr->set_vehicle_id(sw.vehicle_id);
  tr->set_controller(sw.to_controller);
  tr->set_since_seq(sw.since_seq);
  tr->set_duration_s(sw.duration_s);
  tr->set_cost(sw.cost);
  tr->set_peak_attitude_deviation_rad(sw.peak_attitude_deviation_rad);
  tr->set_samples(sw.samples);
  derived_.push_back(std::move(rec));
  if (complete) return;
  // TransientRecord has no "partial" field: an event right after it says so.
  pb::Record ev_rec = derivedRecord(monitor_time_ns);
  auto* ev = ev_rec.mutable_event();
  ev->set_vehicle_id(sw.vehicle_id);
  ev->set_kind("transient_partial");
  ev->set_count(1);
  char buf[160];
  std::snprintf(buf, sizeof buf,
                "transient of %s from seq %llu covers %.6g s of %.6g s (%llu samples)",
                sw.to_controller.c_str(), static_cast<unsigned long long>(sw.since_seq),
                sw.duration_s, options_.transient_s, static_cast<unsigned long long>(sw.samples));
  ev->set_detail(buf);
  derived_.push_back(std::move(ev_rec));
}

MonitorStats::Vehicle* MonitorStats::onPlantReport(const pb::PlantReportRecord& r) {
  Vehicle& v = vehicle(r.vehicle_id());
  for (const auto& s : r.samples()) {
    const int ctl = clampController(static_cast<int>(s.controller()));
    record(v, ctl, Figure::kLoopLatency, s.loop_latency_ns());
    record(v, ctl, Figure::kControlOneWayPlant, s.control_one_way_ns());
  }
  PlantCounters now;
  now.report_index = r.report_index();
  now.cycles = r.cycles();
  now.deadline_misses = r.deadline_misses();
  now.dds_deadline_misses = r.dds_deadline_misses();
  now.controls_late = r.controls_late();
  now.failsafe_entries = r.failsafe_entries();
  now.controls_duplicate = r.controls_duplicate();
  now.samples_dropped = r.samples_dropped();
  // Counters that go down belong to a new plant run: keep the previous run's totals.
  if (v.have_report &&
      (now.report_index < v.plant_last.report_index || now.cycles < v.plant_last.cycles)) {
    v.plant_base.add(v.plant_last);
  }
  v.have_report = true;
  v.plant_last = now;
  PlantCounters sum = v.plant_base;
  sum.add(now);
  v.counters.plant_deadline_misses = sum.deadline_misses;
  v.counters.plant_dds_deadline_misses = sum.dds_deadline_misses;
  v.counters.plant_controls_late = sum.controls_late;
  v.counters.failsafe_entries = sum.failsafe_entries;
  v.counters.plant_controls_duplicate = sum.controls_duplicate;
  v.counters.plant_samples_dropped = sum.samples_dropped;
  return &v;
}

MonitorStats::Vehicle* MonitorStats::onEvent(const pb::MonitorEvent& e) {
  const bool state = e.kind() == kEventDeadlineMissedState;
  const bool control = e.kind() == kEventDeadlineMissedControl;
  if (!state && !control) return nullptr;  // derived: recomputed, not counted twice
  ++records_by_body_[static_cast<std::size_t>(pb::Record::kEvent)];
  Vehicle& v = vehicle(e.vehicle_id());
  if (!v.loop_started || v.ended) {
    v.counters.deadline_missed_outside_loop += e.count();
  } else if (state) {
    v.counters.deadline_missed_state += e.count();
  } else {
    v.counters.deadline_missed_control += e.count();
  }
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
    if (v->transient_open) closeTransient(*v, false, last_monitor_time_ns_);
  }
}

// ---------------------------------------------------------------------------------------------
// Reports

std::string MonitorStats::windowLine() {
  ++window_index_;
  std::string line = "window " + std::to_string(window_index_) + ":";
  if (vehicles_.empty()) line += " no samples;";
  bool any_synced = false;
  for (auto& [id, vp] : vehicles_) {
    Vehicle& v = *vp;
    for (int c = 0; c < kControllerCount; ++c) {
      const auto& hists = v.window[static_cast<std::size_t>(c)];
      bool any = false;
      for (const auto& h : hists) any = any || h.count() > 0;
      if (!any) continue;
      line += " v" + std::to_string(id) + " " + controllerName(c) + " [n/p50/p90/p99/max us]";
      for (int f = 0; f < kFigureCount; ++f) {
        const auto& h = hists[static_cast<std::size_t>(f)];
        if (h.count() == 0) continue;
        any_synced = any_synced || kFigures[static_cast<std::size_t>(f)].needs_synced_clocks;
        line += std::string(" ") + kFigures[static_cast<std::size_t>(f)].short_name + " " +
                std::to_string(h.count()) + "/" + us1(h.percentile(50)) + "/" +
                us1(h.percentile(90)) + "/" + us1(h.percentile(99)) + "/" + us1(h.max());
      }
      line += ";";
    }
    const Counters d = v.counters - v.window_start;
    const Counters& t = v.counters;
    auto pair = [](uint64_t a, uint64_t b) { return std::to_string(a) + "/" + std::to_string(b); };
    line += " v" + std::to_string(id) + " counters window/total: deadline_misses " +
            pair(d.deadlineMisses(), t.deadlineMisses()) + " lost " +
            pair(d.lostSamples(), t.lostSamples()) + " stale " +
            pair(d.staleControls(), t.staleControls()) + " failsafe " +
            pair(d.failsafe_entries, t.failsafe_entries) + " dup " +
            pair(d.duplicates(), t.duplicates()) + " swaps " + pair(d.swap_events, t.swap_events) +
            ";";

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
      pb::Record rec = derivedRecord(last_monitor_time_ns_);
      auto* ev = rec.mutable_event();
      ev->set_vehicle_id(id);
      ev->set_kind(kind);
      ev->set_count(count);
      ev->set_detail("window " + std::to_string(window_index_));
      derived_.push_back(std::move(rec));
    }
    v.window_start = v.counters;
    for (auto& per_controller : v.window) {
      for (auto& h : per_controller) h.reset();
    }
  }
  if (any_synced) line += " (* one-way: needs synced clocks)";
  return line;
}

std::vector<uint32_t> MonitorStats::vehicles() const {
  std::vector<uint32_t> ids;
  for (const auto& [id, v] : vehicles_) ids.push_back(id);
  return ids;
}

Counters MonitorStats::counters(uint32_t vehicle_id) const {
  const Vehicle* v = findVehicle(vehicle_id);
  return v == nullptr ? Counters{} : v->counters;
}

Counters MonitorStats::countersOfLaw(uint32_t vehicle_id, int controller) const {
  const Vehicle* v = findVehicle(vehicle_id);
  return v == nullptr ? Counters{}
                      : v->by_law[static_cast<std::size_t>(clampController(controller))];
}

Counters MonitorStats::totalCounters() const {
  Counters sum;
  for (const auto& [id, v] : vehicles_) sum += v->counters;
  return sum;
}

stats::Summary MonitorStats::total(uint32_t vehicle_id, int controller, Figure figure) const {
  const Vehicle* v = findVehicle(vehicle_id);
  if (v == nullptr) return {};
  return stats::summarize(v->total[static_cast<std::size_t>(clampController(controller))]
                                  [static_cast<std::size_t>(figure)]);
}

stats::Summary MonitorStats::window(uint32_t vehicle_id, int controller, Figure figure) const {
  const Vehicle* v = findVehicle(vehicle_id);
  if (v == nullptr) return {};
  return stats::summarize(v->window[static_cast<std::size_t>(clampController(controller))]
                                   [static_cast<std::size_t>(figure)]);
}

uint64_t MonitorStats::recordsOf(pb::Record::BodyCase body) const {
  const auto i = static_cast<std::size_t>(body);
  return i < records_by_body_.size() ? records_by_body_[i] : 0;
}

// Layout (no '=' anywhere, so that key=value parsers of stdout skip it):
//   header: RunInfo, record counts, the clock note
//   "Latency [us]" table: one row per vehicle x controller (with samples) x figure
//   "Counters" block per vehicle, with the parts of each counter
//   "Swap events" with their transients
std::string MonitorStats::finalSummary() const {
  std::string out = "quad monitor summary\n";
  char buf[512];
  if (run_.present) {
    std::snprintf(buf, sizeof buf,
                  "RunInfo: format %u, domain %u, host %s, started %s, window %.6g s\n",
                  run_.format_version, run_.domain_id, run_.hostname.c_str(),
                  isoTime(run_.start_time_ns).c_str(), run_.window_s);
    out += buf;
  } else {
    out += "RunInfo: missing (the records did not start with a RunInfo)\n";
  }
  std::snprintf(
      buf, sizeof buf,
      "records: state %llu, control %llu, status %llu, plant_report %llu, "
      "deadline events %llu (derived swap, transient and window records are recomputed)\n",
      static_cast<unsigned long long>(recordsOf(pb::Record::kState)),
      static_cast<unsigned long long>(recordsOf(pb::Record::kControl)),
      static_cast<unsigned long long>(recordsOf(pb::Record::kStatus)),
      static_cast<unsigned long long>(recordsOf(pb::Record::kPlantReport)),
      static_cast<unsigned long long>(recordsOf(pb::Record::kEvent)));
  out += buf;
  out += std::string("Clocks: rows marked ") + kSyncedLabel +
         " subtract two hosts' system clocks (sender's DDS\n"
         "  source timestamp, receiver's reception time): valid only with synchronized clocks\n"
         "  (one host, PTP or chrony). The other rows use one steady clock, valid across "
         "machines.\n";
  std::snprintf(buf, sizeof buf, "\n%-74s %10s %10s %10s %10s %10s %10s %9s\n", "Latency [us]",
                "count", "p50", "p90", "p99", "p99.9", "max", "negative");
  out += buf;
  bool any_row = false;
  for (const auto& [id, v] : vehicles_) {
    for (int c = 0; c < kControllerCount; ++c) {
      const auto& hists = v->total[static_cast<std::size_t>(c)];
      bool any = false;
      for (const auto& h : hists) any = any || h.count() > 0 || h.rejectedCount() > 0;
      if (!any) continue;
      for (int f = 0; f < kFigureCount; ++f) {
        const FigureInfo& info = kFigures[static_cast<std::size_t>(f)];
        const stats::Summary s = stats::summarize(hists[static_cast<std::size_t>(f)]);
        const std::string label = std::string(info.title) +
                                  (info.needs_synced_clocks ? std::string(" ") + kSyncedLabel : "");
        std::snprintf(
            buf, sizeof buf, "vehicle %-4u %-9s %-51s %10llu %10s %10s %10s %10s %10s %9llu\n", id,
            controllerName(c), label.c_str(), static_cast<unsigned long long>(s.count),
            us1(s.p50).c_str(), us1(s.p90).c_str(), us1(s.p99).c_str(), us1(s.p999).c_str(),
            us1(s.max).c_str(), static_cast<unsigned long long>(s.rejected_count));
        out += buf;
        any_row = true;
      }
    }
  }
  if (!any_row) out += "  no samples\n";

  out += "\nCounters\n";
  if (vehicles_.empty()) out += "  no vehicle seen\n";
  for (const auto& [id, v] : vehicles_) {
    const Counters& k = v->counters;
    auto u = [](uint64_t x) { return static_cast<unsigned long long>(x); };
    std::snprintf(buf, sizeof buf,
                  "vehicle %u\n"
                  "  deadline_misses   %llu (plant state writer %llu, controller control writer "
                  "%llu, monitor state reader %llu, monitor control reader %llu; %llu at the "
                  "monitor while the loop was not running, not counted; Fast DDS's own count of "
                  "the writers %llu / %llu, not counted: it rounds to whole ms)\n",
                  id, u(k.deadlineMisses()), u(k.plant_deadline_misses),
                  u(k.controller_deadline_misses), u(k.deadline_missed_state),
                  u(k.deadline_missed_control), u(k.deadline_missed_outside_loop),
                  u(k.plant_dds_deadline_misses), u(k.controller_dds_deadline_misses));
    out += buf;
    std::snprintf(buf, sizeof buf,
                  "  lost_samples      %llu (states %llu, controls %llu, of every %llu-th cycle)\n",
                  u(k.lostSamples()), u(k.lost_states), u(k.lost_controls),
                  u(options_.every_nth_cycle));
    out += buf;
    std::snprintf(buf, sizeof buf,
                  "  stale_controls    %llu (older than the newest state at the monitor %llu, "
                  "plant controls_late %llu)\n",
                  u(k.staleControls()), u(k.stale_controls_monitor), u(k.plant_controls_late));
    out += buf;
    std::snprintf(buf, sizeof buf, "  failsafe_entries  %llu (plant)\n", u(k.failsafe_entries));
    out += buf;
    std::snprintf(buf, sizeof buf,
                  "  duplicates        %llu (states %llu, controls %llu, plant "
                  "controls_duplicate %llu; %llu repeats of the initial state before the first "
                  "control, not counted)\n",
                  u(k.duplicates()), u(k.duplicate_states), u(k.duplicate_controls),
                  u(k.plant_controls_duplicate), u(k.state_repeats_before_loop));
    out += buf;
    std::snprintf(buf, sizeof buf,
                  "  loop_samples_dropped %llu (plant: loop-latency samples that did not fit a "
                  "report; not in the latency figures)\n",
                  u(k.plant_samples_dropped));
    out += buf;
    std::snprintf(buf, sizeof buf, "  swap_events       %llu\n", u(k.swap_events));
    out += buf;
    for (int c = 0; c < kControllerCount; ++c) {
      const Counters& l = v->by_law[static_cast<std::size_t>(c)];
      std::snprintf(buf, sizeof buf,
                    "  while %-8s   deadline_misses %llu, lost_samples %llu, stale_controls "
                    "%llu, failsafe_entries %llu, duplicates %llu, swaps to it %llu\n",
                    controllerName(c), u(l.deadlineMisses()), u(l.lostSamples()),
                    u(l.staleControls()), u(l.failsafe_entries), u(l.duplicates()),
                    u(l.swap_events));
      out += buf;
    }
  }

  std::snprintf(buf, sizeof buf,
                "\nSwap events (transient over %.6g s of simulated time; cost sum of (x_I' Q "
                "x_I + u_I' R u_I) dt)\n",
                options_.transient_s);
  out += buf;
  if (swaps_.empty()) out += "  none\n";
  for (std::size_t i = 0; i < swaps_.size(); ++i) {
    const SwapSummary& s = swaps_[i];
    std::snprintf(buf, sizeof buf,
                  "  %zu. vehicle %u: %s -> %s, generation %u, from seq %llu, request %llu\n",
                  i + 1, s.vehicle_id, s.from_controller.c_str(), s.to_controller.c_str(),
                  s.law_generation, static_cast<unsigned long long>(s.since_seq),
                  static_cast<unsigned long long>(s.request_id));
    out += buf;
    const char* state = !s.transient_done ? "open" : (s.complete ? "complete" : "partial");
    std::snprintf(buf, sizeof buf,
                  "     transient %s: %.6g s, %llu samples, cost %.6g, peak |angle| %.6g rad, "
                  "peak |x_I|inf %.6g\n",
                  state, s.duration_s, static_cast<unsigned long long>(s.samples), s.cost,
                  s.peak_attitude_deviation_rad, s.peak_state_inf);
    out += buf;
  }
  return out;
}

std::string MonitorStats::keyValues(uint64_t records_written) const {
  std::string out;
  auto kv = [&out](const std::string& key, const std::string& value) {
    out += key + "=" + value + "\n";
  };
  for (int c = 0; c < kControllerCount; ++c) {
    stats::LatencyHistogram loop;
    stats::LatencyHistogram solve;
    const auto ci = static_cast<std::size_t>(c);
    for (const auto& [id, v] : vehicles_) {
      loop.merge(v->total[ci][static_cast<std::size_t>(Figure::kLoopLatency)]);
      solve.merge(v->total[ci][static_cast<std::size_t>(Figure::kSolveTime)]);
    }
    const std::string name = controllerName(c);
    kv("loop_samples_" + name, std::to_string(loop.count()));
    kv("loop_latency_p50_us_" + name, us1(loop.percentile(50)));
    kv("loop_latency_p99_us_" + name, us1(loop.percentile(99)));
    kv("loop_latency_max_us_" + name, us1(loop.max()));
    kv("solve_samples_" + name, std::to_string(solve.count()));
    kv("solve_time_p50_us_" + name, us1(solve.percentile(50)));
    kv("solve_time_p99_us_" + name, us1(solve.percentile(99)));
  }
  const Counters t = totalCounters();
  kv("deadline_misses", std::to_string(t.deadlineMisses()));
  kv("lost_samples", std::to_string(t.lostSamples()));
  kv("stale_controls", std::to_string(t.staleControls()));
  kv("failsafe_entries", std::to_string(t.failsafe_entries));
  kv("duplicates", std::to_string(t.duplicates()));
  kv("loop_samples_dropped", std::to_string(t.plant_samples_dropped));
  kv("swap_events", std::to_string(t.swap_events));
  for (int c = 0; c < kControllerCount; ++c) {
    Counters l;
    for (const auto& [id, v] : vehicles_) l += v->by_law[static_cast<std::size_t>(c)];
    const std::string name = controllerName(c);
    kv("deadline_misses_" + name, std::to_string(l.deadlineMisses()));
    kv("lost_samples_" + name, std::to_string(l.lostSamples()));
    kv("stale_controls_" + name, std::to_string(l.staleControls()));
  }
  kv("vehicles", std::to_string(vehicles_.size()));
  kv("run_info", run_.present ? "1" : "0");
  kv("records_written", std::to_string(records_written));
  return out;
}

}  // namespace quad::monitor
