#pragma once

// The theoretical delay margin of a control law: the sampled-data loop it forms with the plant,
// linearised at hover (the same A, B, K as sampled_loop.h), broken at one input channel at a time.
// The measured margin of the nonlinear loop: common/sim/delay_margin.h. Derivation and the
// numbers for eq. (81): docs/model_and_control.md, "Delay margin".
//
// The loop. Period T = 1 / rate_hz; zero-order hold, [Phi Gamma; 0 I] = exp([A B; 0 0] T). The
// lockstep plant with no added delay applies the control computed from x_k over [t_k, t_k+1):
//   x_k+1 = Phi x_k + Gamma u_k,  u_k = -K x_k.
// The ZOH's own lag (about T/2) is inside Phi and Gamma. A delay of d whole periods makes
// u_k = -K x_k-d; the "one period of delay" of a late answer in real time (sampled_loop.h) is d
// = 1.
//
// Broken at input channel i, every other channel closed: A_i = Phi - Gamma K + Gamma_i K_i and the
// return ratio (negative-feedback convention, closed loop det(1 + L_i) = 0)
//   L_i(z) = K_i (z I - A_i)^-1 Gamma_i,   z = exp(j w T),  w in (0, pi/T].
// A crossover is a w_c with |L_i| = 1 (sign changes of |L_i| - 1 on a logarithmic grid of
// grid_points frequencies in [1e-6, 1] pi/T, each refined by bisection to 1e-12 relative). Its
// phase margin PM = arg L_i(exp(j w_c T)) + pi, wrapped into (-pi, pi]. A delay of tau turns the
// phase by -w tau at every w, so the loop broken at channel i reaches the critical point at
// tau = PM / w_c; the channel's delay margin is the least of these over its crossovers, in
// seconds and in periods (tau / T). A channel whose |L_i| never reaches 1 has no crossover and
// an infinite margin. Delayed by an integer d, channel i alone is predicted unstable from the
// smallest integer d > tau / T (critical_delay_periods).
//
// What it does not cover: the delay in the services applies to all four channels at once, and
// the loop is nonlinear away from hover (eq. (82) starts at 45 to 135 degrees); both are what the
// measured margin adds.

#include <Eigen/Core>
#include <array>
#include <limits>
#include <vector>

#include "common/control/controller.h"
#include "common/control/sampled_loop.h"
#include "common/model/quadrotor_params.h"

namespace quad::control {

struct ChannelMargin {
  bool crosses = false;  ///< |L_i| reaches 1 somewhere in (0, pi/T]
  int crossings = 0;     ///< crossovers found
  /// The crossover that gives the margin [rad/s] (NaN without one).
  double crossover_rad_s = std::numeric_limits<double>::quiet_NaN();
  /// Its phase margin [rad], in (-pi, pi]; <= 0: the broken loop is already at or past the
  /// critical point there (NaN without a crossover).
  double phase_margin_rad = std::numeric_limits<double>::quiet_NaN();
  double delay_margin_s = std::numeric_limits<double>::infinity();        ///< PM / w_c [s]
  double delay_margin_periods = std::numeric_limits<double>::infinity();  ///< PM / (w_c T)
  /// Smallest integer d > delay_margin_periods (-1 without a crossover, 0 if PM <= 0).
  long critical_delay_periods = -1;
};

struct DelayMarginOptions {
  double rate_hz = 1000.0;  ///< loop rate [Hz]; finite, > 0
  int grid_points = 4000;   ///< frequencies of the crossover search; in [100, 1e6]
};

/// Discrete loop margins per input channel of x_k+1 = phi x_k + gamma u_k, u_k = -k x_k.
/// phi n x n, gamma n x m, k m x n, period_s > 0 [s].
/// @throws std::invalid_argument for mismatched shapes, non-finite entries, period_s <= 0 or
///         grid_points outside [100, 1e6].
std::vector<ChannelMargin> discreteLoopMargins(const Eigen::MatrixXd& phi,
                                               const Eigen::MatrixXd& gamma,
                                               const Eigen::MatrixXd& k, double period_s,
                                               int grid_points = 4000);

/// Zero-order-hold discretisation: [phi gamma; 0 I] = exp([a b; 0 0] period_s).
/// @throws std::invalid_argument for mismatched shapes or period_s <= 0.
void zeroOrderHold(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double period_s,
                   Eigen::MatrixXd* phi, Eigen::MatrixXd* gamma);

struct LawDelayMargin {
  double period_s = 0.0;                  ///< T [s]
  std::array<ChannelMargin, 4> channels;  ///< u1 (altitude), u2, u3, u4 (attitude torques)
  /// The least margin over the three attitude channels u2..u4 [periods] and its channel (1..3).
  double attitude_margin_periods = std::numeric_limits<double>::infinity();
  int attitude_channel = -1;
};

/// Linearises `law` at hover as checkSampledLoop() does (the law is reset afterwards) and returns
/// discreteLoopMargins() of its ZOH loop at options.rate_hz.
/// @throws std::invalid_argument for bad options or params; whatever law.compute() throws.
LawDelayMargin lawDelayMargin(Controller& law, const model::QuadrotorParams& params,
                              const DelayMarginOptions& options);

}  // namespace quad::control
