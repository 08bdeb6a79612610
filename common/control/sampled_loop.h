#pragma once

// Whether a control law can fly at the loop rate: the sampled-data loop it forms with the plant
// (zero-order hold, and a control that may come one period late), linearised at hover, and the
// control it commands from the initial state. The controller service accepts a weight set (at
// start-up and on a swap) only when both laws pass (services/controller/control_loop.h).
// Derivation, margin and the numbers for eq. (81): docs/model_and_control.md, "Sampled loop".
//
// What is linearised. Neither law regulates x, y or their rates, and neither the laws nor the
// rows of eq. (76) for z, phi, theta, psi depend on them: the horizontal position integrates the
// tilt without feeding back. The loop is thus the 8 regulated states
//   x_r = [z zdot phi phidot theta thetadot psi psidot]   ([m], [m/s], [rad], [rad/s])
// (indices 4..11 of eq. (75)) with all 4 inputs u = [u1 u2 u3 u4] (u1 from the altitude channel,
// u2..u4 from the attitude weights), linearised at hover x = 0, u = [m g 0 0 0], by central
// differences: of Quadrotor::derivative (ideal actuator, omega_d = 0) for A (8 x 8) and B (8 x 4),
// and of the law's own compute() for K (4 x 8, u ~ u_hover - K x_r). Both laws go through the
// same mechanism; the classic law's K(0) and the modified law's K1 coincide at hover.
//
// The sampled loop, period T = 1 / rate_hz: [Phi Gamma; 0 I] = exp([A B; 0 0] T) (zero-order
// hold). The plant applies the answer to x_k over [t_k, t_k+1) when it comes in time
// (services/plant/plant_core.h), else it holds the previous control: one period of delay. Both
// loops are checked:
//   no delay:   x_k+1 = (Phi - Gamma K) x_k                          (8 x 8)
//   one period: [x_k+1; u_k] = [Phi Gamma; -K 0] [x_k; u_k-1]         (12 x 12)
// Margin: each loop's spectral radius rho must satisfy rho <= exp(-f sigma_c T), where sigma_c =
// min(-Re eig(A - B K)) is the decay rate of the continuous loop the law was designed as, and
// f = SampledLoopOptions::min_decay_fraction (default 0.5): sampling and the delay may cost at
// most half of the designed decay rate. A loop unstable at the rate has rho > 1 and fails.

#include <Eigen/Core>
#include <stdexcept>
#include <string>

#include "common/control/controller.h"
#include "common/model/quadrotor.h"
#include "common/model/quadrotor_params.h"

namespace quad::control {

/// A weight set whose laws cannot fly at the configured loop rate or from the initial state.
class LawCheckError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SampledLoopOptions {
  double rate_hz = 1000.0;  ///< loop rate [Hz]; finite, > 0 (config loop.rate_hz)
  /// f in rho <= exp(-f sigma_c T): the share of the continuous loop's decay rate the sampled
  /// loop must keep; in (0, 1].
  double min_decay_fraction = 0.5;
  /// Central-difference step [m, m/s, rad, rad/s]; finite, > 0.
  double step = 1e-6;
};

/// The regulated states (indices into eq. (75)'s state): z, zdot, phi, ..., psidot.
inline constexpr int kRegulatedStates = 8;
inline constexpr int kFirstRegulatedState = 4;

struct SampledLoopCheck {
  double period_s = 0.0;  ///< T = 1 / rate_hz [s]
  Eigen::Matrix<double, 8, 8> a = Eigen::Matrix<double, 8, 8>::Zero();  ///< continuous A [1/s..]
  Eigen::Matrix<double, 8, 4> b = Eigen::Matrix<double, 8, 4>::Zero();  ///< continuous B
  Eigen::Matrix<double, 4, 8> k = Eigen::Matrix<double, 4, 8>::Zero();  ///< the law's gain K
  double continuous_decay_per_s = 0.0;  ///< sigma_c = min(-Re eig(A - B K)) [1/s]
  double rho_no_delay = 0.0;            ///< spectral radius of Phi - Gamma K
  double rho_one_delay = 0.0;           ///< spectral radius of [Phi Gamma; -K 0]
  double rho_limit = 0.0;               ///< exp(-f sigma_c T)
  /// -ln(max(rho_no_delay, rho_one_delay)) / T [1/s]: the sampled loop's decay rate (negative:
  /// a perturbation grows).
  double sampled_decay_per_s = 0.0;
  bool accepted = false;
  /// Why not accepted (empty if accepted): the rate, the spectral radius, the limit and the
  /// decay rates, e.g. "at 1000 Hz (T = 0.001 s, zero-order hold, one period of delay) the
  /// sampled loop is unstable: spectral radius 1.8 > ...".
  std::string reason;
};

/// Linearises `law` and the plant at hover and checks the sampled loop (see the file comment).
/// Calls law.compute() 2 * 8 times and law.reset() afterwards (the classic warm start is
/// forgotten); meant for a law not yet in use.
/// @pre  options as documented; params valid (model::validate).
/// @throws std::invalid_argument for bad options or params; whatever law.compute() throws
///         (math::RiccatiError) propagates.
SampledLoopCheck checkSampledLoop(Controller& law, const model::QuadrotorParams& params,
                                  const SampledLoopOptions& options);

/// "" if the control law.compute(x0) is within the plant's limits (every u_i finite, u1 >= 0,
/// |u_i| <= model::kMaxAbsCommand), else why not, naming the input, its value and the limit.
/// Calls law.reset() afterwards. Whatever law.compute() throws propagates.
std::string checkInitialControl(Controller& law, const model::State& x0);

/// What a weight set must pass before the controller accepts it.
struct LawAcceptance {
  double rate_hz = 1000.0;                       ///< loop rate [Hz] (config loop.rate_hz)
  model::State x0 = model::paperInitialState();  ///< the plant's initial state (config)
  double min_decay_fraction = 0.5;               ///< see SampledLoopOptions
};

/// checkSampledLoop and checkInitialControl of `law`.
/// @throws LawCheckError naming the law and the reason if either fails; std::invalid_argument
///         for bad arguments; math::RiccatiError from the law.
void requireLawFlies(Controller& law, const model::QuadrotorParams& params,
                     const LawAcceptance& acceptance);

}  // namespace quad::control
