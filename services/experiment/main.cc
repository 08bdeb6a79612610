// sdre_experiment: reproduces section 5 of Stępień & Superczyńska (2021) offline.
//
// For every weight set of the config and both methods (classic, modified) it flies the closed
// loop from the configured initial state, writes <out>/<weights>_<method>.csv and prints a
// summary table (the analogue of the paper's Table 2 plus quality measures).

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "common/config/experiment_config.h"
#include "common/control/sdre.h"
#include "common/sim/closed_loop.h"
#include "services/experiment/experiment_output.h"
#include "services/runtime/files.h"
#include "services/runtime/startup.h"

namespace {

constexpr const char* kUsage = R"(usage: sdre_experiment --config FILE --out DIR

Reproduces the numerical experiment of section 5 of Stepien & Superczynska (2021): for every
weight set in the config and both SDRE methods (classic, modified) it simulates the closed loop,
writes one CSV trajectory per run and prints a summary table.

  --config FILE   experiment configuration, protobuf text format (schema:
                  common/config/experiment.proto; example: deploy/config/paper_experiment.pb.txt)
  --out DIR       output folder for <weights>_<method>.csv (created if missing)
  -h, --help      this text

CSV columns: t [s], x1..x12 (state of eq. (75): m, m/s, rad, rad/s), u1..u4 (commanded input of
eq. (71): N, N, N, N m). Row k is t_k = k*dt with the state at t_k and the control applied over
[t_k, t_k+1): the one computed from the state of row k - d with simulation.delay_periods = d
(rows k < d: from row 0; d = 0: from row k); the last row is the final state.

Exit status: 0 on success, 2 on bad arguments or config, 1 on a runtime failure.
)";

int run(int argc, char** argv) {
  quad::services::Startup startup("sdre_experiment", kUsage, {true, false, nullptr});
  std::string out;
  startup.args().option("--out", &out);
  startup.parse(argc, argv);
  if (startup.configPath().empty()) throw quad::services::UsageError("--config FILE is required");
  if (out.empty()) throw quad::services::UsageError("--out DIR is required");
  const quad::config::ExperimentConfig cfg =
      quad::config::loadExperimentConfig(startup.configPath());
  const quad::control::ControllerKind kinds[2] = {quad::control::ControllerKind::kClassic,
                                                  quad::control::ControllerKind::kModified};
  // Build every controller before flying anything, so that a weight set the laws cannot use
  // (e.g. the modified law's ARE has no stabilizing solution) is reported as a config error.
  std::vector<std::array<std::unique_ptr<quad::control::Controller>, 2>> controllers;
  for (std::size_t w = 0; w < cfg.weights.size(); ++w) {
    controllers.emplace_back();
    for (int i = 0; i < 2; ++i) {
      try {
        controllers.back()[i] =
            quad::experiment::makeController(kinds[i], cfg, cfg.weights[w].weights);
      } catch (const std::exception& e) {
        throw quad::config::ConfigError(startup.configPath() + ": weights[" + std::to_string(w) +
                                        "] (\"" + cfg.weights[w].name + "\"): cannot build the " +
                                        quad::control::toString(kinds[i]) +
                                        " controller: " + e.what());
      }
    }
  }
  {
    quad::services::createDirectories(out);
    const quad::model::Quadrotor plant(cfg.params, cfg.actuator);
    const auto& sim = cfg.simulation;
    std::printf(
        "SDRE experiment: %zu weight sets x 2 methods, %.3f s at dt = %g s (%ld steps), "
        "%s actuator, control delay %ld steps\n\n",
        cfg.weights.size(), sim.duration_s, sim.dt_s, sim.steps,
        cfg.actuator == quad::model::ActuatorModel::kIdeal ? "ideal" : "rotor", sim.delay_periods);
    std::printf("%-10s %-9s %10s %9s %11s %10s %9s %11s %8s %8s %8s %9s\n", "weights", "method",
                "|x_I(T)|", "t_s[s]", "J", "peak|u_I|", "peak u1", "max|dx_I|", "med[us]",
                "p99[us]", "NK/step", "total[s]");
    std::vector<std::string> reports;
    for (std::size_t w = 0; w < cfg.weights.size(); ++w) {
      const auto& named = cfg.weights[w];
      quad::sim::Trajectory runs[2];
      quad::sim::RunMetrics metrics[2];
      for (int i = 0; i < 2; ++i) {
        quad::control::Controller& controller = *controllers[w][i];
        quad::sim::SimulateOptions options;
        options.delay_periods = sim.delay_periods;
        runs[i] = quad::sim::simulate(plant, controller, sim.x0, sim.dt_s, sim.steps, options);
        metrics[i] = quad::sim::computeMetrics(runs[i], named.weights);
        quad::experiment::writeCsv(
            out + "/" + named.name + "_" + quad::control::toString(kinds[i]) + ".csv", runs[i]);
        if (const auto* modified = dynamic_cast<const quad::control::ModifiedSdre*>(&controller)) {
          reports.push_back(quad::experiment::stabilityReport(named.name, *modified,
                                                              runs[i].max_cancellation_residual));
        }
      }
      const double diff = quad::sim::maxAttitudeDifference(runs[0], runs[1]);
      for (int i = 0; i < 2; ++i) {
        const auto& m = metrics[i];
        const double nk_per_step =
            static_cast<double>(runs[i].newton_iterations) / static_cast<double>(runs[i].t.size());
        std::printf("%-10s %-9s %10.3e %9.3f %11.4e %10.4f %9.4f %11.3e %8.3f %8.3f %8.3f %9.4f\n",
                    named.name.c_str(), quad::control::toString(kinds[i]), m.final_attitude_norm,
                    m.settling_time_s, m.cost, m.peak_abs_u_attitude, m.peak_u1, diff,
                    m.solve_median_s * 1e6, m.solve_p99_s * 1e6, nk_per_step, m.wall_time_s);
      }
      if (runs[0].saturated_steps + runs[1].saturated_steps > 0) {
        std::printf("%-10s rotor saturation in %d (classic) and %d (modified) of %ld steps\n",
                    named.name.c_str(), runs[0].saturated_steps, runs[1].saturated_steps,
                    sim.steps);
      }
    }
    std::printf(
        "\nModified SDRE stability report (section 4): eig(A1 - B R^-1 B' K1), k1 = inf "
        "sigma(K1), k2 = sup sigma(K1),\nk3 = inf sigma(K1 B R^-1 B' K1 + Q), residual of "
        "the ARE (40), and the part of A2(x) left uncancelled:\n");
    for (const auto& r : reports) std::printf("%s", r.c_str());
    std::printf(
        "\n|x_I(T)|: final attitude-state norm; t_s: 2 %% settling time of |x_I|; J: cost of "
        "eq. (19) (attitude part);\nmax|dx_I|: max over t of |x_I classic - x_I modified|_inf "
        "[rad, rad/s]; med/p99: per-step controller time;\nNK/step: Lyapunov solves per "
        "step (classic, warm-started Newton-Kleinman); total: wall time of the run "
        "(controller + plant), the analogue of Table 2.\nCSV files in %s\n",
        out.c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return quad::services::runMain(
      "sdre_experiment", [&] { return run(argc, argv); }, quad::services::Signals::kDefault);
}
