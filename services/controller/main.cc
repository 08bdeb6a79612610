// quad_controller: the SDRE controller service. Answers every VehicleState with a
// ControlCommand computed by the active law (classic or modified SDRE), swaps the law at run
// time on a SwapRequest, and publishes its ControllerStatus.

#include <spdlog/fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <exception>
#include <memory>
#include <stdexcept>
#include <string>

#include "services/runtime/cli.h"
#include "services/dds/dds_node.h"
#include "services/runtime/resource_usage.h"
#include "services/runtime/shutdown.h"
#include "common/config/system_config.h"
#include "services/controller/controller_node.h"

namespace {

using quad::services::ArgParser;

std::string usage() {
  return std::string(
             R"(usage: quad_controller [--config FILE] [--controller classic|modified] [common flags]

The SDRE controller service: answers every state of quad/vehicle_state with a control on
quad/control_command, computed by the active law (classic: Riccati equation solved at every
step; modified: K1 once plus the pseudoinverse cancellation of A2(x)). Both laws are kept ready;
quadctl swaps the active one (and its weights) at run time through quad/swap_request, and the
controller reports on quad/controller_status. Runs until SIGINT/SIGTERM.

  --config FILE       system configuration, protobuf text format (schema
                      common/config/system.proto, example deploy/config/system.pb.txt);
                      default: built-in defaults
  --controller NAME   law at start-up, classic or modified (default: the config's
                      controller.initial_controller)
)") + quad::services::kCommonFlagsHelp +
         R"(
Final summary on stdout (key=value): states_received, controls_published, states_repeated
(resent states answered again from the last solve, included in controls_published; so
controls_published - states_repeated cycles were solved), states_rejected, solve_failures,
seq_gaps, swaps_applied, swaps_rejected, active_controller, deadline_misses (the control
writer's DEADLINE of loop.deadline_periods periods: deadlines that passed between two controls of
one real-time plant run, on the controller's steady clock, one per full deadline),
dds_deadline_misses (the same as Fast DDS 2.9 counts it: its timer rounds the time left down to
whole ms, and a process stalled as a whole counts once), control_gap_max_ms (longest time between two such controls), then
cpu_user_s, cpu_system_s, wall_s, cpu_percent_of_one_core.
Exit status: 0 on SIGINT/SIGTERM, 2 on bad arguments or config, 1 on a runtime failure.
)";
}

}  // namespace

namespace {
const quad::services::ResourceUsage g_usage;  // CPU since start, printed in the summary
}  // namespace

int main(int argc, char** argv) {
  quad::services::Shutdown::install();

  std::string config_path, controller_name, domain, profiles, log_level;
  ArgParser args("quad_controller", usage());
  args.option("--config", &config_path);
  args.option("--controller", &controller_name);
  args.option("--domain", &domain);
  args.option("--profiles", &profiles);
  args.option("--log-level", &log_level);
  args.parse(argc, argv);
  try {
    quad::services::setupLogging("quad_controller", log_level);
  } catch (const std::invalid_argument& e) {
    args.fail(e.what());
  }

  quad::config::SystemConfig config;
  try {
    config = config_path.empty() ? quad::config::defaultSystemConfig()
                                 : quad::config::loadSystemConfig(config_path);
  } catch (const quad::config::ConfigError& e) {
    std::fprintf(stderr, "quad_controller: invalid config:\n%s\n", e.what());
    return 2;
  }
  quad::control::ControllerKind initial = config.controller.initial;
  if (!controller_name.empty()) {
    try {
      initial = quad::control::controllerKindFromString(controller_name);
    } catch (const std::invalid_argument&) {
      args.fail("--controller '" + controller_name + "': allowed values are classic, modified");
    }
  }
  quad::services::DdsOptions dds;
  try {
    dds = quad::services::resolveDdsOptions(domain, profiles);
  } catch (const std::invalid_argument& e) {
    args.fail(e.what());
  }
  quad::services::routeFastDdsLogsToStderr();

  std::unique_ptr<quad::controller::ControllerNode> node;
  try {
    node = std::make_unique<quad::controller::ControllerNode>(config, initial, dds);
  } catch (const quad::services::DdsError& e) {
    spdlog::error("{}", e.what());
    return 1;
  } catch (const std::exception& e) {
    // The laws could not be built from the configured weights (e.g. no ARE solution).
    std::fprintf(stderr,
                 "quad_controller: invalid config: %s: controller.weights: cannot build the "
                 "control laws: %s\n",
                 config_path.empty() ? "(defaults)" : config_path.c_str(), e.what());
    return 2;
  }
  node->start();
  spdlog::info(
      "vehicle {}, domain {}, {} law at start-up, Q = diag({}), R = diag({}), deadline {} ms",
      config.vehicle_id, dds.domain_id, quad::control::toString(initial),
      fmt::join(config.controller.q_diag, ", "), fmt::join(config.controller.r_diag, ", "),
      config.loop.deadline_s * 1e3);

  while (!quad::services::Shutdown::waitFor(std::chrono::milliseconds(200))) {
  }
  node->stop();
  const quad::controller::ControlLoopStatus s = node->status();
  spdlog::info("stopped (signal {})", quad::services::Shutdown::signalNumber());
  std::printf(
      "states_received=%llu\ncontrols_published=%llu\nstates_repeated=%llu\nstates_rejected=%llu\n"
      "solve_failures=%llu\nseq_gaps=%llu\nswaps_applied=%llu\nswaps_rejected=%llu\n"
      "active_controller=%s\ndeadline_misses=%llu\ndds_deadline_misses=%llu\n"
      "control_gap_max_ms=%.3f\n",
      static_cast<unsigned long long>(s.states), static_cast<unsigned long long>(s.controls),
      static_cast<unsigned long long>(s.repeats),
      static_cast<unsigned long long>(s.states_rejected),
      static_cast<unsigned long long>(s.solve_failures),
      static_cast<unsigned long long>(s.seq_gaps), static_cast<unsigned long long>(s.swaps_applied),
      static_cast<unsigned long long>(s.swaps_rejected), quad::control::toString(s.active),
      static_cast<unsigned long long>(node->deadlineMisses()),
      static_cast<unsigned long long>(node->ddsDeadlineMisses()),
      static_cast<double>(node->controlGapMaxNs()) * 1e-6);
  g_usage.print(stdout);
  return 0;
}
