#include "common/config/experiment_config.h"

#include <cmath>
#include <map>

#include "common/config/experiment.pb.h"
#include "common/config/validation.h"
#include "common/sim/delay_line.h"

namespace quad::config {
namespace {

using detail::formatDouble;
using detail::indexed;
using detail::Validator;

constexpr double kMaxDuration = 3600.0;
constexpr double kMaxDt = 0.1;
// Each step is kept in memory (about 200 B) and written as a CSV row (about 400 B).
constexpr double kMaxSteps = 1e6;
constexpr double kStepTolerance = 1e-9;

std::vector<NamedWeights> convertWeights(const pb::ExperimentConfig& cfg, Validator& v) {
  std::vector<NamedWeights> out;
  if (cfg.weights_size() == 0) {
    v.fail("weights: at least one weight set is required");
    return out;
  }
  std::map<std::string, int> first_index;
  for (int i = 0; i < cfg.weights_size(); ++i) {
    const pb::Weights& w = cfg.weights(i);
    const std::string path = indexed("weights", i);
    NamedWeights nw;
    nw.name = w.name();
    if (detail::checkWeightName(w, path + ".name", /*required=*/true, v)) {
      const auto [it, inserted] = first_index.emplace(w.name(), i);
      if (!inserted) {
        v.fail(path + ".name = \"" + w.name() + "\": duplicate of " +
               indexed("weights", it->second) + ".name (names must be unique)");
      }
    }
    nw.weights = detail::toSdreWeights(
        detail::convertWeightDiagonals(w.q_diag().data(), w.q_diag_size(), path + ".q_diag",
                                       w.r_diag().data(), w.r_diag_size(), path + ".r_diag", v));
    out.push_back(nw);
  }
  return out;
}

SimulationConfig convertSimulation(const pb::Simulation& s, Validator& v) {
  SimulationConfig out{};
  out.duration_s = s.duration_s();
  out.dt_s = s.dt_s();
  out.steps = 0;
  const bool duration_ok = v.openClosed("simulation.duration_s", s.duration_s(), 0.0, kMaxDuration);
  const bool dt_ok = v.openClosed("simulation.dt_s", s.dt_s(), 0.0, kMaxDt);
  if (duration_ok && dt_ok) {
    const double ratio = s.duration_s() / s.dt_s();
    const std::string path = "simulation.duration_s / simulation.dt_s";
    if (!(ratio <= kMaxSteps * (1.0 + kStepTolerance))) {
      v.fail(path + " = " + formatDouble(ratio) + ": must be at most 1e6 steps");
    } else {
      const long steps = std::lround(ratio);
      if (steps < 1 || std::abs(ratio - static_cast<double>(steps)) > kStepTolerance * ratio) {
        v.fail(path + " = " + formatDouble(ratio) +
               ": must be an integer number of steps (within 1e-9 relative)");
      } else {
        out.steps = steps;
      }
    }
  }
  out.x0 = detail::convertInitialState(s.initial_state(), "simulation.initial_state", v);
  out.delay_periods = 0;
  if (v.closed("simulation.delay_periods", s.delay_periods(), 0.0,
               static_cast<double>(quad::sim::kMaxDelayPeriods))) {
    out.delay_periods = static_cast<long>(s.delay_periods());
  }
  return out;
}

}  // namespace

ExperimentConfig parseExperimentConfig(const std::string& text, const std::string& source_name) {
  pb::ExperimentConfig msg;
  detail::parseText(text, source_name, &msg);

  Validator v(source_name);
  ExperimentConfig out;
  out.params = detail::convertParams(msg.params(), "params", v);
  out.actuator = detail::convertActuator(msg.actuator(), "actuator", v);
  out.weights = convertWeights(msg, v);
  out.altitude = detail::convertAltitude(msg.altitude(), "altitude", v);
  out.simulation = convertSimulation(msg.simulation(), v);
  if (!v.errors().empty()) detail::throwErrors(v.errors());
  return out;
}

ExperimentConfig loadExperimentConfig(const std::string& path) {
  return parseExperimentConfig(detail::readConfigFile(path, "experiment config"), path);
}

}  // namespace quad::config
