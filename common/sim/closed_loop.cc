#include "common/sim/closed_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "common/sim/delay_line.h"

namespace quad::sim {

Trajectory simulate(const model::Quadrotor& plant, control::Controller& controller,
                    const model::State& x0, double dt, long steps) {
  return simulate(plant, controller, x0, dt, steps, SimulateOptions{});
}

Trajectory simulate(const model::Quadrotor& plant, control::Controller& controller,
                    const model::State& x0, double dt, long steps, const SimulateOptions& options) {
  if (options.envelope != nullptr) model::validate(*options.envelope);
  DelayLine<model::Input> delay(options.delay_periods);  // validates the delay
  if (!(dt > 0.0) || !std::isfinite(dt)) throw std::invalid_argument("simulate: dt must be > 0");
  if (steps < 0) throw std::invalid_argument("simulate: steps must be >= 0");
  if (!x0.allFinite()) throw std::invalid_argument("simulate: x0 must be finite");
  Trajectory traj;
  const auto rows = static_cast<std::size_t>(steps) + 1;
  traj.t.reserve(rows);
  traj.x.reserve(rows);
  traj.u.reserve(rows);
  traj.answered.reserve(rows);
  traj.u_applied.reserve(rows);
  traj.solve_time_s.reserve(rows);

  const auto start = std::chrono::steady_clock::now();
  model::State x = x0;
  for (long k = 0; k <= steps; ++k) {
    const control::ControlOutput out = controller.computeTimed(x);
    const model::Input u = delay.push(out.u);
    const model::Actuation act = plant.actuate(u);
    traj.t.push_back(static_cast<double>(k) * dt);
    traj.x.push_back(x);
    traj.u.push_back(u);
    traj.answered.push_back(static_cast<long>(delay.lastOutputIndex()));
    traj.u_applied.push_back(act.u);
    traj.solve_time_s.push_back(out.diagnostics.solve_time_s);
    if (out.diagnostics.sign_iterations > 0) ++traj.cold_solves;
    traj.newton_iterations += out.diagnostics.newton_iterations;
    if (std::isfinite(out.diagnostics.cancellation_residual)) {
      traj.max_cancellation_residual =
          std::max(traj.max_cancellation_residual, out.diagnostics.cancellation_residual);
    }
    if (k == steps) break;
    if (act.saturated) ++traj.saturated_steps;
    const model::State next = plant.step(x, act, dt);
    if (options.envelope != nullptr && model::checkEnvelope(next, *options.envelope)) {
      traj.left_envelope = true;
      break;
    }
    x = next;
  }
  traj.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return traj;
}

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double clamped = std::clamp(p, 0.0, 100.0);
  auto rank =
      static_cast<std::size_t>(std::ceil(clamped / 100.0 * static_cast<double>(values.size())));
  rank = std::clamp<std::size_t>(rank, 1, values.size());
  std::nth_element(values.begin(), values.begin() + static_cast<long>(rank - 1), values.end());
  return values[rank - 1];
}

RunMetrics computeMetrics(const Trajectory& traj, const control::SdreWeights& weights) {
  RunMetrics m;
  if (traj.x.empty()) return m;
  const std::size_t n = traj.x.size();
  const double dt = n > 1 ? traj.t[1] - traj.t[0] : 0.0;
  const double x0_norm = traj.x.front().segment<6>(6).norm();
  m.final_attitude_norm = traj.x.back().segment<6>(6).norm();
  m.settling_time_s = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t k = n; k-- > 0;) {
    if (traj.x[k].segment<6>(6).norm() > 0.02 * x0_norm) {
      if (k + 1 < n) m.settling_time_s = traj.t[k + 1];
      break;
    }
    if (k == 0) m.settling_time_s = 0.0;
  }
  // The last row's control is computed but never applied: it counts in neither J nor the peaks.
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const Eigen::Matrix<double, 6, 1> xi = traj.x[k].segment<6>(6);
    const Eigen::Vector3d ui = traj.u_applied[k].tail<3>();
    m.cost += 0.5 * (xi.dot(weights.q * xi) + ui.dot(weights.r * ui)) * dt;
    m.peak_abs_u_attitude = std::max(m.peak_abs_u_attitude, ui.cwiseAbs().maxCoeff());
    m.peak_u1 = std::max(m.peak_u1, traj.u_applied[k](0));
  }
  m.solve_median_s = percentile(traj.solve_time_s, 50.0);
  m.solve_p99_s = percentile(traj.solve_time_s, 99.0);
  for (double s : traj.solve_time_s) m.solve_total_s += s;
  m.wall_time_s = traj.wall_time_s;
  return m;
}

double maxAttitudeDifference(const Trajectory& a, const Trajectory& b) {
  if (a.x.size() != b.x.size()) {
    throw std::invalid_argument("maxAttitudeDifference: trajectories differ in length");
  }
  double worst = 0.0;
  for (std::size_t k = 0; k < a.x.size(); ++k) {
    worst = std::max(worst, (a.x[k].segment<6>(6) - b.x[k].segment<6>(6)).cwiseAbs().maxCoeff());
  }
  return worst;
}

}  // namespace quad::sim
