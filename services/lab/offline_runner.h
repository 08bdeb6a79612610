#pragma once

// Flies a campaign's cases offline (common/sim, no DDS): the deterministic delayed loop of
// sim::SimulateOptions::delay_periods, judged against the same law's undelayed run; and the
// delay-margin table, theory (control/delay_margin.h) beside the bisection (sim/delay_margin.h).

#include <map>
#include <memory>
#include <string>
#include <tuple>

#include "common/config/campaign_config.h"
#include "common/control/controller.h"
#include "common/model/quadrotor.h"
#include "common/sim/closed_loop.h"
#include "services/lab/campaign.h"

namespace quad::lab {

class OfflineRunner {
 public:
  /// Builds every law the campaign's groups and margin table name (vehicle, actuator, altitude
  /// channel and envelope from campaign.system). Throws config::ConfigError naming the group or
  /// margin entry whose weights a law cannot use (e.g. the modified law's ARE has no stabilising
  /// solution).
  explicit OfflineRunner(const config::CampaignConfig& campaign);

  /// Flies one case with its delay in whole periods (its jitter and loss must be "none").
  /// A controller exception stops the run (Stop::kControllerError); the outcome's deviation is
  /// against the cached undelayed run of the same law and weights.
  CaseOutcome run(const CaseSpec& spec);

  /// The undelayed offline run of a law and weight set (cached), the reference of the deviation
  /// criterion in both modes.
  const sim::Trajectory& reference(control::ControllerKind law, const config::NamedWeights& w);

  /// The least attitude-channel theoretical margin [periods] at the scenario's rate (cached).
  double theoryMarginPeriods(control::ControllerKind law, const config::NamedWeights& w);

  /// One row of the margin table: theory and the bisection up to max_delay_periods.
  MarginRow margin(control::ControllerKind law, const config::NamedWeights& w,
                   long max_delay_periods);

  /// The cost, final norm, convergence verdict and deviation of a flown trajectory (used for the
  /// real-time runs too).
  CaseOutcome assess(const sim::Trajectory& traj, control::ControllerKind law,
                     const config::NamedWeights& w);

 private:
  using Key = std::string;  // law + weights name + the diagonals
  static Key key(control::ControllerKind law, const config::NamedWeights& w);
  control::Controller& law(control::ControllerKind kind, const config::NamedWeights& w);

  const config::CampaignConfig& campaign_;
  model::Quadrotor plant_;
  std::map<Key, std::unique_ptr<control::Controller>> laws_;
  std::map<Key, sim::Trajectory> references_;
  std::map<Key, double> theory_;
};

}  // namespace quad::lab
