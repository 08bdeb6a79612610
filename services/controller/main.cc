// quad_controller: the SDRE controller service. Answers every VehicleState with a
// ControlCommand computed by the active law (classic or modified SDRE), swaps the law at run
// time on a SwapRequest, and publishes its ControllerStatus.

#include <spdlog/fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>

#include "services/controller/controller_node.h"
#include "services/dds/dds_node.h"
#include "services/runtime/realtime.h"
#include "services/runtime/shutdown.h"
#include "services/runtime/startup.h"
#include "services/runtime/summary.h"

namespace {

namespace pb = quad::config::pb;

std::string usage() {
  return R"(usage: quad_controller [--config FILE] [--controller classic|modified]
                       [--ownership-strength N] [--name NAME] [common flags]

The SDRE controller service: answers every state of quad/vehicle_state with a control on
quad/control_command, computed by the active law (classic: Riccati equation solved at every
step; modified: K1 once plus the pseudoinverse cancellation of A2(x)). quadctl swaps the law
and its weights at run time (quad/swap_request); the controller reports on
quad/controller_status. Runs until SIGINT/SIGTERM, then prints a key=value summary on stdout
(states_received, controls_published, ..., cpu_percent_of_one_core).

  --config FILE       system configuration, protobuf text format (schema
                      common/config/system.proto); default: built-in defaults
  --controller NAME   law at start-up, classic or modified (overrides
                      controller.initial_controller)
  --ownership-strength N
                      OWNERSHIP_STRENGTH of the control writer, in [1, 1000000]
                      (overrides controller.ownership_strength, default 100): the plant
                      applies the strongest live controller's commands only, so a hot
                      standby runs with a lower one (e.g. 50)
  --name NAME         instance name in reports, 1-48 of [A-Za-z0-9._-] (overrides
                      controller.instance_name; default <host>-<pid>)
)" + quad::services::commonFlagsHelp() +
         R"(
Exit status: 0 on SIGINT/SIGTERM, 2 on bad arguments or config (including weights whose
sampled loop cannot fly at loop.rate_hz, or whose control from plant.initial_state exceeds the
plant's limits), 1 on a runtime failure.
Summary keys, logs and the config fields used: docs/services.md.
)";
}

int run(int argc, char** argv) {
  quad::services::ResourceUsage usage_since_start;
  quad::services::Startup startup("quad_controller", usage());
  std::string controller_name, strength_text, instance_name;
  startup.args().option("--controller", &controller_name);
  startup.args().option("--ownership-strength", &strength_text);
  startup.args().option("--name", &instance_name);
  startup.parse(argc, argv);

  std::vector<quad::services::ConfigOverride> overrides;
  if (!controller_name.empty()) {
    pb::ControllerType type;
    if (controller_name == "classic") {
      type = pb::CONTROLLER_CLASSIC;
    } else if (controller_name == "modified") {
      type = pb::CONTROLLER_MODIFIED;
    } else {
      throw quad::services::UsageError("--controller '" + controller_name +
                                       "': allowed values are classic, modified");
    }
    overrides.push_back({"--controller", controller_name, [type](pb::SystemConfig* c) {
                           c->mutable_controller()->set_initial_controller(type);
                         }});
  }
  if (!strength_text.empty()) {
    std::size_t used = 0;
    long value = -1;
    try {
      value = std::stol(strength_text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != strength_text.size() || value < 1 ||
        value > static_cast<long>(quad::config::kMaxOwnershipStrength)) {
      throw quad::services::UsageError(
          "--ownership-strength '" + strength_text + "': must be an integer in [1, " +
          std::to_string(quad::config::kMaxOwnershipStrength) + "]");
    }
    overrides.push_back({"--ownership-strength", strength_text, [value](pb::SystemConfig* c) {
                           c->mutable_controller()->set_ownership_strength(
                               static_cast<uint32_t>(value));
                         }});
  }
  if (!instance_name.empty()) {
    const std::string error = quad::config::instanceNameError(instance_name);
    if (!error.empty()) {
      throw quad::services::UsageError("--name '" + instance_name + "': " + error);
    }
    overrides.push_back({"--name", instance_name, [instance_name](pb::SystemConfig* c) {
                           c->mutable_controller()->set_instance_name(instance_name);
                         }});
  }
  const quad::config::SystemConfig config = startup.systemConfig(overrides);
  // Before the DDS participant and its threads: they inherit it.
  quad::services::applyProcessCpuAffinity(config.controller.cpu_affinity, "controller.cpu_affinity",
                                          startup.configSource());
  const quad::services::DdsOptions dds =
      quad::services::ddsOptions(startup, quad::services::DdsRole::kController, config);

  std::unique_ptr<quad::controller::ControllerNode> node;
  try {
    node =
        std::make_unique<quad::controller::ControllerNode>(config, config.controller.initial, dds);
  } catch (const quad::services::DdsError&) {
    throw;
  } catch (const std::exception& e) {
    // The laws could not be built from the configured weights (e.g. no ARE solution).
    throw quad::config::ConfigError(
        startup.configSource() +
        ": controller.weights: cannot build the control laws: " + e.what());
  }
  node->start();
  spdlog::info(
      "controller '{}', ownership strength {}, vehicle {}, domain {}, {} law at start-up, "
      "Q = diag({}), R = diag({}), deadline {} ms",
      node->instanceName(), config.controller.ownership_strength, config.vehicle_id,
      dds.domain_id, quad::control::toString(config.controller.initial),
      fmt::join(config.controller.q_diag, ", "), fmt::join(config.controller.r_diag, ", "),
      config.loop.deadline_s * 1e3);

  while (!quad::services::Shutdown::waitFor(std::chrono::milliseconds(200))) {
  }
  node->stop();
  const quad::controller::ControlLoopStatus s = node->status();
  spdlog::info("stopped (signal {})", quad::services::Shutdown::signalNumber());
  const quad::controller::ControllerNode::SwapCounts sc = node->swapCounts();
  const quad::controller::StateWriters& writers = node->stateWriters();
  quad::services::KeyValueSummary summary;
  summary.count("states_received", s.states)
      .count("controls_published", s.controls)
      .count("states_repeated", s.repeats)
      .count("states_rejected", s.states_rejected)
      .count("solve_failures", s.solve_failures)
      .count("seq_gaps", s.seq_gaps)
      .count("seq_jumps", s.seq_jumps)
      .count("seq_regressions", s.seq_regressions)
      .count("state_writers_seen", writers.writersSeen())
      .count("state_writer_overflows", writers.overflows())
      .count("states_flood_dropped", writers.dropped())
      .count("state_writers_demoted", writers.demotions())
      .count("swap_requests_received", sc.received)
      .count("swap_requests_resent", sc.resent)
      .count("swaps_applied", s.swaps_applied)
      .count("swaps_rejected", s.swaps_rejected + sc.rate_limited)
      .count("swaps_rate_limited", sc.rate_limited)
      .count("swaps_superseded", sc.superseded)
      .count("swap_requests_forgotten", sc.forgotten)
      .count("swap_requests_dds_lost", sc.dds_lost)
      .count("swap_requests_dds_rejected", sc.dds_rejected)
      .text("active_controller", quad::control::toString(s.active))
      .text("instance_name", node->instanceName())
      .count("ownership_strength", config.controller.ownership_strength)
      .count("control_writers_seen", node->controlWritersSeen())
      .count("ownership_conflicts", node->ownershipConflicts())
      .count("deadline_misses", node->deadlineMisses())
      .count("dds_deadline_misses", node->ddsDeadlineMisses())
      .fixed("control_gap_max_ms", static_cast<double>(node->controlGapMaxNs()) * 1e-6, 3)
      .count("malformed_samples", node->malformedSamples())
      .count("contract_mismatches", node->contractMismatches())
      .count("participants_without_contract", node->withoutContract())
      .count("unauthorized_participants", node->unauthorizedParticipants())
      .count("participants_left_unauthenticated", node->participantsLeftUnauthenticated())
      .count("participants_rate_limited", node->participantsRateLimited());
  if (const auto injected = node->injectionReport()) {
    quad::services::addInjectionSummary("state_to_controller",
                                        *config.injection.state_to_controller, *injected,
                                        &summary);
  }
  usage_since_start.addTo(&summary);
  summary.print(stdout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return quad::services::runMain("quad_controller", [&] { return run(argc, argv); });
}
