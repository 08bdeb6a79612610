#pragma once

#include <Eigen/Core>
#include <vector>

#include "common/control/controller.h"
#include "common/control/weights.h"
#include "common/model/quadrotor.h"

namespace quad::sim {

/// A sampled closed-loop run. Row k (k = 0..steps) holds t_k = k dt, the state x_k and the
/// control commanded from x_k (held over [t_k, t_k+1); the last row's control is computed but
/// not applied), the applied input after the actuator model, and the controller's solve time.
struct Trajectory {
  std::vector<double> t;                ///< [s]
  std::vector<model::State> x;          ///< eq. (75) state
  std::vector<model::Input> u;          ///< commanded input
  std::vector<model::Input> u_applied;  ///< input after the actuator model
  std::vector<double> solve_time_s;     ///< controller compute() time per row [s]
  double wall_time_s = 0.0;             ///< wall time of the whole run (controller + plant) [s]
  int cold_solves = 0;                  ///< controller steps that ran a cold Riccati solve
  long newton_iterations = 0;           ///< Lyapunov solves over the run (classic law)
  /// max over the run of ||(I - P_B) A2(x)||_F (modified law; 0 for classic).
  double max_cancellation_residual = 0.0;
  int saturated_steps = 0;  ///< steps where the actuator model clamped a rotor
};

/// Runs `steps` fixed steps of length dt [s] from x0: x_{k+1} = RK4(x_k, actuate(u_k), dt).
/// @throws std::invalid_argument for dt <= 0, steps < 0 or a non-finite x0, and whatever the
///         controller throws.
Trajectory simulate(const model::Quadrotor& plant, control::Controller& controller,
                    const model::State& x0, double dt, long steps);

/// Summary figures of a run, the analogue of the paper's Table 2 plus quality measures.
struct RunMetrics {
  double final_attitude_norm = 0.0;  ///< ||x_I(T)||_2 (6 attitude states)
  /// First time after which ||x_I(t)|| stays at or below 2 % of ||x_I(0)|| [s]; NaN if never.
  double settling_time_s = 0.0;
  /// J of eq. (19) over the run, attitude part: 1/2 sum_k (x_I' Q x_I + u_I' R u_I) dt with the
  /// applied torque inputs u_I = [u2 u3 u4] (left rectangle rule, exact for the held input).
  double cost = 0.0;
  double peak_abs_u_attitude = 0.0;  ///< max |u2|, |u3|, |u4| applied (rows 0..steps-1) [N, N, N m]
  double peak_u1 = 0.0;              ///< max applied u1 (rows 0..steps-1) [N]
  // Compute-time figures cover every row, the last one included (it was computed).
  double solve_median_s = 0.0;  ///< per-step compute time, median [s]
  double solve_p99_s = 0.0;     ///< per-step compute time, 99th percentile [s]
  double solve_total_s = 0.0;   ///< sum of the per-step compute times [s]
  double wall_time_s = 0.0;     ///< whole-run wall time [s]
};

RunMetrics computeMetrics(const Trajectory& traj, const control::SdreWeights& weights);

/// max over k of ||x_I^a(t_k) - x_I^b(t_k)||_inf; the runs must have equal length.
double maxAttitudeDifference(const Trajectory& a, const Trajectory& b);

/// Nearest-rank percentile (p in [0, 100]) of a sample; NaN for an empty sample.
double percentile(std::vector<double> values, double p);

}  // namespace quad::sim
