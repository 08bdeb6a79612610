#include "services/lab/offline_runner.h"

#include <chrono>
#include <cstdio>
#include <exception>
#include <limits>
#include <stdexcept>

#include "common/control/delay_margin.h"
#include "common/control/sdre.h"
#include "common/sim/delay_margin.h"

namespace quad::lab {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

OfflineRunner::Key OfflineRunner::key(control::ControllerKind law, const config::NamedWeights& w) {
  std::string k = std::string(control::toString(law)) + "/" + w.name;
  char buf[32];
  for (int i = 0; i < 6; ++i) {
    std::snprintf(buf, sizeof buf, "/%.17g", w.weights.q(i, i));
    k += buf;
  }
  for (int i = 0; i < 3; ++i) {
    std::snprintf(buf, sizeof buf, "/%.17g", w.weights.r(i, i));
    k += buf;
  }
  return k;
}

OfflineRunner::OfflineRunner(const config::CampaignConfig& campaign)
    : campaign_(campaign), plant_(campaign.system.params, campaign.system.actuator) {
  const auto build = [&](control::ControllerKind kind, const config::NamedWeights& w,
                         const std::string& where) {
    const Key k = key(kind, w);
    if (laws_.count(k) != 0) return;
    try {
      if (kind == control::ControllerKind::kClassic) {
        laws_[k] = std::make_unique<control::ClassicSdre>(campaign_.system.params, w.weights,
                                                          campaign_.system.controller.altitude);
      } else {
        laws_[k] = std::make_unique<control::ModifiedSdre>(campaign_.system.params, w.weights,
                                                           campaign_.system.controller.altitude);
      }
    } catch (const std::exception& e) {
      throw config::ConfigError(where + " (\"" + w.name + "\"): cannot build the " +
                                control::toString(kind) + " controller: " + e.what());
    }
  };
  for (std::size_t g = 0; g < campaign.groups.size(); ++g) {
    const auto& group = campaign.groups[g];
    for (std::size_t i = 0; i < group.weights.size(); ++i) {
      for (const auto kind : group.laws) {
        build(kind, group.weights[i],
              "case_group[" + std::to_string(g) + "].weights[" + std::to_string(i) + "]");
      }
    }
  }
  if (campaign.margin) {
    for (std::size_t i = 0; i < campaign.margin->weights.size(); ++i) {
      for (const auto kind : campaign.margin->laws) {
        build(kind, campaign.margin->weights[i], "margin.weights[" + std::to_string(i) + "]");
      }
    }
  }
}

control::Controller& OfflineRunner::law(control::ControllerKind kind,
                                        const config::NamedWeights& w) {
  const auto it = laws_.find(key(kind, w));
  if (it == laws_.end()) {
    throw std::logic_error("OfflineRunner: no " + std::string(control::toString(kind)) +
                           " law for weights " + w.name);
  }
  return *it->second;
}

const sim::Trajectory& OfflineRunner::reference(control::ControllerKind kind,
                                                const config::NamedWeights& w) {
  const Key k = key(kind, w);
  auto it = references_.find(k);
  if (it != references_.end()) return it->second;
  control::Controller& c = law(kind, w);
  c.reset();
  sim::SimulateOptions options;
  options.envelope = &campaign_.system.plant.state_envelope;
  sim::Trajectory traj;
  try {
    traj = sim::simulate(plant_, c, campaign_.scenario.x0, campaign_.scenario.dt_s,
                         campaign_.scenario.steps, options);
  } catch (const std::invalid_argument&) {
    throw;
  } catch (const std::exception&) {
    // No reference: the deviation of every case of this law is then over no rows (0), and the
    // undelayed case itself stops with the controller's error.
  }
  c.reset();
  return references_.emplace(k, std::move(traj)).first->second;
}

double OfflineRunner::theoryMarginPeriods(control::ControllerKind kind,
                                          const config::NamedWeights& w) {
  const Key k = key(kind, w);
  const auto it = theory_.find(k);
  if (it != theory_.end()) return it->second;
  control::DelayMarginOptions options;
  options.rate_hz = campaign_.scenario.rate_hz;
  const control::LawDelayMargin m =
      control::lawDelayMargin(law(kind, w), campaign_.system.params, options);
  return theory_.emplace(k, m.attitude_margin_periods).first->second;
}

CaseOutcome OfflineRunner::assess(const sim::Trajectory& traj, control::ControllerKind kind,
                                  const config::NamedWeights& w) {
  CaseOutcome o;
  if (traj.x.empty()) return o;
  o.cost = sim::computeMetrics(traj, w.weights).cost;
  o.final_attitude_norm = traj.x.back().segment<6>(6).norm();
  o.max_attitude_deviation = attitudeDeviation(traj, reference(kind, w));
  if (traj.left_envelope) {
    o.stop = Stop::kLeftEnvelope;
    o.stop_detail = "at t = " + formatFigure(traj.t.back()) + " s";
  } else if (traj.x.size() >= 9) {
    o.converging = sim::classifyConvergence(traj).converging;
  }
  return o;
}

CaseOutcome OfflineRunner::run(const CaseSpec& spec) {
  if (spec.jitter.config.kind != impair::JitterKind::kNone ||
      spec.loss.config.kind != impair::LossKind::kNone) {
    throw std::invalid_argument("OfflineRunner::run: jitter and loss need the real-time mode");
  }
  const auto start = std::chrono::steady_clock::now();
  control::Controller& c = law(spec.law, spec.weights);
  reference(spec.law, spec.weights);  // before the case's own run resets the law
  c.reset();
  sim::SimulateOptions options;
  options.delay_periods = spec.delay_periods;
  options.envelope = &campaign_.system.plant.state_envelope;
  CaseOutcome o;
  try {
    const sim::Trajectory traj =
        sim::simulate(plant_, c, campaign_.scenario.x0, campaign_.scenario.dt_s,
                      campaign_.scenario.steps, options);
    o = assess(traj, spec.law, spec.weights);
  } catch (const std::invalid_argument&) {
    throw;
  } catch (const std::exception& e) {
    o = CaseOutcome{};
    o.stop = Stop::kControllerError;
    o.stop_detail = e.what();
  }
  c.reset();
  o.wall_time_s = secondsSince(start);
  return o;
}

MarginRow OfflineRunner::margin(control::ControllerKind kind, const config::NamedWeights& w,
                                long max_delay_periods) {
  MarginRow row;
  row.law = kind;
  row.weights = w.name;
  control::Controller& c = law(kind, w);
  control::DelayMarginOptions options;
  options.rate_hz = campaign_.scenario.rate_hz;
  const control::LawDelayMargin theory =
      control::lawDelayMargin(c, campaign_.system.params, options);
  row.theory_periods = theory.attitude_margin_periods;
  if (theory.attitude_channel >= 1) {
    const auto& worst = theory.channels[static_cast<std::size_t>(theory.attitude_channel)];
    row.theory_ms = worst.delay_margin_s * 1e3;
    row.theory_critical_periods = worst.critical_delay_periods;
    row.crossover_rad_s = worst.crossover_rad_s;
    row.phase_margin_deg = worst.phase_margin_rad * kRadToDeg;
  } else {  // no attitude channel reaches |L| = 1: no delay destabilises the linearised loop
    row.theory_ms = std::numeric_limits<double>::infinity();
    row.crossover_rad_s = std::numeric_limits<double>::quiet_NaN();
    row.phase_margin_deg = std::numeric_limits<double>::quiet_NaN();
  }
  sim::DelayScenario scenario;
  scenario.x0 = campaign_.scenario.x0;
  scenario.dt_s = campaign_.scenario.dt_s;
  scenario.steps = campaign_.scenario.steps;
  scenario.envelope = campaign_.system.plant.state_envelope;
  const auto start = std::chrono::steady_clock::now();
  const sim::MeasuredMargin m = sim::measureDelayMargin(plant_, c, scenario, max_delay_periods);
  row.wall_time_s = secondsSince(start);
  row.undelayed_converges = m.undelayed_converges;
  row.found = m.found;
  row.first_diverging = m.first_diverging;
  row.runs = m.runs;
  return row;
}

}  // namespace quad::lab
