#include "common/sim/delay_margin.h"

#include <algorithm>
#include <exception>
#include <stdexcept>

#include "common/sim/delay_line.h"

namespace quad::sim {

Convergence classifyConvergence(const Trajectory& traj) {
  const std::size_t n = traj.x.size();
  if (n < 9) throw std::invalid_argument("classifyConvergence: needs at least 9 rows");
  Convergence c;
  c.left_envelope = traj.left_envelope;
  const std::size_t last = n - 1;  // row N, t = T
  const std::size_t half = last / 2, three_quarters = (3 * last) / 4;
  for (std::size_t k = half; k < three_quarters; ++k) {
    c.peak_third_quarter = std::max(c.peak_third_quarter, traj.x[k].segment<6>(6).norm());
  }
  for (std::size_t k = three_quarters; k <= last; ++k) {
    c.peak_last_quarter = std::max(c.peak_last_quarter, traj.x[k].segment<6>(6).norm());
  }
  c.final_attitude_norm = traj.x[last].segment<6>(6).norm();
  const double initial = traj.x.front().segment<6>(6).norm();
  const bool settled = c.final_attitude_norm <= 1e-9 * initial;
  c.converging = !c.left_envelope && (c.peak_last_quarter < c.peak_third_quarter || settled);
  return c;
}

Convergence runDelayed(const model::Quadrotor& plant, control::Controller& law,
                       const DelayScenario& scenario, long delay_periods) {
  if (scenario.steps < 8) throw std::invalid_argument("runDelayed: steps must be >= 8");
  SimulateOptions options;
  options.delay_periods = delay_periods;
  options.envelope = &scenario.envelope;
  law.reset();
  Trajectory traj;
  try {
    traj = simulate(plant, law, scenario.x0, scenario.dt_s, scenario.steps, options);
  } catch (const std::invalid_argument&) {
    throw;
  } catch (const std::exception& e) {
    law.reset();
    Convergence c;
    c.controller_error = e.what();
    return c;
  }
  law.reset();
  if (traj.left_envelope) {
    Convergence c;
    c.left_envelope = true;
    c.final_attitude_norm = traj.x.back().segment<6>(6).norm();
    return c;
  }
  return classifyConvergence(traj);
}

MeasuredMargin measureDelayMargin(const model::Quadrotor& plant, control::Controller& law,
                                  const DelayScenario& scenario, long max_periods) {
  if (max_periods < 1 || max_periods > kMaxDelayPeriods) {
    throw std::invalid_argument("measureDelayMargin: max_periods = " + std::to_string(max_periods) +
                                ": must be in [1, " + std::to_string(kMaxDelayPeriods) + "]");
  }
  MeasuredMargin m;
  const auto converges = [&](long d) {
    ++m.runs;
    return runDelayed(plant, law, scenario, d).converging;
  };
  m.undelayed_converges = converges(0);
  if (!m.undelayed_converges) {
    m.first_diverging = 0;
    m.last_converging = -1;
    return m;
  }
  long lo = 0;  // converges
  long hi = 1;
  while (true) {
    if (!converges(hi)) break;
    lo = hi;
    if (hi == max_periods) {
      m.first_diverging = max_periods + 1;
      m.last_converging = max_periods;
      return m;
    }
    hi = std::min(2 * hi, max_periods);
  }
  while (hi - lo > 1) {  // lo converges, hi does not
    const long mid = lo + (hi - lo) / 2;
    if (converges(mid)) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  m.found = true;
  m.first_diverging = hi;
  m.last_converging = lo;
  return m;
}

}  // namespace quad::sim
