// Google Benchmark for the core: one CARE solve (6 states, 3 inputs), one classic SDRE step, one
// modified SDRE step and one plant RK4 step. Run: build/bench/sdre_bench (Release build).
// Targets on the 2-core CI machine: classic <= 10 us median, modified <= 0.5 us median, ratio
// >= 20.

#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "common/control/sdre.h"
#include "common/math/care.h"
#include "common/model/attitude_sdc.h"
#include "common/model/quadrotor.h"

namespace {

using quad::model::State;

/// A mid-flight state of the paper's run (large rates) so that A2(x) is far from zero.
State midFlight() {
  State x = quad::model::paperInitialState();
  x(7) = -1.2;
  x(9) = -2.0;
  x(11) = -1.5;
  return x;
}

quad::control::SdreWeights weights() {
  quad::control::SdreWeights w;
  w.q *= 100.0;
  return w;
}

void BM_CareSolve6x3(benchmark::State& state) {
  const quad::model::QuadrotorParams p;
  const quad::model::AttitudeSdc sdc(p);
  const auto w = weights();
  const auto a = sdc.a(quad::model::AttitudeSdc::attitude(midFlight()));
  const quad::math::CareSolver<6, 3> solver;
  for (auto _ : state) {
    auto r = solver.solve(a, sdc.b(), w.q, w.r);
    benchmark::DoNotOptimize(r.x);
  }
}
BENCHMARK(BM_CareSolve6x3);

void BM_CareSolveDynamic6x3(benchmark::State& state) {
  const quad::model::QuadrotorParams p;
  const quad::model::AttitudeSdc sdc(p);
  const auto w = weights();
  const Eigen::MatrixXd a = sdc.a(quad::model::AttitudeSdc::attitude(midFlight()));
  const Eigen::MatrixXd b = sdc.b(), q = w.q, r = w.r;
  for (auto _ : state) {
    auto res = quad::math::solveCare(a, b, q, r);
    benchmark::DoNotOptimize(res.x);
  }
}
BENCHMARK(BM_CareSolveDynamic6x3);

/// One step as it runs in a loop: the states come from a recorded closed-loop flight of the
/// same law (1 ms apart), so the classic warm start sees realistic changes. Each pass over the
/// recording starts with reset(), i.e. one cold solve per 2000 steps, as at the start of a run.
template <typename Controller>
void runSteps(benchmark::State& state, Controller& controller) {
  const quad::model::Quadrotor plant(quad::model::QuadrotorParams{},
                                     quad::model::ActuatorModel::kIdeal);
  std::vector<State> flight;
  State x = midFlight();
  for (int k = 0; k < 2000; ++k) {
    flight.push_back(x);
    x = plant.step(x, plant.actuate(controller.compute(x).u), 1e-3);
  }
  controller.reset();
  std::size_t k = 0;
  for (auto _ : state) {
    const auto out = controller.compute(flight[k]);
    benchmark::DoNotOptimize(out.u);
    if (++k == flight.size()) {
      k = 0;
      controller.reset();
    }
  }
}

void BM_ClassicSdreStep(benchmark::State& state) {
  quad::control::ClassicSdre c(quad::model::QuadrotorParams{}, weights(), {});
  runSteps(state, c);
}
BENCHMARK(BM_ClassicSdreStep);

void BM_ModifiedSdreStep(benchmark::State& state) {
  quad::control::ModifiedSdre c(quad::model::QuadrotorParams{}, weights(), {});
  runSteps(state, c);
}
BENCHMARK(BM_ModifiedSdreStep);

void BM_PlantRk4Step(benchmark::State& state) {
  const quad::model::Quadrotor plant(quad::model::QuadrotorParams{},
                                     quad::model::ActuatorModel::kRotor);
  State x = midFlight();
  const auto act = plant.actuate(quad::model::Input(5.0, 0.1, -0.1, 0.01));
  for (auto _ : state) {
    x = plant.step(x, act, 1e-6);
    benchmark::DoNotOptimize(x);
  }
}
BENCHMARK(BM_PlantRk4Step);

}  // namespace

BENCHMARK_MAIN();
