#include "services/monitor/reports.h"

#include <time.h>

#include <cstdio>
#include <utility>

#include "services/runtime/summary.h"

namespace quad::monitor {
namespace {

constexpr const char* kSyncedLabel = "[needs synced clocks]";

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

unsigned long long u(uint64_t x) {
  return static_cast<unsigned long long>(x);
}

}  // namespace

std::string formatWindowLine(uint64_t window_index, const VehicleList& vehicles) {
  std::string line = "window " + std::to_string(window_index) + ":";
  if (vehicles.empty()) line += " no samples;";
  bool any_synced = false;
  for (const VehicleFigures* vp : vehicles) {
    const VehicleFigures& v = *vp;
    const uint32_t id = v.id;
    for (int c = 0; c < contract::kLawCount; ++c) {
      const auto& hists = v.window[static_cast<std::size_t>(c)];
      bool any = false;
      for (const auto& h : hists) any = any || h.count() > 0;
      if (!any) continue;
      line += " v" + std::to_string(id) + " " + controllerName(c) + " [n/p50/p90/p99/max us]";
      for (int f = 0; f < kFigureCount; ++f) {
        const auto& h = hists[static_cast<std::size_t>(f)];
        if (h.count() == 0) continue;
        const FigureInfo& info = figureInfo(static_cast<Figure>(f));
        any_synced = any_synced || info.needs_synced_clocks;
        line += std::string(" ") + info.short_name + " " + std::to_string(h.count()) + "/" +
                us1(h.percentile(50)) + "/" + us1(h.percentile(90)) + "/" + us1(h.percentile(99)) +
                "/" + us1(h.max());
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
  }
  if (any_synced) line += " (* one-way: needs synced clocks)";
  return line;
}

// Layout (no '=' anywhere, so that key=value parsers of stdout skip it):
//   header: RunInfo, record counts, the clock note
//   "Latency [us]" table: one row per vehicle x controller (with samples) x figure
//   "Counters" block per vehicle, with the parts of each counter
//   "Swap events" with their transients
std::string formatFinalSummary(const FinalSummaryInputs& in) {
  const RunSummary& run = in.run;
  std::string out = "quad monitor summary\n";
  char buf[512];
  if (run.present) {
    std::snprintf(buf, sizeof buf,
                  "RunInfo: format %u, domain %u, host %s, started %s, window %.6g s\n",
                  run.format_version, run.domain_id, run.hostname.c_str(),
                  isoTime(run.start_time_ns).c_str(), run.window_s);
    out += buf;
  } else {
    out += "RunInfo: missing (the records did not start with a RunInfo)\n";
  }
  std::snprintf(
      buf, sizeof buf,
      "records: state %llu, control %llu, status %llu, plant_report %llu, "
      "deadline events %llu (derived swap, transient and window records are recomputed)\n",
      u(in.records.state), u(in.records.control), u(in.records.status), u(in.records.plant_report),
      u(in.records.deadline_events));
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
  for (const VehicleFigures* v : in.vehicles) {
    for (int c = 0; c < contract::kLawCount; ++c) {
      const auto& hists = v->total[static_cast<std::size_t>(c)];
      bool any = false;
      for (const auto& h : hists) any = any || h.count() > 0 || h.rejectedCount() > 0;
      if (!any) continue;
      for (int f = 0; f < kFigureCount; ++f) {
        const FigureInfo& info = figureInfo(static_cast<Figure>(f));
        const stats::Summary s = stats::summarize(hists[static_cast<std::size_t>(f)]);
        const std::string label = std::string(info.title) +
                                  (info.needs_synced_clocks ? std::string(" ") + kSyncedLabel : "");
        std::snprintf(buf, sizeof buf,
                      "vehicle %-4u %-9s %-51s %10llu %10s %10s %10s %10s %10s %9llu\n", v->id,
                      controllerName(c), label.c_str(), u(s.count), us1(s.p50).c_str(),
                      us1(s.p90).c_str(), us1(s.p99).c_str(), us1(s.p999).c_str(),
                      us1(s.max).c_str(), u(s.rejected_count));
        out += buf;
        any_row = true;
      }
    }
  }
  if (!any_row) out += "  no samples\n";

  out += "\nCounters\n";
  if (in.vehicles.empty()) out += "  no vehicle seen\n";
  for (const VehicleFigures* v : in.vehicles) {
    const Counters& k = v->counters;
    std::snprintf(buf, sizeof buf,
                  "vehicle %u\n"
                  "  deadline_misses   %llu (plant state writer %llu, controller control writer "
                  "%llu, monitor state reader %llu, monitor control reader %llu; %llu at the "
                  "monitor while the loop was not running, not counted; Fast DDS's own count of "
                  "the writers %llu / %llu, not counted: it rounds to whole ms)\n",
                  v->id, u(k.deadlineMisses()), u(k.plant_deadline_misses),
                  u(k.controller_deadline_misses), u(k.deadline_missed_state),
                  u(k.deadline_missed_control), u(k.deadline_missed_outside_loop),
                  u(k.plant_dds_deadline_misses), u(k.controller_dds_deadline_misses));
    out += buf;
    std::snprintf(buf, sizeof buf,
                  "  lost_samples      %llu (states %llu, controls %llu, of every %llu-th cycle)\n",
                  u(k.lostSamples()), u(k.lost_states), u(k.lost_controls), u(in.every_nth_cycle));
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
    for (int c = 0; c < contract::kLawCount; ++c) {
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
                in.transient_s);
  out += buf;
  if (in.swaps.empty()) out += "  none\n";
  for (std::size_t i = 0; i < in.swaps.size(); ++i) {
    const SwapSummary& s = in.swaps[i];
    std::snprintf(buf, sizeof buf,
                  "  %zu. vehicle %u: %s -> %s, generation %u, from seq %llu, request %llu\n",
                  i + 1, s.vehicle_id, s.from_controller.c_str(), s.to_controller.c_str(),
                  s.law_generation, u(s.since_seq), u(s.request_id));
    out += buf;
    const char* state = !s.transient_done ? "open" : (s.complete ? "complete" : "partial");
    std::snprintf(buf, sizeof buf,
                  "     transient %s: %.6g s, %llu samples, cost %.6g, peak |angle| %.6g rad, "
                  "peak |x_I|inf %.6g\n",
                  state, s.duration_s, u(s.samples), s.cost, s.peak_attitude_deviation_rad,
                  s.peak_state_inf);
    out += buf;
  }
  return out;
}

std::string formatKeyValues(const VehicleList& vehicles, bool run_info_present,
                            uint64_t records_written) {
  services::KeyValueSummary out;
  for (int c = 0; c < contract::kLawCount; ++c) {
    stats::LatencyHistogram loop;
    stats::LatencyHistogram solve;
    const auto ci = static_cast<std::size_t>(c);
    for (const VehicleFigures* v : vehicles) {
      loop.merge(v->total[ci][static_cast<std::size_t>(Figure::kLoopLatency)]);
      solve.merge(v->total[ci][static_cast<std::size_t>(Figure::kSolveTime)]);
    }
    const std::string name = controllerName(c);
    out.count("loop_samples_" + name, loop.count());
    out.text("loop_latency_p50_us_" + name, us1(loop.percentile(50)));
    out.text("loop_latency_p99_us_" + name, us1(loop.percentile(99)));
    out.text("loop_latency_max_us_" + name, us1(loop.max()));
    out.count("solve_samples_" + name, solve.count());
    out.text("solve_time_p50_us_" + name, us1(solve.percentile(50)));
    out.text("solve_time_p99_us_" + name, us1(solve.percentile(99)));
  }
  // One-way per direction with the clock offset removed by the plant, both laws and every vehicle.
  for (const auto& [figure, key] : {std::pair{Figure::kOneWayToController, "one_way_to_controller"},
                                    std::pair{Figure::kOneWayToPlant, "one_way_to_plant"}}) {
    stats::LatencyHistogram merged;
    for (const VehicleFigures* v : vehicles) {
      for (const auto& per_law : v->total) merged.merge(per_law[static_cast<std::size_t>(figure)]);
    }
    const std::string name = key;
    out.count(name + "_samples", merged.count());
    out.text(name + "_p50_us", us1(merged.percentile(50)));
    out.text(name + "_p99_us", us1(merged.percentile(99)));
  }
  Counters t;
  for (const VehicleFigures* v : vehicles) t += v->counters;
  out.count("deadline_misses", t.deadlineMisses());
  out.count("lost_samples", t.lostSamples());
  out.count("seq_jumps", t.seq_jumps);
  out.count("seq_regressions", t.seq_regressions);
  out.count("gaps_after_anomaly", t.gaps_after_anomaly);
  out.count("writers_heard", t.writers_heard);
  out.count("writers_untracked", t.writers_untracked);
  out.count("stale_controls", t.staleControls());
  out.count("failsafe_entries", t.failsafe_entries);
  out.count("duplicates", t.duplicates());
  out.count("loop_samples_dropped", t.plant_samples_dropped);
  out.count("swap_events", t.swap_events);
  for (int c = 0; c < contract::kLawCount; ++c) {
    Counters l;
    for (const VehicleFigures* v : vehicles) l += v->by_law[static_cast<std::size_t>(c)];
    const std::string name = controllerName(c);
    out.count("deadline_misses_" + name, l.deadlineMisses());
    out.count("lost_samples_" + name, l.lostSamples());
    out.count("stale_controls_" + name, l.staleControls());
  }
  out.count("vehicles", vehicles.size());
  out.text("run_info", run_info_present ? "1" : "0");
  out.count("records_written", records_written);
  return out.str();
}

}  // namespace quad::monitor
