// quad_plant: the 12-state quadrotor of eqs. (68)-(76) as a DDS service. It publishes the state
// every cycle, applies the controls that answer it, and reports its loop measurements.

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "services/runtime/cli.h"
#include "services/runtime/clock.h"
#include "services/dds/dds_node.h"
#include "services/runtime/resource_usage.h"
#include "services/runtime/shutdown.h"
#include "common/config/system_config.h"
#include "services/plant/plant_core.h"
#include "services/plant/plant_node.h"
#include "services/plant/plant_runner.h"
#include "services/plant/trajectory_writer.h"

namespace {

using quad::config::PlantMode;
using quad::config::SystemConfig;

const std::string kUsage =
    std::string(R"(usage: quad_plant [--config FILE] [--mode realtime|lockstep] [--duration S]
                  [--trajectory FILE.csv] [--domain N] [--profiles FILE] [--log-level L]

Simulates the quadrotor of Stepien & Superczynska (2021), eqs. (68)-(76) (12 states, RK4 with the
input held over each step), as a DDS service. Every cycle it publishes VehicleState on
quad/vehicle_state and applies the ControlCommand (quad/control_command) that answers it; every
plant.report_period_ms it publishes a PlantReport (quad/plant_report) with the loop latency of
every answered cycle and its counters. Before the loop starts it waits up to
plant.start_timeout_s for the first control, republishing the initial state every 10 ms.

  --config FILE       system configuration, protobuf text format (schema
                      common/config/system.proto, example deploy/config/system.pb.txt); default:
                      the built-in defaults (1 kHz, 10 s, eq. (82) initial state)
  --mode M            realtime or lockstep; overrides plant.mode
                        realtime: steps on CLOCK_MONOTONIC at loop.rate_hz with the latest
                          on-time control, holding the previous input (zero-order hold) when a
                          cycle's control is missing; DDS deadline = loop.deadline_periods
                        lockstep: publishes state n and waits for the control answering n
                          (republishing the state every plant.lockstep_resend_ms, giving up after
                          plant.lockstep_timeout_s); reproduces the offline sdre_experiment run
                          exactly; plant.lockstep_paced also holds loop.rate_hz
  --duration S        simulated time to fly [s], in [0, 86400], a whole number of steps of
                      1/loop.rate_hz; 0 = until SIGINT/SIGTERM; overrides plant.duration_s
  --trajectory FILE   write the trajectory CSV at the end (streamed while running if unbounded):
                      seq,t,x1..x12,u1..u4,answered_seq,controller,failsafe; one row per state
                      n = 0..N, u = commanded input held over [t_n, t_n+1) [N, N, N, N m],
                      answered_seq = state seq it answered (-1 none/failsafe), controller
                      classic/modified/none, failsafe 0/1
)") +
    quad::services::kCommonFlagsHelp +
    R"(
Controls: a control answering state s while the plant is at state n is on time if s == n (the
first answer; applied over [t_n, t_n+1)), a duplicate if s was answered before, late if s < n
(discarded), rejected if s > n or its u is not finite, u1 < 0 or |u| > 1e6 (discarded, warned
at most once per second). Controls for another vehicle_id are ignored.

Failsafe (real-time mode): after plant.failsafe_after_periods consecutive cycles without an
on-time control the plant applies hover thrust and zero torques, u = [m*g, 0, 0, 0], and logs
"failsafe entered at seq N"; the first on-time control ends it ("failsafe left at seq N").
States flown in the failsafe carry STATE_FLAG_FAILSAFE. The last state carries STATE_FLAG_FINAL.

Output: logs on stderr; at the end a key=value summary on stdout: mode, cycles (steps taken),
controls_on_time, controls_late, controls_missing, controls_duplicate (an answer to a state
already answered: the controller answers every resent state again, so up to states_resent are
expected), controls_rejected, states_resent (states published again while waiting for their
answer: the first state every 10 ms until it is answered, and in lockstep any state after
plant.lockstep_resend_ms without an answer), failsafe_entries, failsafe_exits, failsafe_cycles,
overruns (woke > 1 period late),
deadline_misses (the state writer's DEADLINE of loop.deadline_periods periods: deadlines that
passed without a state published, on the plant's steady clock, one per full deadline; real time
only), deadline_misses_queued and deadline_misses_timer_late (of those, the misses of gaps
in which the loop thread mostly waited on the run queue: CPU contention in this OS; or mostly
woke late beyond that wait: its timer fired late, interrupts held off or the host did not run
the VM; the rest: it ran or was blocked), dds_deadline_misses (the same
as Fast DDS 2.9 counts it: its timer rounds the time left down to whole ms, and a process stalled
as a whole counts once), state_gap_max_ms (longest time between two states
published), loop_latency_p50_us,
loop_latency_p99_us, loop_latency_max_us (state published -> its control received, plant
steady clock), final_attitude_norm (|x7..x12| of the last state), sim_time_s.

Exit status: 0 when the run completes or on SIGINT/SIGTERM (the last state is published, the
CSV and summary written); 2 on bad arguments or config (the message names the flag or field);
1 on a runtime failure: no first control within plant.start_timeout_s, a lockstep state
unanswered for plant.lockstep_timeout_s, a DDS or I/O error.
)";

/// Applies --duration: same rule as plant.duration_s in system.proto.
void applyDuration(const quad::services::ArgParser& args, const std::string& text,
                   SystemConfig* cfg) {
  std::size_t used = 0;
  double d = std::nan("");
  try {
    d = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(d) || d < 0.0 || d > 86400.0) {
    args.fail("--duration '" + text + "': must be a number of seconds in [0, 86400]");
  }
  long steps = 0;
  if (d > 0.0) {
    const double ratio = d * cfg->loop.rate_hz;
    steps = std::lround(ratio);
    if (steps < 1 || std::abs(ratio - static_cast<double>(steps)) > 1e-9 * ratio) {
      std::ostringstream m;
      m << "--duration " << text << " at loop.rate_hz = " << cfg->loop.rate_hz << " Hz is " << ratio
        << " steps: must be a whole number of steps (or 0 = until SIGINT/SIGTERM)";
      args.fail(m.str());
    }
  }
  cfg->plant.duration_s = d;
  cfg->plant.steps = steps;
}

quad::plant::PlantCoreOptions coreOptions(const SystemConfig& cfg) {
  quad::plant::PlantCoreOptions o;
  o.vehicle_id = cfg.vehicle_id;
  o.params = cfg.params;
  o.actuator = cfg.actuator;
  o.dt_s = cfg.loop.dt_s;
  o.failsafe_after_periods = cfg.plant.failsafe_after_periods;
  o.x0 = cfg.plant.x0;
  o.lockstep = cfg.plant.mode == PlantMode::kLockstep;
  o.steps = cfg.plant.steps;
  if (!o.lockstep) o.state_deadline_ns = quad::services::secondsToNs(cfg.loop.deadline_s);
  return o;
}

const quad::services::ResourceUsage g_usage;  // CPU since start, printed in the summary

void printSummary(const SystemConfig& cfg, const quad::plant::PlantCore& core,
                  const quad::plant::Counters& c) {
  const quad::stats::Summary lat = core.latency();
  const auto us = [](int64_t ns) { return static_cast<double>(ns) * 1e-3; };
  std::printf("mode=%s\n", cfg.plant.mode == PlantMode::kLockstep ? "lockstep" : "realtime");
  std::printf("cycles=%llu\n", static_cast<unsigned long long>(c.cycles));
  std::printf("controls_on_time=%llu\n", static_cast<unsigned long long>(c.controls_on_time));
  std::printf("controls_late=%llu\n", static_cast<unsigned long long>(c.controls_late));
  std::printf("controls_missing=%llu\n", static_cast<unsigned long long>(c.controls_missing));
  std::printf("controls_duplicate=%llu\n", static_cast<unsigned long long>(c.controls_duplicate));
  std::printf("controls_rejected=%llu\n", static_cast<unsigned long long>(c.controls_rejected));
  std::printf("states_resent=%llu\n", static_cast<unsigned long long>(c.states_resent));
  std::printf("failsafe_entries=%llu\n", static_cast<unsigned long long>(c.failsafe_entries));
  std::printf("failsafe_exits=%llu\n", static_cast<unsigned long long>(c.failsafe_exits));
  std::printf("failsafe_cycles=%llu\n", static_cast<unsigned long long>(c.failsafe_cycles));
  std::printf("overruns=%llu\n", static_cast<unsigned long long>(c.overruns));
  std::printf("deadline_misses=%llu\n", static_cast<unsigned long long>(c.deadline_misses));
  std::printf("deadline_misses_queued=%llu\n",
              static_cast<unsigned long long>(c.deadline_misses_queued));
  std::printf("deadline_misses_timer_late=%llu\n",
              static_cast<unsigned long long>(c.deadline_misses_timer_late));
  std::printf("dds_deadline_misses=%llu\n", static_cast<unsigned long long>(c.dds_deadline_misses));
  std::printf("state_gap_max_ms=%.3f\n", static_cast<double>(c.state_gap_max_ns) * 1e-6);
  std::printf("loop_latency_p50_us=%.3f\n", us(lat.p50));
  std::printf("loop_latency_p99_us=%.3f\n", us(lat.p99));
  std::printf("loop_latency_max_us=%.3f\n", us(lat.max));
  std::printf("final_attitude_norm=%.17g\n", core.state().x.segment<6>(6).norm());
  std::printf("sim_time_s=%.17g\n", core.state().t);
  g_usage.print(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  quad::services::Shutdown::install();

  std::string config_path, mode, duration, trajectory, domain, profiles, log_level;
  quad::services::ArgParser args("quad_plant", kUsage);
  args.option("--config", &config_path);
  args.option("--mode", &mode);
  args.option("--duration", &duration);
  args.option("--trajectory", &trajectory);
  args.option("--domain", &domain);
  args.option("--profiles", &profiles);
  args.option("--log-level", &log_level);
  args.parse(argc, argv);

  try {
    quad::services::setupLogging("quad_plant", log_level);
  } catch (const std::invalid_argument& e) {
    args.fail(e.what());
  }

  SystemConfig cfg;
  try {
    cfg = config_path.empty() ? quad::config::defaultSystemConfig()
                              : quad::config::loadSystemConfig(config_path);
  } catch (const quad::config::ConfigError& e) {
    std::cerr << "quad_plant: invalid config: " << e.what() << "\n";
    return 2;
  }
  if (!mode.empty()) {
    if (mode == "realtime") {
      cfg.plant.mode = PlantMode::kRealtime;
    } else if (mode == "lockstep") {
      cfg.plant.mode = PlantMode::kLockstep;
    } else {
      args.fail("--mode '" + mode + "': allowed realtime, lockstep");
    }
  }
  if (!duration.empty()) applyDuration(args, duration, &cfg);

  quad::services::DdsOptions dds;
  try {
    dds = quad::services::resolveDdsOptions(domain, profiles);
  } catch (const std::invalid_argument& e) {
    args.fail(e.what());
  }
  // stdout carries the key=value summary: Fast DDS's own messages go to stderr with the logs.
  quad::services::routeFastDdsLogsToStderr();

  const bool lockstep = cfg.plant.mode == PlantMode::kLockstep;
  std::unique_ptr<quad::plant::TrajectoryWriter> csv;
  if (!trajectory.empty()) {
    try {
      const uint64_t rows = cfg.plant.steps > 0 ? static_cast<uint64_t>(cfg.plant.steps) + 1 : 0;
      csv = std::make_unique<quad::plant::TrajectoryWriter>(trajectory, rows);
    } catch (const std::runtime_error& e) {
      args.fail(std::string("--trajectory: ") + e.what());
    }
  }

  std::optional<quad::plant::PlantCore> core;
  try {
    core.emplace(coreOptions(cfg));
  } catch (const std::invalid_argument& e) {
    std::cerr << "quad_plant: invalid config: " << e.what() << "\n";
    return 2;
  }
  core->setTrajectorySink(csv.get());

  int status = 0;
  try {
    quad::plant::PlantNodeOptions node_options;
    node_options.dds = dds;
    node_options.vehicle_id = cfg.vehicle_id;
    node_options.state_deadline_s = cfg.loop.deadline_s;
    node_options.count_deadline_misses = !lockstep;
    quad::plant::PlantNode node(node_options, *core);
    spdlog::info(
        "{} plant, vehicle {}, {} Hz, {} on DDS domain {}; waiting up to {} s for the "
        "first control",
        lockstep ? "lockstep" : "real-time", cfg.vehicle_id, cfg.loop.rate_hz,
        cfg.plant.steps > 0 ? std::to_string(cfg.plant.steps) + " steps"
                            : std::string("until SIGINT/SIGTERM"),
        dds.domain_id, cfg.plant.start_timeout_s);

    const quad::plant::RunResult result = quad::plant::runPlant(cfg, *core, node);
    if (!result.message.empty()) std::cerr << "quad_plant: " << result.message << "\n";
    if (result.outcome == quad::plant::RunOutcome::kStartTimeout ||
        result.outcome == quad::plant::RunOutcome::kLockstepTimeout) {
      status = 1;
    }
    if (result.outcome == quad::plant::RunOutcome::kInterrupted) {
      spdlog::info("stopped by {} at seq {}",
                   quad::services::Shutdown::signalNumber() == SIGTERM ? "SIGTERM" : "SIGINT",
                   core->state().seq);
    }
    if (result.loop_ran) {
      const quad::plant::Counters counters = core->counters();
      if (csv) {
        try {
          csv->close();
          spdlog::info("trajectory written to {} ({} rows)", csv->path(), csv->rows());
        } catch (const std::runtime_error& e) {
          std::cerr << "quad_plant: " << e.what() << "\n";
          status = 1;
        }
      }
      if (counters.wrong_vehicle > 0) {
        spdlog::info("ignored {} controls addressed to other vehicles", counters.wrong_vehicle);
      }
      printSummary(cfg, *core, counters);
    }
    node.shutdown();
  } catch (const quad::services::DdsError& e) {
    std::cerr << "quad_plant: DDS error: " << e.what() << "\n";
    return 1;
  }
  return status;
}
