// Per-sample cost of the injection draws and the delay line (common/impair), the work an
// injection stage adds to the receiving thread for each sample (docs/benchmarks.md, Latency
// injection). Run: build/bench/injection_bench.

#include <benchmark/benchmark.h>

#include <cstdint>

#include "common/impair/delay_line.h"
#include "common/impair/impairment.h"

namespace {

using quad::impair::ImpairmentConfig;

ImpairmentConfig config(int kind) {
  ImpairmentConfig c;
  c.fixed_delay_ms = 2.0;
  switch (kind) {
    case 1:
      c.jitter.kind = quad::impair::JitterKind::kUniform;
      c.jitter.uniform_width_ms = 1.0;
      break;
    case 2:
      c.jitter.kind = quad::impair::JitterKind::kNormal;
      c.jitter.normal_stddev_ms = 1.0;
      break;
    case 3:
      c.jitter.kind = quad::impair::JitterKind::kSpikes;
      c.jitter.spike_probability = 0.01;
      c.jitter.spike_min_ms = 5.0;
      c.jitter.spike_max_ms = 100.0;
      break;
    default: break;
  }
  c.loss.kind = quad::impair::LossKind::kGilbertElliott;
  c.loss.p_good_to_bad = 0.01;
  c.loss.p_bad_to_good = 0.25;
  return c;
}

// One sample's fate: Gilbert-Elliott loss plus the delay of arg 0 fixed, 1 uniform, 2 normal,
// 3 spikes.
void BM_ImpairmentNext(benchmark::State& state) {
  quad::impair::Impairment imp(config(static_cast<int>(state.range(0))), 1, 0);
  int64_t t = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(imp.next(t));
    t += 1'000'000;
  }
}
BENCHMARK(BM_ImpairmentNext)->DenseRange(0, 3);

// Push and pop of one sample (the size of a VehicleState with its SampleInfo) in a line holding
// arg samples.
struct Payload {
  unsigned char bytes[512];
};
void BM_DelayLinePushPop(benchmark::State& state) {
  const auto held = static_cast<std::size_t>(state.range(0));
  quad::impair::DelayLine<Payload> line(held + 1);
  Payload p{};
  int64_t t = 0;
  for (std::size_t i = 0; i < held; ++i) line.push(t++, p);
  for (auto _ : state) {
    line.push(t++, p);
    line.pop(&p);
    benchmark::DoNotOptimize(p);
  }
}
BENCHMARK(BM_DelayLinePushPop)->Arg(1)->Arg(10)->Arg(4096);

}  // namespace

BENCHMARK_MAIN();
