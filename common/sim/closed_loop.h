#pragma once

#include <Eigen/Core>
#include <vector>

#include "common/control/controller.h"
#include "common/control/weights.h"
#include "common/model/quadrotor.h"
#include "common/model/state_envelope.h"

namespace quad::sim {

/// A sampled closed-loop run. Row k (k = 0..steps) holds t_k = k dt, the state x_k, the input
/// commanded over [t_k, t_k+1) (the control computed from x_{a_k}, a_k = max(0, k - d) with d
/// the delay in periods, a_k = k without delay; the last row's is computed but not applied), the
/// applied input after the actuator model, and the time of the controller's compute(x_k).
struct Trajectory {
  std::vector<double> t;                ///< [s]
  std::vector<model::State> x;          ///< eq. (75) state
  std::vector<model::Input> u;          ///< commanded input over [t_k, t_k+1)
  std::vector<long> answered;           ///< a_k: the state whose control u[k] is
  std::vector<model::Input> u_applied;  ///< input after the actuator model
  std::vector<double> solve_time_s;     ///< controller compute() time per row [s]
  double wall_time_s = 0.0;             ///< wall time of the whole run (controller + plant) [s]
  int cold_solves = 0;                  ///< controller steps that ran a cold Riccati solve
  long newton_iterations = 0;           ///< Lyapunov solves over the run (classic law)
  /// max over the run of ||(I - P_B) A2(x)||_F (modified law; 0 for classic).
  double max_cancellation_residual = 0.0;
  int saturated_steps = 0;  ///< steps where the actuator model clamped a rotor
  /// The run stopped early: the state integrated from the last row left SimulateOptions'
  /// envelope (not finite or beyond a bound); that state is not in the trajectory.
  bool left_envelope = false;
};

struct SimulateOptions {
  /// Control delay d [whole periods], in [0, kMaxDelayPeriods] (delay_line.h): the input over
  /// [t_k, t_k+1) is the control computed from x_{k-d}, and for k < d the one computed from x_0
  /// (the first control, held until the delayed stream starts). The plant in lockstep mode with
  /// plant.lockstep_delay_periods = d applies exactly the same inputs (services/plant).
  long delay_periods = 0;
  /// If set, the run stops at the first integrated state outside it (Trajectory::left_envelope);
  /// the plant's terminal safe state does the same. Must outlive the call; validated.
  const model::StateEnvelope* envelope = nullptr;
};

/// Runs `steps` fixed steps of length dt [s] from x0: x_{k+1} = RK4(x_k, actuate(u_k), dt).
/// @throws std::invalid_argument for dt <= 0, steps < 0 or a non-finite x0, and whatever the
///         controller throws.
Trajectory simulate(const model::Quadrotor& plant, control::Controller& controller,
                    const model::State& x0, double dt, long steps);

/// simulate() with a control delay and an envelope (SimulateOptions). The controller computes
/// from every state x_0, x_1, ... in order, as the controller service does in lockstep.
/// @throws std::invalid_argument as simulate(), for a delay outside [0, kMaxDelayPeriods] or an
///         invalid envelope; whatever the controller throws.
Trajectory simulate(const model::Quadrotor& plant, control::Controller& controller,
                    const model::State& x0, double dt, long steps, const SimulateOptions& options);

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
