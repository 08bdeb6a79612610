// quad_monitor: records every DDS sample of the quadrotor system into a run log and summarizes
// the loop's latencies, counters and controller swaps (services/monitor/monitor_stats.h).

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <memory>
#include <string>

#include "common/runlog/run_log.h"
#include "services/dds/dds_node.h"
#include "services/monitor/monitor_node.h"
#include "services/monitor/monitor_stats.h"
#include "services/monitor/recorder.h"
#include "services/runtime/clock.h"
#include "services/runtime/shutdown.h"
#include "services/runtime/startup.h"
#include "services/runtime/injection_stage.h"
#include "services/runtime/summary.h"

namespace {

namespace pb = quad::runlog::pb;
using Clock = std::chrono::steady_clock;

constexpr const char* kDefaultLogPath = "monitor.qlog";

std::string usage() {
  return R"(usage: quad_monitor [--config FILE] [--log FILE.qlog] [common flags]

Records every sample of the system's topics (state, control, controller status, plant report)
into a run log and summarizes them: loop latency, one-way latencies (marked "needs synced clocks":
they compare two hosts' system clocks), solve time, deadline misses, lost, stale and duplicate
samples, failsafe entries, and every controller swap with its transient. One line per
monitor.window_s on stderr; at SIGINT/SIGTERM the summary table and key=value lines on stdout.
The state and control of every monitor.every_nth_cycle-th cycle only reach the monitor (a
content filter the writers evaluate; Fast DDS 2.9 has no TIME_BASED_FILTER).

  --config FILE     system configuration, protobuf text format (schema
                    common/config/system.proto); default: built-in defaults
  --log FILE        run log to write (common/runlog/runlog.proto; read it with quad_runlog);
                    default ./monitor.qlog, truncated if it exists
)" + quad::services::commonFlagsHelp() +
         R"(
Exit status: 0 on SIGINT/SIGTERM, 2 on bad arguments or config, 1 on a runtime failure (DDS,
log file). Figures, clocks and summary keys: docs/services.md.
)";
}

std::string hostName() {
  char buf[256] = {};
  if (::gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

Clock::duration seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

int run(int argc, char** argv) {
  quad::services::ResourceUsage usage_since_start;
  quad::services::Startup startup("quad_monitor", usage());
  std::string log_path = kDefaultLogPath;
  startup.args().option("--log", &log_path);
  startup.parse(argc, argv);
  const quad::config::SystemConfig config = startup.systemConfig();
  const quad::services::DdsOptions dds =
      quad::services::ddsOptions(startup, quad::services::DdsRole::kMonitor, config);
  const auto& mon = config.monitor;

  quad::runlog::RunLogWriter writer(log_path, mon.flush_period_s);
  quad::monitor::MonitorStatsOptions stats_options;
  stats_options.every_nth_cycle = mon.every_nth_cycle;
  stats_options.transient_s = mon.transient_s;
  stats_options.max_vehicles = mon.max_vehicles;
  stats_options.own_vehicle_id = config.vehicle_id;
  quad::monitor::MonitorStats stats(stats_options);
  quad::monitor::Recorder recorder(&writer, &stats);

  pb::Record info;
  info.set_monitor_time_ns(quad::services::systemNowNs());
  auto* ri = info.mutable_run_info();
  ri->set_format_version(quad::runlog::kFormatVersion);
  ri->set_start_time_ns(info.monitor_time_ns());
  ri->set_hostname(hostName());
  ri->set_domain_id(static_cast<uint32_t>(dds.domain_id));
  ri->set_config_text(startup.configText());  // empty: built-in defaults
  ri->set_window_s(mon.window_s);
  recorder.handle(info);
  writer.flush();  // the RunInfo is on disk before any sample

  quad::monitor::MonitorNodeOptions node_options;
  // In lockstep the pace is the controller's, so a deadline miss would mean nothing.
  const bool realtime = config.plant.mode == quad::config::PlantMode::kRealtime;
  node_options.deadline_s = realtime ? config.loop.deadline_s : 0.0;
  node_options.every_nth_cycle = mon.every_nth_cycle;
  node_options.fallback_vehicle_id = config.vehicle_id;
  quad::monitor::MonitorNode node(dds, node_options,
                                  [&recorder](const pb::Record& r) { recorder.handle(r); });
  spdlog::info(
      "monitoring domain {} into '{}' (window {} s, state and control of every {}-th cycle, "
      "deadline {}, flush every {} s)",
      dds.domain_id, log_path, mon.window_s, mon.every_nth_cycle,
      node_options.deadline_s > 0.0 ? std::to_string(node_options.deadline_s) + " s"
                                    : std::string("none (lockstep)"),
      mon.flush_period_s);

  const auto window = seconds(mon.window_s);
  const auto flush = seconds(mon.flush_period_s);
  auto next_window = Clock::now() + window;
  while (!quad::services::Shutdown::requested()) {
    auto now = Clock::now();
    if (now >= next_window) {
      spdlog::info("{}", recorder.windowLine());
      next_window += window;
      if (next_window < now) next_window = now + window;
    }
    recorder.flushIfDue();
    now = Clock::now();
    // Half the period: a record is then at most 1.5 flush periods old when it reaches the file.
    const auto wake = std::min(next_window, now + flush / 2);
    if (wake > now) quad::services::Shutdown::waitFor(wake - now);
  }

  node.shutdown();  // no callback after this
  const std::string summary = recorder.finish();
  spdlog::info("final summary:\n{}", summary);
  std::cout << summary << std::flush;
  quad::services::KeyValueSummary cpu;
  cpu.count("malformed_samples", node.malformedSamples())
      .count("contract_mismatches", node.contractMismatches())
      .count("participants_without_contract", node.withoutContract())
      .count("unauthorized_participants", node.unauthorizedParticipants())
      .count("participants_left_unauthenticated", node.participantsLeftUnauthenticated())
      .count("participants_rate_limited", node.participantsRateLimited())
      .count("control_writers_seen", node.controlWritersSeen())
      .count("ownership_conflicts", node.ownershipConflicts());
  // The injection the shared config sets up in the plant and the controller: the loop latency
  // figures above include it (measured); these are the configured distributions.
  const std::pair<const char*, const std::optional<quad::impair::ImpairmentConfig>*> links[] = {
      {"state_to_controller", &config.injection.state_to_controller},
      {"control_to_plant", &config.injection.control_to_plant}};
  for (const auto& [direction, link] : links) {
    if (!*link) continue;
    const std::string key = std::string("injection_") + direction;
    cpu.text(key, quad::services::describeInjection(**link))
        .fixed(key + "_delay_p50_ms", quad::impair::delayQuantileMs(**link, 0.5), 3)
        .fixed(key + "_delay_p99_ms", quad::impair::delayQuantileMs(**link, 0.99), 3);
  }
  usage_since_start.addTo(&cpu);
  cpu.print(stdout);
  if (recorder.recordsDropped() > 0) {
    spdlog::error("{} records could not be written to '{}'", recorder.recordsDropped(), log_path);
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return quad::services::runMain("quad_monitor", [&] { return run(argc, argv); });
}
