// quad_monitor: records every DDS sample of the quadrotor system into a run log and summarizes
// the loop's latencies, counters and controller swaps (services/monitor/monitor_stats.h).
//
// Each DDS callback builds one run-log Record, appends it to the log and feeds the same Record to
// MonitorStats, under one mutex, so that `quad_runlog summary LOG` replays exactly what the live
// monitor aggregated.

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iostream>
#include <iterator>
#include <mutex>
#include <sstream>
#include <string>

#include "services/runtime/cli.h"
#include "services/runtime/clock.h"
#include "services/dds/dds_node.h"
#include "services/runtime/resource_usage.h"
#include "services/runtime/shutdown.h"
#include "common/config/system_config.h"
#include "services/monitor/monitor_node.h"
#include "services/monitor/monitor_stats.h"
#include "common/runlog/run_log.h"

namespace {

using quad::monitor::MonitorStats;
using quad::runlog::RunLogWriter;
namespace pb = quad::runlog::pb;

const quad::services::ResourceUsage g_usage;  // CPU since start, printed in the summary

constexpr const char* kDefaultLogPath = "monitor.qlog";

const std::string kUsage =
    std::string(R"(usage: quad_monitor [--config FILE] [--log FILE.qlog] [common flags]

Records every sample of the quadrotor system's topics (vehicle state, control command, controller
status, plant report) into a run log and summarizes them: loop latency, one-way latencies, solve
time (p50/p90/p99/p99.9/max per vehicle and controller), deadline misses, lost, stale and
duplicate samples, failsafe entries, and every controller swap with the transient that followed
it. One summary line per monitor.window_s is logged (stderr); the final summary goes to stdout.

  --config FILE     system configuration, protobuf text format (schema
                    common/config/system.proto, example deploy/config/system.pb.txt); default:
                    built-in defaults. Used: vehicle_id, loop (DDS deadline of the state and
                    control readers, times monitor.every_nth_cycle, real-time mode only),
                    plant.mode, monitor.*
  --log FILE        run log to write (length-delimited quad.runlog.pb.Record, see
                    common/runlog/runlog.proto); default ./monitor.qlog. An existing file is
                    truncated. Flushed every monitor.flush_period_ms: a killed monitor loses at
                    most the records of the last 1.5 periods. Read it with `quad_runlog summary|csv`.
)") +
    quad::services::kCommonFlagsHelp +
    R"(
Loop topic rate: the monitor receives the state and the control of every N-th cycle only,
N = monitor.every_nth_cycle (default 10: 100 Hz at loop.rate_hz 1000; 1 = every sample), through
a DDS content filter that the plant's and the controller's writers evaluate, so the loop sends
the monitor one sample in N (Fast DDS 2.9 does not implement TIME_BASED_FILTER). The loop
latency and control one-way latency of every cycle come from the plant's reports; solve times,
state one-way latencies and swap transients come from the sampled cycles. A seq missing among
the multiples of N counts as a lost sample.

Clocks: loop latency (plant steady clock) and solve time (controller steady clock) are valid
across machines. The one-way latencies subtract two hosts' system clocks and are labelled
"needs synced clocks": valid only on one host or with PTP/chrony.

Final stdout: the summary table, then key=value lines: for <c> in classic, modified (over all
vehicles) loop_samples_<c>, loop_latency_p50_us_<c>, loop_latency_p99_us_<c>,
loop_latency_max_us_<c>, solve_samples_<c>, solve_time_p50_us_<c>, solve_time_p99_us_<c>;
then deadline_misses, lost_samples, stale_controls, failsafe_entries, duplicates,
loop_samples_dropped, swap_events, vehicles, run_info, records_written.

Exit status: 0 on SIGINT/SIGTERM, 2 on bad arguments or config, 1 on a runtime failure (DDS,
log file).
)";

/// Serializes the DDS callbacks: log append and aggregation happen in one order.
class Recorder {
 public:
  Recorder(RunLogWriter* writer, MonitorStats* stats) : writer_(writer), stats_(stats) {}

  void handle(const pb::Record& record) {
    std::lock_guard<std::mutex> lock(mutex_);
    writeLocked(record);
    stats_->add(record);
    drainLocked();
  }

  std::string windowLine() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::string line = stats_->windowLine();
    drainLocked();
    return line;
  }

  void flushIfDue() {
    std::lock_guard<std::mutex> lock(mutex_);
    try {
      writer_->flushIfDue();
    } catch (const std::exception& e) {
      reportWriteError(e);
    }
  }

  /// Closes the open transients; returns the summary and the key=value lines.
  std::string finish() {
    std::lock_guard<std::mutex> lock(mutex_);
    stats_->finish();
    drainLocked();
    return stats_->finalSummary() + "\n" + stats_->keyValues(writer_->recordsWritten());
  }

  uint64_t writeErrors() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return write_errors_;
  }

 private:
  void writeLocked(const pb::Record& record) {
    try {
      writer_->write(record);
    } catch (const std::exception& e) {
      reportWriteError(e);
    }
  }
  void drainLocked() {
    stats_->drainDerived([this](const pb::Record& r) { writeLocked(r); });
  }
  void reportWriteError(const std::exception& e) {
    ++write_errors_;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_error_log_ >= std::chrono::seconds(1) || write_errors_ == 1) {
      last_error_log_ = now;
      spdlog::error("run log: {} ({} errors so far)", e.what(), write_errors_);
    }
  }

  mutable std::mutex mutex_;
  RunLogWriter* writer_;
  MonitorStats* stats_;
  uint64_t write_errors_ = 0;
  std::chrono::steady_clock::time_point last_error_log_{};
};

std::string hostName() {
  char buf[256] = {};
  if (::gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

int run(int argc, char** argv) {
  using quad::services::ArgParser;
  std::string config_path, log_path, domain, profiles, log_level;
  ArgParser args("quad_monitor", kUsage);
  args.option("--config", &config_path);
  args.option("--log", &log_path);
  args.option("--domain", &domain);
  args.option("--profiles", &profiles);
  args.option("--log-level", &log_level);
  args.parse(argc, argv);
  try {
    quad::services::setupLogging("quad_monitor", log_level);
  } catch (const std::invalid_argument& e) {
    args.fail(e.what());
  }

  quad::config::SystemConfig config;
  std::string config_text;
  try {
    if (config_path.empty()) {
      config = quad::config::defaultSystemConfig();
    } else {
      std::ifstream f(config_path);
      if (!f) args.fail("--config '" + config_path + "': cannot read the file");
      config_text.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
      config = quad::config::parseSystemConfig(config_text, config_path);
    }
  } catch (const quad::config::ConfigError& e) {
    std::cerr << "quad_monitor: invalid config:\n" << e.what() << "\n";
    return 2;
  }
  quad::services::DdsOptions dds;
  try {
    dds = quad::services::resolveDdsOptions(domain, profiles);
  } catch (const std::invalid_argument& e) {
    args.fail(e.what());
  }
  // stdout carries the key=value summary: Fast DDS's own messages go to stderr with the logs.
  quad::services::routeFastDdsLogsToStderr();
  if (log_path.empty()) log_path = kDefaultLogPath;
  const auto& mon = config.monitor;

  std::unique_ptr<RunLogWriter> writer;
  try {
    writer = std::make_unique<RunLogWriter>(log_path, mon.flush_period_s);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  quad::monitor::MonitorStatsOptions stats_options;
  stats_options.every_nth_cycle = mon.every_nth_cycle;
  stats_options.transient_s = mon.transient_s;
  MonitorStats stats(stats_options);
  Recorder recorder(writer.get(), &stats);

  pb::Record info;
  info.set_monitor_time_ns(quad::services::systemNowNs());
  auto* ri = info.mutable_run_info();
  ri->set_format_version(quad::runlog::kFormatVersion);
  ri->set_start_time_ns(info.monitor_time_ns());
  ri->set_hostname(hostName());
  ri->set_domain_id(static_cast<uint32_t>(dds.domain_id));
  ri->set_config_text(config_text);  // empty: built-in defaults
  ri->set_window_s(mon.window_s);
  recorder.handle(info);
  writer->flush();  // the RunInfo is on disk before any sample

  const bool realtime = config.plant.mode == quad::config::PlantMode::kRealtime;
  quad::monitor::MonitorNodeOptions node_options;
  // In lockstep the pace is the controller's, so a deadline miss would mean nothing.
  node_options.deadline_s = realtime ? config.loop.deadline_s : 0.0;
  node_options.every_nth_cycle = mon.every_nth_cycle;
  node_options.fallback_vehicle_id = config.vehicle_id;
  std::unique_ptr<quad::monitor::MonitorNode> node;
  try {
    node = std::make_unique<quad::monitor::MonitorNode>(
        dds, node_options, [&recorder](const pb::Record& r) { recorder.handle(r); });
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  spdlog::info(
      "monitoring domain {} into '{}' (window {} s, state and control of every {}-th cycle, "
      "deadline {}, flush every {} s)",
      dds.domain_id, log_path, mon.window_s, mon.every_nth_cycle,
      node_options.deadline_s > 0.0 ? std::to_string(node_options.deadline_s) + " s"
                                    : std::string("none (lockstep)"),
      mon.flush_period_s);

  using Clock = std::chrono::steady_clock;
  const auto window =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(mon.window_s));
  const auto flush = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(mon.flush_period_s));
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

  node->shutdown();  // no callback after this
  const std::string summary = recorder.finish();
  spdlog::info("final summary:\n{}", summary);
  std::cout << summary << std::flush;
  g_usage.print(stdout);
  try {
    writer->flush();
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  if (recorder.writeErrors() > 0) {
    spdlog::error("{} records could not be written to '{}'", recorder.writeErrors(), log_path);
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  quad::services::Shutdown::install();
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "quad_monitor: " << e.what() << "\n";
    return 1;
  }
}
