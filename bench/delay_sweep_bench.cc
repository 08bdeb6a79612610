// The offline delay sweep of a latency campaign (issue 11): the three weight sets of eq. (81) x
// both laws x 50 control delays (d = 0, 2, ..., 98 periods at 1 kHz), 5 s of the deterministic
// delayed loop each (common/sim/delay_margin.h's runDelayed, the paper's initial state, the
// plant's default envelope). One iteration is the whole sweep of 300 runs; target < 10 s.
// Figures: docs/benchmarks.md.
#include <benchmark/benchmark.h>

#include <array>
#include <memory>
#include <utility>

#include "common/control/sdre.h"
#include "common/sim/delay_margin.h"

namespace {

using namespace quad;

control::SdreWeights weights(double q, double r) {
  control::SdreWeights w;
  w.q = q * Eigen::Matrix<double, 6, 6>::Identity();
  w.r = r * Eigen::Matrix3d::Identity();
  return w;
}

void BM_DelaySweep300Runs(benchmark::State& state) {
  const model::QuadrotorParams p;
  const model::Quadrotor plant(p, model::ActuatorModel::kIdeal);
  std::vector<std::unique_ptr<control::Controller>> laws;
  for (const auto& [q, r] : {std::pair{1.0, 100.0}, {1.0, 1.0}, {100.0, 1.0}}) {
    laws.push_back(
        std::make_unique<control::ClassicSdre>(p, weights(q, r), control::AltitudeConfig{}));
    laws.push_back(
        std::make_unique<control::ModifiedSdre>(p, weights(q, r), control::AltitudeConfig{}));
  }
  sim::DelayScenario scenario;  // eq. (82), 1 ms, 5000 steps
  long converging = 0, runs = 0;
  for (auto _ : state) {
    converging = 0;
    runs = 0;
    for (auto& law : laws) {
      for (long d = 0; d < 100; d += 2) {
        const sim::Convergence c = sim::runDelayed(plant, *law, scenario, d);
        converging += c.converging ? 1 : 0;
        ++runs;
        benchmark::DoNotOptimize(c.final_attitude_norm);
      }
    }
  }
  state.counters["runs"] = static_cast<double>(runs);
  state.counters["converging"] = static_cast<double>(converging);
}
BENCHMARK(BM_DelaySweep300Runs)->Unit(benchmark::kSecond)->Iterations(1)->Repetitions(3);

}  // namespace

BENCHMARK_MAIN();
