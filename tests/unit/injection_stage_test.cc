// The injection stage (services/runtime/injection_stage.h): delivery no earlier than the drawn
// release time, in release-time order, losses and overflows counted, nothing delivered after
// stop(). Timing is checked one way only (never early), which holds on any loaded machine.

#include "services/runtime/injection_stage.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

namespace quad::services {
namespace {

struct Sample {
  int index = 0;
  int64_t pushed_ns = 0;
};

/// Waits up to 10 s for `done`.
template <typename F>
bool eventually(F done) {
  for (int i = 0; i < 1000; ++i) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return done();
}

TEST(InjectionStage, DeliversEverySampleNoEarlierThanItsFixedDelay) {
  impair::ImpairmentConfig c;
  c.fixed_delay_ms = 3.0;
  std::mutex m;
  std::vector<int64_t> waited;
  std::vector<int> order;
  InjectionStage<Sample> stage(c, 1, 0, "test", [&](const Sample& s) {
    std::lock_guard<std::mutex> lock(m);
    waited.push_back(steadyNowNs() - s.pushed_ns);
    order.push_back(s.index);
  });
  for (int i = 0; i < 50; ++i) {
    stage.push({i, steadyNowNs()});
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  ASSERT_TRUE(eventually([&] { return stage.report().delivered == 50; }));
  stage.stop();
  const InjectionReport r = stage.report();
  EXPECT_EQ(r.samples, 50u);
  EXPECT_EQ(r.losses, 0u);
  EXPECT_EQ(r.reordered, 0u);
  EXPECT_GE(r.delay.min, 3'000'000);
  std::lock_guard<std::mutex> lock(m);
  for (int64_t w : waited) EXPECT_GE(w, 3'000'000);
  for (int i = 0; i < 50; ++i) EXPECT_EQ(order[static_cast<std::size_t>(i)], i);
}

TEST(InjectionStage, CountsLossesAndOverflowsAndDeliversNothingAfterStop) {
  impair::ImpairmentConfig c;
  c.fixed_delay_ms = 10000.0;  // nothing is released during the test
  c.loss.kind = impair::LossKind::kIndependent;
  c.loss.probability = 0.5;
  c.max_queue = 10;
  std::atomic<int> delivered{0};
  InjectionStage<Sample> stage(c, 3, 0, "test", [&](const Sample&) { ++delivered; });
  for (int i = 0; i < 1000; ++i) stage.push({i, 0});
  stage.stop();
  stage.push({1000, 0});  // ignored after stop
  const InjectionReport r = stage.report();
  EXPECT_EQ(r.samples, 1000u);
  EXPECT_EQ(r.pending, 10u);
  EXPECT_EQ(r.losses + r.overflows + r.pending, 1000u);
  EXPECT_NEAR(static_cast<double>(r.losses), 500.0, 80.0);  // 5 sigma
  EXPECT_EQ(delivered.load(), 0);
}

TEST(InjectionStage, JitteredSamplesAreReorderedOnlyWhenOrderedByReleaseTime) {
  for (const impair::Ordering ordering :
       {impair::Ordering::kReleaseTime, impair::Ordering::kFifo}) {
    impair::ImpairmentConfig c;
    c.jitter.kind = impair::JitterKind::kUniform;
    c.jitter.uniform_width_ms = 20.0;
    c.ordering = ordering;
    std::mutex m;
    std::vector<int> order;
    InjectionStage<Sample> stage(c, 5, 0, "test", [&](const Sample& s) {
      std::lock_guard<std::mutex> lock(m);
      order.push_back(s.index);
    });
    for (int i = 0; i < 100; ++i) stage.push({i, 0});  // all at once: order is the draws'
    ASSERT_TRUE(eventually([&] { return stage.report().delivered == 100; }));
    stage.stop();
    std::lock_guard<std::mutex> lock(m);
    bool sorted = true;
    for (std::size_t i = 1; i < order.size(); ++i) sorted = sorted && order[i - 1] < order[i];
    if (ordering == impair::Ordering::kFifo) {
      EXPECT_TRUE(sorted);
      EXPECT_EQ(stage.report().reordered, 0u);
    } else {
      EXPECT_FALSE(sorted);
      EXPECT_GT(stage.report().reordered, 10u);
    }
  }
}

TEST(InjectionStage, SummaryNamesConfiguredAndMeasuredValues) {
  impair::ImpairmentConfig c;
  c.fixed_delay_ms = 2.0;
  c.jitter.kind = impair::JitterKind::kUniform;
  c.jitter.uniform_width_ms = 1.0;
  InjectionReport r;
  r.samples = 10;
  r.losses = 1;
  r.delay.p50 = 2'500'000;
  KeyValueSummary s;
  addInjectionSummary("control_to_plant", c, r, &s);
  EXPECT_NE(s.str().find("injected_direction=control_to_plant\n"), std::string::npos);
  EXPECT_NE(s.str().find("injected_configured=delay 2 ms + uniform [0, 1] ms; loss none; order "
                         "release_time; max_queue 4096\n"),
            std::string::npos)
      << s.str();
  EXPECT_NE(s.str().find("injected_configured_delay_p50_ms=2.500\n"), std::string::npos);
  EXPECT_NE(s.str().find("injected_delay_p50_ms=2.500\n"), std::string::npos);
  EXPECT_NE(s.str().find("injected_loss_rate=0.1000\n"), std::string::npos);
}

}  // namespace
}  // namespace quad::services
