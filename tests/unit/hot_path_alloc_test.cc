// The control path must not touch the heap: this binary counts every heap allocation
// (malloc, calloc, realloc, which operator new and Eigen's aligned_malloc both go through) and
// checks that warm classic steps and modified steps allocate nothing, and that neither does the
// controller service's control loop, including the step that picks up a swap, nor the plant
// core's per-cycle calls. It interposes glibc's allocator, so it is not built with sanitizers
// (which interpose it themselves).
#include <gtest/gtest.h>

#include "common/control/sdre.h"
#include "common/math/care.h"
#include "services/controller/control_loop.h"
#include "services/plant/plant_core.h"
#include "tests/unit/count_allocations.h"

namespace quad::control {
namespace {

template <typename Law>
long allocationsOverAFlight(Law& law) {
  const model::Quadrotor plant(model::QuadrotorParams{}, model::ActuatorModel::kIdeal);
  model::State x = model::paperInitialState();
  // The first steps may allocate (the classic law's cold solve); measure from step 3 on.
  for (int k = 0; k < 3; ++k) x = plant.step(x, plant.actuate(law.compute(x).u), 1e-3);
  const long before = quad::test::allocations();
  for (int k = 0; k < 2000; ++k) x = plant.step(x, plant.actuate(law.compute(x).u), 1e-3);
  return quad::test::allocations() - before;
}

TEST(HotPath, ClassicWarmStepsDoNotAllocate) {
  SdreWeights w;
  w.q *= 100.0;
  ClassicSdre law(model::QuadrotorParams{}, w, {});
  EXPECT_EQ(allocationsOverAFlight(law), 0);
}

TEST(HotPath, ModifiedStepsDoNotAllocate) {
  ModifiedSdre law(model::QuadrotorParams{}, SdreWeights{}, {});
  EXPECT_EQ(allocationsOverAFlight(law), 0);
}

TEST(HotPath, TheCounterSeesAllocations) {
  // Guards the test itself: a dynamic-size solve allocates (Eigen's aligned_malloc).
  Eigen::MatrixXd a(2, 2), b(2, 1);  // double integrator
  a << 0, 1, 0, 0;
  b << 0, 1;
  const long before = quad::test::allocations();
  const auto s = math::solveCare(a, b, Eigen::MatrixXd::Identity(2, 2),
                                 Eigen::MatrixXd::Identity(1, 1));
  EXPECT_GT(quad::test::allocations() - before, 0);
  EXPECT_LT(s.closed_loop_abscissa, 0.0);
}

TEST(HotPath, ClassicColdSolveDoesNotAllocate) {
  // The fixed-size cold solve (sign iteration, refinement, checks) runs on the stack; only a
  // failed solve's diagnosis uses dynamic matrices.
  ClassicSdre law(model::QuadrotorParams{}, SdreWeights{}, {});
  const long before = quad::test::allocations();
  law.compute(model::paperInitialState());
  EXPECT_EQ(quad::test::allocations() - before, 0);
}

TEST(HotPath, ControlLoopStepsAndSwapPickUpsDoNotAllocate) {
  // GIVEN the controller service's control loop flying the paper's x0 with the classic law
  const model::Quadrotor plant(model::QuadrotorParams{}, model::ActuatorModel::kIdeal);
  controller::WeightDiagonals heavy;
  heavy.first.fill(100.0);
  heavy.second.fill(1.0);
  controller::ControlLoop loop(model::QuadrotorParams{}, AltitudeConfig{}, ControllerKind::kClassic,
                               heavy);
  model::State x = model::paperInitialState();
  controller::StepResult r;
  uint64_t seq = 0;
  // Allocations over n control-path cycles (the plant's own step allocates nothing either).
  auto fly = [&](int n) {
    const long before = quad::test::allocations();
    for (int k = 0; k < n; ++k) {
      EXPECT_TRUE(loop.step(seq++, x, &r)) << r.error;
      x = plant.step(x, plant.actuate(r.u), 1e-3);
    }
    return quad::test::allocations() - before;
  };
  fly(3);  // the classic law's first, cold solve allocates
  EXPECT_EQ(fly(500), 0);

  // WHEN swaps are requested (the supervisor path builds laws: it may allocate) THEN the step
  // that picks one up, and every step after it, allocates nothing
  ASSERT_EQ(loop.requestSwap(1, "modified", std::nullopt).result,
            controller::SwapOutcome::Result::kPending);
  EXPECT_EQ(fly(1), 0);
  EXPECT_TRUE(r.switched);
  EXPECT_EQ(fly(500), 0);
  controller::WeightDiagonals light;
  light.first.fill(10.0);
  light.second.fill(1.0);
  ASSERT_EQ(loop.requestSwap(2, "modified", light).result,
            controller::SwapOutcome::Result::kPending);
  EXPECT_EQ(fly(1), 0);
  EXPECT_TRUE(r.switched);
  EXPECT_EQ(r.generation, 1u);
  EXPECT_EQ(fly(500), 0);

  // AND a swap into classic starts that law cold (no stale warm start): the pick-up step
  // allocates no more than a fresh classic law's cold solve at the same state, the rest nothing
  SdreWeights w;
  w.q *= 10.0;
  ClassicSdre fresh(model::QuadrotorParams{}, w, {});
  long cold = quad::test::allocations();
  fresh.compute(x);
  cold = quad::test::allocations() - cold;
  ASSERT_EQ(loop.requestSwap(3, "classic", std::nullopt).result,
            controller::SwapOutcome::Result::kPending);
  EXPECT_LE(fly(1), cold);
  EXPECT_TRUE(r.switched);
  EXPECT_EQ(r.kind, ControllerKind::kClassic);
  fly(3);
  EXPECT_EQ(fly(500), 0);
}

TEST(HotPath, PlantCyclesDoNotAllocate) {
  // GIVEN a real-time plant core watching a 1 ms deadline, failsafe after 3 missing periods
  plant::PlantCoreOptions o;
  o.vehicle_id = 1;
  o.failsafe_after_periods = 3;
  o.state_deadline_ns = 1'000'000;
  plant::PlantCore core(o);
  plant::ControlSample c;
  c.vehicle_id = 1;
  c.state_stamp_ns = 1;
  c.u = {4.9, 0.0, 0.0, 0.0};
  // WHEN it flies cycles with on-time, late, duplicate and missing answers (runs long enough for
  // the failsafe), deadline misses and reports taken
  const long before = quad::test::allocations();
  for (uint64_t n = 0; n < 2000; ++n) {
    if (n % 100 < 95) {
      c.state_seq = n;
      core.onControl(c, 1000, 1000);
    }
    if (n % 7 == 0 && n >= 2) {
      c.state_seq = n - 2;
      core.onControl(c, 1000, 1000);
    }
    core.step();
    core.statePublished(static_cast<int64_t>(n) * 1'500'000, static_cast<int64_t>(n) * 1000, 0);
    if (n % 50 == 0) core.takeReport();
  }
  // THEN nothing touched the heap, and every path was taken
  EXPECT_EQ(quad::test::allocations() - before, 0);
  const plant::Counters counters = core.counters();
  EXPECT_GT(counters.failsafe_entries, 0u);
  EXPECT_GT(counters.controls_late + counters.controls_duplicate, 0u);
  EXPECT_GT(counters.deadline_misses, 0u);
}

TEST(HotPath, PlantCoreCyclesTakingLateControlsDoNotAllocate) {
  // GIVEN a real-time plant core that applies late controls (max_control_age_periods = 5)
  plant::PlantCoreOptions o;
  o.vehicle_id = 1;
  o.failsafe_after_periods = 3;
  o.max_control_age_periods = 5;
  plant::PlantCore core(o);
  plant::ControlSample c;
  c.vehicle_id = 1;
  c.state_stamp_ns = 1;
  c.u = {4.9, 0.0, 0.0, 0.0};
  // WHEN it flies cycles answered 3 periods late, some twice, some reordered, some beyond N
  const long before = quad::test::allocations();
  for (uint64_t n = 0; n < 2000; ++n) {
    if (n >= 3 && n % 50 < 45) {
      c.state_seq = n - 3;
      core.onControl(c, 1000, 1000);
      if (n % 9 == 0) core.onControl(c, 1000, 1000);
    }
    if (n >= 8 && n % 11 == 0) {
      c.state_seq = n - (n % 2 == 0 ? 4 : 8);
      core.onControl(c, 1000, 1000);
    }
    core.step();
    if (n % 50 == 0) core.takeReport();
  }
  // THEN nothing touched the heap, and every path was taken
  EXPECT_EQ(quad::test::allocations() - before, 0);
  const plant::Counters counters = core.counters();
  EXPECT_GT(counters.controls_applied_late, 0u);
  EXPECT_GT(counters.controls_late, 0u);
  EXPECT_GT(counters.controls_duplicate, 0u);
  EXPECT_GT(counters.failsafe_entries, 0u);
}

}  // namespace
}  // namespace quad::control
