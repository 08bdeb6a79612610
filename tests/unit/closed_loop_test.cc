// Metrics and simulation driver: hand-computable cases.
#include "common/sim/closed_loop.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/control/sdre.h"

namespace quad::sim {
namespace {

TEST(Percentile, UsesTheNearestRank) {
  const std::vector<double> v = {5, 1, 4, 2, 3};
  EXPECT_EQ(percentile(v, 50), 3);
  EXPECT_EQ(percentile(v, 0), 1);
  EXPECT_EQ(percentile(v, 100), 5);
  EXPECT_EQ(percentile(v, 99), 5);
  EXPECT_EQ(percentile(v, 20), 1);
  EXPECT_EQ(percentile(v, 21), 2);
  EXPECT_TRUE(std::isnan(percentile({}, 50)));
}

Trajectory handMade(const std::vector<double>& phi, double dt) {
  Trajectory t;
  for (std::size_t k = 0; k < phi.size(); ++k) {
    model::State x = model::State::Zero();
    x(6) = phi[k];
    t.t.push_back(static_cast<double>(k) * dt);
    t.x.push_back(x);
    t.u.push_back(model::Input(1.0, 2.0, 0.0, 0.0));
    t.u_applied.push_back(model::Input(1.0, 2.0, 0.0, 0.0));
    t.solve_time_s.push_back(1e-6 * static_cast<double>(k + 1));
  }
  t.u_applied.back() = model::Input(100.0, 100.0, 0, 0);  // last row: never applied
  return t;
}

TEST(Metrics, CostSettlingAndPeaksOfAHandMadeRun) {
  // phi = 1, 0.5, 0.01, 0.01 with dt = 0.1, Q = I, R = I, u2 = 2.
  const Trajectory t = handMade({1.0, 0.5, 0.01, 0.01}, 0.1);
  const control::SdreWeights w;
  const RunMetrics m = computeMetrics(t, w);
  // J = 1/2 sum_{k<3} (phi_k^2 + u2^2) dt.
  const double expected = 0.5 * 0.1 * ((1.0 + 4) + (0.25 + 4) + (1e-4 + 4));
  EXPECT_NEAR(m.cost, expected, 1e-15);
  EXPECT_DOUBLE_EQ(m.settling_time_s, 0.2);  // |x| <= 2 % of 1 from row 2 on
  EXPECT_DOUBLE_EQ(m.final_attitude_norm, 0.01);
  EXPECT_EQ(m.peak_abs_u_attitude, 2.0);  // the last row's 100 is not applied
  EXPECT_EQ(m.peak_u1, 1.0);
  EXPECT_NEAR(m.solve_total_s, 1e-5, 1e-18);
}

TEST(Metrics, SettlingTimeIsNaNWhenNeverSettledAndZeroWhenAlwaysSettled) {
  EXPECT_TRUE(std::isnan(computeMetrics(handMade({1.0, 1.0, 0.9}, 0.1), {}).settling_time_s));
  EXPECT_EQ(computeMetrics(handMade({1.0, 0.01, 0.01}, 0.1), {}).settling_time_s, 0.1);
  EXPECT_EQ(computeMetrics(handMade({0.0, 0.0}, 0.1), {}).settling_time_s, 0.0);
}

TEST(MaxAttitudeDifference, IsTheLargestComponentGapAndNeedsEqualLengths) {
  const Trajectory a = handMade({1.0, 0.5}, 0.1), b = handMade({0.9, 0.8}, 0.1);
  EXPECT_NEAR(maxAttitudeDifference(a, b), 0.3, 1e-15);
  EXPECT_THROW(maxAttitudeDifference(a, handMade({1.0}, 0.1)), std::invalid_argument);
}

TEST(Simulate, RejectsBadArgumentsAndRecordsStepsPlusOneRows) {
  const model::Quadrotor plant(model::QuadrotorParams{}, model::ActuatorModel::kIdeal);
  control::ModifiedSdre law(model::QuadrotorParams{}, control::SdreWeights{}, {});
  const model::State x0 = model::paperInitialState();
  EXPECT_THROW(simulate(plant, law, x0, 0.0, 10), std::invalid_argument);
  EXPECT_THROW(simulate(plant, law, x0, 1e-3, -1), std::invalid_argument);
  model::State bad = x0;
  bad(0) = std::nan("");
  EXPECT_THROW(simulate(plant, law, bad, 1e-3, 10), std::invalid_argument);
  const Trajectory t = simulate(plant, law, x0, 1e-3, 10);
  ASSERT_EQ(t.x.size(), 11u);
  EXPECT_EQ(t.x.front(), x0);
  EXPECT_DOUBLE_EQ(t.t.back(), 0.01);
  // Each row follows from the previous by one RK4 step with the held control.
  EXPECT_EQ(t.x[1], plant.step(x0, plant.actuate(t.u[0]), 1e-3));
}

}  // namespace
}  // namespace quad::sim
