// quad_plant: the 12-state quadrotor of eqs. (68)-(76) as a DDS service. It publishes the state
// every cycle, applies the controls that answer it, and reports its loop measurements.

#include <spdlog/spdlog.h>

#include <csignal>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "services/dds/dds_node.h"
#include "services/plant/plant_core.h"
#include "services/plant/plant_node.h"
#include "services/plant/plant_runner.h"
#include "services/plant/plant_setup.h"
#include "services/plant/trajectory_writer.h"
#include "services/runtime/realtime.h"
#include "services/runtime/shutdown.h"
#include "services/runtime/startup.h"
#include "services/runtime/summary.h"

namespace {

namespace pb = quad::config::pb;

/// A step left plant.state_envelope: the plant stopped in its terminal safe state.
constexpr int kExitStateEnvelope = 3;
using quad::config::PlantMode;
using quad::config::SystemConfig;

std::string usage() {
  return R"(usage: quad_plant [--config FILE] [--mode realtime|lockstep] [--duration S]
                  [--trajectory FILE.csv] [common flags]

Simulates the quadrotor of Stepien & Superczynska (2021), eqs. (68)-(76), as a DDS service: it
publishes VehicleState on quad/vehicle_state every cycle, applies the ControlCommand
(quad/control_command) that answers it, and publishes a PlantReport (quad/plant_report) with
the loop latency of every answered cycle. At the end: a key=value summary on stdout.

  --config FILE       system configuration, protobuf text format (schema
                      common/config/system.proto); default: built-in defaults (1 kHz, 10 s)
  --mode M            realtime (steps on the steady clock, holds the last input; failsafe
                      u = [m*g, 0, 0, 0] after plant.failsafe_after_periods without a control)
                      or lockstep (waits for the answer to each state); overrides plant.mode
  --duration S        simulated time to fly [s], in [0, 86400], a whole number of steps;
                      0 = until SIGINT/SIGTERM; overrides plant.duration_s
  --trajectory FILE   write the trajectory CSV (one row per state)
)" + quad::services::commonFlagsHelp() +
         R"(
Exit status: 0 when the run completes or on SIGINT/SIGTERM; 2 on bad arguments or config; 1 on
a runtime failure (no first control in time, a lockstep state unanswered, DDS or I/O error);
3 when a step gave a non-finite state or one outside plant.state_envelope (the plant stopped in
its terminal safe state: the state is never published, the last valid one is final).
Control rules, failsafe, CSV columns and summary keys: docs/services.md.
)";
}

std::vector<quad::services::ConfigOverride> overrides(const std::string& mode,
                                                      const std::string& duration) {
  std::vector<quad::services::ConfigOverride> out;
  if (!mode.empty()) {
    if (mode != "realtime" && mode != "lockstep") {
      throw quad::services::UsageError("--mode '" + mode + "': allowed realtime, lockstep");
    }
    const pb::PlantMode m = mode == "lockstep" ? pb::PLANT_LOCKSTEP : pb::PLANT_REALTIME;
    out.push_back({"--mode", mode, [m](pb::SystemConfig* c) { c->mutable_plant()->set_mode(m); }});
  }
  if (!duration.empty()) {
    const double d = quad::services::parseNumber("--duration", duration, 0.0, 86400.0,
                                                 "a number of seconds in [0, 86400]");
    out.push_back({"--duration", duration,
                   [d](pb::SystemConfig* c) { c->mutable_plant()->set_duration_s(d); }});
  }
  return out;
}

int run(int argc, char** argv) {
  quad::services::ResourceUsage usage_since_start;
  quad::services::Startup startup("quad_plant", usage());
  std::string mode, duration, trajectory;
  startup.args().option("--mode", &mode);
  startup.args().option("--duration", &duration);
  startup.args().option("--trajectory", &trajectory);
  startup.parse(argc, argv);
  const SystemConfig cfg = startup.systemConfig(overrides(mode, duration));
  // Before the DDS participant and its threads: they inherit it.
  quad::services::applyProcessCpuAffinity(cfg.plant.cpu_affinity, "plant.cpu_affinity",
                                          startup.configSource());
  const quad::services::DdsOptions dds =
      quad::services::ddsOptions(startup, quad::services::DdsRole::kPlant, cfg);

  const bool lockstep = cfg.plant.mode == PlantMode::kLockstep;
  std::unique_ptr<quad::plant::TrajectoryWriter> csv;
  if (!trajectory.empty()) {
    try {
      const uint64_t rows = cfg.plant.steps > 0 ? static_cast<uint64_t>(cfg.plant.steps) + 1 : 0;
      csv = std::make_unique<quad::plant::TrajectoryWriter>(trajectory, rows);
    } catch (const std::runtime_error& e) {
      throw quad::services::UsageError(std::string("--trajectory: ") + e.what());
    }
  }

  std::optional<quad::plant::PlantCore> core;
  try {
    core.emplace(quad::plant::coreOptions(cfg));
  } catch (const std::invalid_argument& e) {
    throw quad::config::ConfigError(e.what());
  }
  core->setTrajectorySink(csv.get());

  quad::plant::PlantNodeOptions node_options;
  node_options.dds = dds;
  node_options.vehicle_id = cfg.vehicle_id;
  node_options.state_deadline_s = cfg.loop.deadline_s;
  node_options.count_deadline_misses = !lockstep;
  // Real time: a controller silent for the loop deadline loses the vehicle to a hot standby.
  // Lockstep waits for its one controller's answers (no takeover).
  node_options.control_deadline_s = lockstep ? 0.0 : cfg.loop.deadline_s;
  node_options.control_injection = cfg.injection.control_to_plant;
  node_options.injection_seed = cfg.injection.seed;
  node_options.control_thread_priority = lockstep ? 0 : cfg.plant.loop_thread_priority;
  quad::plant::PlantNode node(node_options, *core);
  spdlog::info(
      "{} plant, vehicle {}, {} Hz, {} on DDS domain {}; waiting up to {} s for the first control",
      lockstep ? "lockstep" : "real-time", cfg.vehicle_id, cfg.loop.rate_hz,
      cfg.plant.steps > 0 ? std::to_string(cfg.plant.steps) + " steps"
                          : std::string("until SIGINT/SIGTERM"),
      dds.domain_id, cfg.plant.start_timeout_s);

  int status = 0;
  const quad::plant::RunResult result = quad::plant::runPlant(cfg, *core, node);
  if (!result.message.empty()) std::cerr << "quad_plant: " << result.message << "\n";
  if (result.outcome == quad::plant::RunOutcome::kStartTimeout ||
      result.outcome == quad::plant::RunOutcome::kLockstepTimeout) {
    status = 1;
  }
  if (result.outcome == quad::plant::RunOutcome::kStateEnvelope) status = kExitStateEnvelope;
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
    quad::services::KeyValueSummary summary;
    quad::plant::addSummary(cfg, *core, counters, &summary);
    const quad::plant::CommandReport command = node.commandReport();
    summary.count("malformed_samples", node.malformedSamples())
        .count("contract_mismatches", node.contractMismatches())
        .count("participants_without_contract", node.withoutContract())
        .count("unauthorized_participants", node.unauthorizedParticipants())
        .count("participants_left_unauthenticated", node.participantsLeftUnauthenticated())
        .count("participants_rate_limited", node.participantsRateLimited())
        .text("controller_in_command", command.in_command.valid ? command.name : "none")
        .count("in_command_strength", command.strength)
        .count("in_command_since_seq", command.in_command.since_seq)
        .count("takeovers", command.in_command.takeovers)
        .count("takeover_max_cycles_without_control",
               command.in_command.max_cycles_without_control)
        .count("control_writers_seen", command.control_writers_seen)
        .count("ownership_conflicts", command.ownership_conflicts);
    for (const quad::services::Takeover& t : node.recentTakeovers()) {
      spdlog::info("takeover at state {}: '{}' -> '{}', {} cycles without a control", t.seq,
                   node.writerName(t.from), node.writerName(t.to), t.cycles_without_control);
    }
    if (const auto injected = node.injectionReport()) {
      quad::services::addInjectionSummary("control_to_plant", *cfg.injection.control_to_plant,
                                          *injected, &summary);
    }
    usage_since_start.addTo(&summary);
    summary.print(stdout);
  }
  node.shutdown();
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  return quad::services::runMain("quad_plant", [&] { return run(argc, argv); });
}
