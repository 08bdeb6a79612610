// sdre_delay_margin: the delay margin of both laws for every weight set of an experiment config,
// in theory (common/control/delay_margin.h) and measured by bisection on the deterministic
// delayed loop (common/sim/delay_margin.h), side by side.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>

#include "common/config/experiment_config.h"
#include "common/control/delay_margin.h"
#include "common/control/sdre.h"
#include "common/sim/delay_line.h"
#include "common/sim/delay_margin.h"
#include "services/experiment/experiment_output.h"
#include "services/runtime/startup.h"

namespace {

constexpr const char* kUsage = R"(usage: sdre_delay_margin --config FILE [--max-delay N]

For every weight set of an experiment config and both SDRE laws (classic, modified), the delay
margin of the control loop at the config's step (rate = 1 / simulation.dt_s):

  theory    the loop linearised at hover, sampled with a zero-order hold, broken at one input
            channel with the others closed; phase margin PM at the crossover w_c of the
            discrete-time return ratio; margin tau = PM / w_c, in ms and in periods; d_th is the
            smallest whole delay above it (common/control/delay_margin.h).
  measured  the nonlinear loop from simulation.initial_state over simulation.duration_s with the
            control delayed by d whole periods (as simulation.delay_periods and the lockstep
            plant's plant.lockstep_delay_periods apply it); d_meas is the smallest d at which
            the run stops converging, by bisection: a run converges if it stays inside the
            plant's default state envelope and ||x_I|| peaks lower over the last quarter of the
            run than over the third (common/sim/delay_margin.h).

  --config FILE    experiment configuration, protobuf text format (schema:
                   common/config/experiment.proto; example: deploy/config/paper_experiment.pb.txt);
                   its simulation.delay_periods is not used
  --max-delay N    largest delay tried [periods], in [1, 10000]; default 2000
  -h, --help       this text

Columns: u2..u4 and u1 theory tau [periods] per input channel (u1: altitude); for the attitude
channel with the least margin w_c [rad/s], PM [deg], tau [ms], d_th; then d_meas, the runs the
bisection flew and their wall time [s]. "> N" means every delay up to N converged.

Exit status: 0 on success, 2 on bad arguments or config, 1 on a runtime failure.
)";

std::string periods(double v) {
  char buf[32];
  if (std::isinf(v)) return "inf";
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

int run(int argc, char** argv) {
  quad::services::Startup startup("sdre_delay_margin", kUsage, {true, false, nullptr});
  std::string max_delay_text;
  startup.args().option("--max-delay", &max_delay_text);
  startup.parse(argc, argv);
  if (startup.configPath().empty()) throw quad::services::UsageError("--config FILE is required");
  long max_delay = 2000;
  if (!max_delay_text.empty()) {
    const double v = quad::services::parseNumber("--max-delay", max_delay_text, 1.0,
                                                 static_cast<double>(quad::sim::kMaxDelayPeriods),
                                                 "a whole number of periods in [1, 10000]");
    if (v != std::floor(v)) {
      throw quad::services::UsageError("--max-delay '" + max_delay_text +
                                       "': must be a whole number of periods in [1, 10000]");
    }
    max_delay = static_cast<long>(v);
  }
  const quad::config::ExperimentConfig cfg =
      quad::config::loadExperimentConfig(startup.configPath());
  const auto& sim = cfg.simulation;
  if (sim.steps < 8) {
    throw quad::config::ConfigError(startup.configPath() +
                                    ": simulation: the margin needs at least 8 steps");
  }
  const quad::model::Quadrotor plant(cfg.params, cfg.actuator);
  quad::sim::DelayScenario scenario;
  scenario.x0 = sim.x0;
  scenario.dt_s = sim.dt_s;
  scenario.steps = sim.steps;
  quad::control::DelayMarginOptions theory_options;
  theory_options.rate_hz = 1.0 / sim.dt_s;

  std::printf(
      "Delay margin: %zu weight sets x 2 laws at %g Hz (T = %g s); measured over %.3f s "
      "(%ld steps), %s actuator\n\n",
      cfg.weights.size(), theory_options.rate_hz, sim.dt_s, sim.duration_s, sim.steps,
      cfg.actuator == quad::model::ActuatorModel::kIdeal ? "ideal" : "rotor");
  std::printf("%-10s %-9s | %8s %8s %8s %8s | %10s %7s %8s %5s | %7s %5s %8s\n", "weights", "law",
              "u2", "u3", "u4", "u1", "w_c", "PM", "tau[ms]", "d_th", "d_meas", "runs", "time[s]");
  const quad::control::ControllerKind kinds[2] = {quad::control::ControllerKind::kClassic,
                                                  quad::control::ControllerKind::kModified};
  for (std::size_t w = 0; w < cfg.weights.size(); ++w) {
    const auto& named = cfg.weights[w];
    for (const auto kind : kinds) {
      std::unique_ptr<quad::control::Controller> law;
      try {
        law = quad::experiment::makeController(kind, cfg, named.weights);
      } catch (const std::exception& e) {
        throw quad::config::ConfigError(startup.configPath() + ": weights[" + std::to_string(w) +
                                        "] (\"" + named.name + "\"): cannot build the " +
                                        quad::control::toString(kind) + " controller: " + e.what());
      }
      const quad::control::LawDelayMargin theory =
          quad::control::lawDelayMargin(*law, cfg.params, theory_options);
      const auto start = std::chrono::steady_clock::now();
      const quad::sim::MeasuredMargin measured =
          quad::sim::measureDelayMargin(plant, *law, scenario, max_delay);
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const auto& worst = theory.channels[static_cast<std::size_t>(theory.attitude_channel)];
      std::string d_meas = std::to_string(measured.first_diverging);
      if (!measured.undelayed_converges) d_meas = "none";  // d = 0 does not converge
      if (measured.undelayed_converges && !measured.found)
        d_meas = "> " + std::to_string(max_delay);
      const std::string d_th =
          worst.crosses ? std::to_string(worst.critical_delay_periods) : std::string("inf");
      std::printf("%-10s %-9s | %8s %8s %8s %8s | %10.3f %7.2f %8.3f %5s | %7s %5d %8.3f\n",
                  named.name.c_str(), quad::control::toString(kind),
                  periods(theory.channels[1].delay_margin_periods).c_str(),
                  periods(theory.channels[2].delay_margin_periods).c_str(),
                  periods(theory.channels[3].delay_margin_periods).c_str(),
                  periods(theory.channels[0].delay_margin_periods).c_str(), worst.crossover_rad_s,
                  worst.phase_margin_rad * 180.0 / 3.14159265358979323846,
                  worst.delay_margin_s * 1e3, d_th.c_str(), d_meas.c_str(), measured.runs, seconds);
    }
  }
  std::printf(
      "\nu2..u4, u1: theory tau [periods] per input channel; w_c [rad/s], PM [deg], tau [ms], "
      "d_th: the attitude channel with the least margin;\nd_meas: smallest delay [periods] at "
      "which the nonlinear loop stops converging (bisection).\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return quad::services::runMain(
      "sdre_delay_margin", [&] { return run(argc, argv); }, quad::services::Signals::kDefault);
}
