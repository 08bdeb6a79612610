#pragma once

// The measured delay margin: the smallest control delay, in whole loop periods, at which the
// deterministic delayed loop (closed_loop.h, SimulateOptions::delay_periods) stops converging,
// found by bisection. The theoretical margin of the linearised loop: common/control/delay_margin.h.
// Results and the comparison of the two: docs/model_and_control.md, "Delay margin".
//
// Converging. A run of N steps from x0 converges when
//   (a) it stays inside the state envelope (every state finite and within the bounds), the
//       controller computes every control without throwing, and
//   (b) the attitude norm ||x_I|| = ||[phi phidot theta thetadot psi psidot]||_2 is still
//       shrinking at the end: its peak over the last quarter of the rows, t in [3T/4, T], is
//       below its peak over the third quarter, t in [T/2, 3T/4) (or ||x_I(T)|| <= 1e-9
//       ||x_I(0)||: settled to rounding).
// (b) separates a decaying response from one whose oscillation grows, which is what a delay
// beyond the margin gives; close to the margin both rates are slow, so the verdict there depends
// on the horizon T (the longer, the sharper).

#include <string>

#include "common/control/controller.h"
#include "common/model/quadrotor.h"
#include "common/model/state_envelope.h"
#include "common/sim/closed_loop.h"

namespace quad::sim {

/// The scenario every delayed run flies.
struct DelayScenario {
  model::State x0 = model::paperInitialState();  ///< initial state, finite
  double dt_s = 1e-3;                            ///< loop period T_s [s], > 0
  long steps = 5000;                             ///< run length, >= 8 (four quarters of rows)
  model::StateEnvelope envelope;                 ///< (a) of the file comment
};

/// The verdict on one run and the figures it rests on.
struct Convergence {
  bool converging = false;
  bool left_envelope = false;
  std::string controller_error;      ///< what compute() threw (empty: nothing)
  double final_attitude_norm = 0.0;  ///< ||x_I|| of the last row
  double peak_third_quarter = 0.0;   ///< max ||x_I|| over t in [T/2, 3T/4)
  double peak_last_quarter = 0.0;    ///< max ||x_I|| over t in [3T/4, T]
};

/// (b) of the file comment on a complete run of `steps` steps (left_envelope false).
/// @throws std::invalid_argument if the trajectory has fewer than 9 rows.
Convergence classifyConvergence(const Trajectory& traj);

/// Resets `law`, flies the scenario with the control delayed by `delay_periods` and classifies
/// the run. A std::exception from the controller makes the run not converging (its message in
/// controller_error).
/// @throws std::invalid_argument for a bad scenario or delay (simulate()).
Convergence runDelayed(const model::Quadrotor& plant, control::Controller& law,
                       const DelayScenario& scenario, long delay_periods);

struct MeasuredMargin {
  /// True if a delay in [1, max_periods] that does not converge was found (and d = 0 converges).
  bool found = false;
  bool undelayed_converges = false;
  /// The smallest non-converging delay the bisection found [periods] (0 if d = 0 does not
  /// converge, max_periods + 1 if none up to max_periods); the margin is first_diverging - 1.
  long first_diverging = 0;
  long last_converging = -1;  ///< first_diverging - 1, the largest delay known to converge
  int runs = 0;               ///< runs flown
};

/// Bisection on the delay: d = 0 must converge; the upper end doubles from 1 until a run does not
/// converge (or passes max_periods), then halves the bracket down to one period. Assumes the
/// verdict is monotone in d (true of the linearised loop near the margin; not checked between the
/// runs flown).
/// @throws std::invalid_argument for max_periods outside [1, kMaxDelayPeriods] or a bad scenario.
MeasuredMargin measureDelayMargin(const model::Quadrotor& plant, control::Controller& law,
                                  const DelayScenario& scenario, long max_periods);

}  // namespace quad::sim
