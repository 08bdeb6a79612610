// Injected latency, jitter and loss over real processes and real Fast DDS: the plant's and the
// monitor's measured loop latency follow the configured injection (docs/architecture.md, Latency
// injection). Each test uses its own DDS domain id (160-169) and every wait is bounded.
//
// The delay tests fly at 200 Hz: the 5 ms period leaves room for the injected 2-3 ms, so every
// control is still on time and the loop flies as it would over such a link; at 1 kHz the same
// delay makes every control late. Bounds (docs/testing.md): a measured quantile lies within
// [configured - 0.2 ms, configured + 2 ms]; the lower side is the sampling error of ~600
// samples (below 0.05 ms) with margin, the upper side is the loop's own latency and the release
// threads' wake-up lateness on a loaded 2-core machine or under AddressSanitizer.

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "process_util.h"
#include "summary_util.h"

namespace {

using quad::testing::ChildProcess;
using quad::testing::parseKeyValues;
using quad::testing::readFile;
using namespace std::chrono_literals;
using quad::testing::KeyValues;
using quad::testing::number;

constexpr double kBelowMs = 0.2;  // sampling error allowance [ms]
constexpr double kAboveMs = 2.0;  // loop's own latency + release lateness allowance [ms]
// p99 of ~600 samples is their 6th largest: one host stall of this VM (up to ~30 ms, see
// docs/benchmarks.md) can delay that many releases, so the tail gets a wider allowance [ms].
constexpr double kAboveTailMs = 10.0;

class InjectionTest : public ::testing::Test {
 protected:
  void run(int domain, const std::string& config_text, bool with_monitor) {
    dir_ = quad::testing::makeTempDir("quad_injection_");
    config_ = dir_ + "/system.pb.txt";
    std::ofstream(config_) << config_text;
    domain_ = domain;
    if (with_monitor) start(&monitor_, QUAD_MONITOR_BIN, "monitor", {"--log", dir_ + "/run.qlog"});
    start(&controller_, QUAD_CONTROLLER_BIN, "controller");
    start(&plant_, QUAD_PLANT_BIN, "plant");
    ASSERT_EQ(plant_.waitFor(120s), std::optional<int>(0)) << diagnostics();
    std::this_thread::sleep_for(500ms);  // the last plant report reaches the monitor
    controller_.signal(SIGINT);
    ASSERT_EQ(controller_.waitFor(30s), std::optional<int>(0)) << diagnostics();
    if (with_monitor) {
      monitor_.signal(SIGINT);
      ASSERT_EQ(monitor_.waitFor(30s), std::optional<int>(0)) << diagnostics();
      mon_ = parseKeyValues(file("monitor.out"));
    }
    plant_kv_ = parseKeyValues(file("plant.out"));
    ctl_ = parseKeyValues(file("controller.out"));
  }
  void TearDown() override {
    if (dir_.empty()) return;
    if (HasFailure()) {
      std::printf("outputs kept in %s\n", dir_.c_str());
      return;
    }
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  void start(ChildProcess* p, const char* bin, const std::string& tag,
             const std::vector<std::string>& extra = {}) {
    std::vector<std::string> argv = {
        bin,          "--config",        config_, "--domain", std::to_string(domain_),
        "--profiles", QUAD_PROFILES_FILE};
    for (const auto& a : extra) argv.push_back(a);
    p->start(argv, {}, dir_ + "/" + tag + ".out", dir_ + "/" + tag + ".err");
  }
  std::string file(const std::string& name) const { return readFile(dir_ + "/" + name); }
  std::string diagnostics() const {
    return "\n--- plant.out\n" + file("plant.out") + "\n--- plant.err\n" + file("plant.err") +
           "\n--- controller.out\n" + file("controller.out") + "\n--- controller.err\n" +
           file("controller.err") + "\n--- monitor.err\n" + file("monitor.err");
  }
  /// `measured` within [configured - kBelowMs, configured + above_ms] [ms].
  void expectFollows(double measured_ms, double configured_ms, const std::string& what,
                     double above_ms = kAboveMs) {
    EXPECT_GE(measured_ms, configured_ms - kBelowMs) << what << diagnostics();
    EXPECT_LE(measured_ms, configured_ms + above_ms) << what << diagnostics();
  }

  int domain_ = 0;
  std::string dir_, config_;
  ChildProcess monitor_, controller_, plant_;
  KeyValues plant_kv_, ctl_, mon_;
};

// GIVEN a fixed 1 ms on each direction (2 ms in the loop) at 200 Hz WHEN the system flies 3 s
// THEN the plant's and the monitor's loop latency p50 lie in [2 ms, 2 ms + 2 ms], each injecting
// service reports its injected delay (p50 in [1 ms, 1 ms + 2 ms]), every control is on time and
// the monitor reports the configured injection.
TEST_F(InjectionTest, FixedDelayOnBothDirectionsAddsToTheLoopLatency) {
  run(160,
      "loop { rate_hz: 200 }\n"
      "plant { duration_s: 3 }\n"
      "injection { state_to_controller { delay_ms: 1 } control_to_plant { delay_ms: 1 } }\n",
      /*with_monitor=*/true);
  if (HasFatalFailure()) return;
  expectFollows(number(plant_kv_, "loop_latency_p50_us") * 1e-3, 2.0, "plant loop latency p50");
  expectFollows(number(mon_, "loop_latency_p50_us_classic") * 1e-3, 2.0,
                "monitor loop latency p50");
  EXPECT_GE(number(plant_kv_, "loop_latency_max_us") * 1e-3, 2.0);
  for (const KeyValues* kv : {&plant_kv_, &ctl_}) {
    EXPECT_EQ(number(*kv, "injected_configured_delay_p50_ms"), 1.0);
    expectFollows(number(*kv, "injected_delay_p50_ms"), 1.0, "injected delay p50");
    EXPECT_GE(number(*kv, "injected_delay_p50_ms"), 1.0);  // never released early
    EXPECT_EQ(number(*kv, "injected_losses"), 0);
    EXPECT_EQ(number(*kv, "injected_overflows"), 0);
    EXPECT_EQ(number(*kv, "injected_reordered"), 0);
    EXPECT_GE(number(*kv, "injected_samples"), 600);
  }
  EXPECT_EQ(plant_kv_.at("injected_direction"), "control_to_plant");
  EXPECT_EQ(ctl_.at("injected_direction"), "state_to_controller");
  // 600 cycles with a 5 ms period and 3 ms of slack: host stalls of the VM and late timer
  // wake-ups of the release threads may make some controls late (521 of 600 on time in the
  // worst run seen, with a build beside it).
  EXPECT_GE(number(plant_kv_, "controls_on_time"), 480) << diagnostics();
  EXPECT_EQ(mon_.at("injection_control_to_plant"),
            "delay 1 ms; loss none; order release_time; max_queue 4096");
  EXPECT_EQ(number(mon_, "injection_state_to_controller_delay_p50_ms"), 1.0);
}

// GIVEN delay 1 ms + uniform jitter [0, 2] ms on the controls at 200 Hz (configured p10 1.2 ms,
// p50 2 ms, p90 2.8 ms) WHEN the system flies 3 s THEN the measured injected delay and the loop
// latency follow those quantiles (within [-0.2 ms, +2 ms]; the loop latency's p99 at least the
// configured p99 - 0.2 ms).
TEST_F(InjectionTest, UniformJitterQuantilesShowInTheLoopLatency) {
  run(161,
      "loop { rate_hz: 200 }\n"
      "plant { duration_s: 3 }\n"
      "injection { seed: 4 control_to_plant { delay_ms: 1 jitter { uniform { width_ms: 2 } } } }\n",
      /*with_monitor=*/false);
  if (HasFatalFailure()) return;
  EXPECT_EQ(number(plant_kv_, "injected_configured_delay_p50_ms"), 2.0);
  EXPECT_NEAR(number(plant_kv_, "injected_configured_delay_p90_ms"), 2.8, 1e-9);
  expectFollows(number(plant_kv_, "injected_delay_p50_ms"), 2.0, "injected p50");
  expectFollows(number(plant_kv_, "injected_delay_p90_ms"), 2.8, "injected p90");
  expectFollows(number(plant_kv_, "injected_delay_p99_ms"), 2.98, "injected p99", kAboveTailMs);
  expectFollows(number(plant_kv_, "loop_latency_p50_us") * 1e-3, 2.0, "loop latency p50");
  EXPECT_GE(number(plant_kv_, "loop_latency_p99_us") * 1e-3, 2.98 - kBelowMs);
  EXPECT_EQ(ctl_.count("injected_direction"), 0u);  // no stage in the controller
}

// GIVEN independent loss 0.1 on the states and Gilbert-Elliott loss (G->B 0.01, B->G 0.25: rate
// 0.0385, bursts of 4) on the controls at 1 kHz WHEN the system flies 4 s THEN each injecting
// service's loss rate is within 0.03 of the configured one (6 and 3.6 sigma of the sampling
// error of ~4000 samples; the draws are seeded, so the pattern is fixed and only the number of
// samples varies from run to run), every state not lost reached the control path, and the plant
// counts every lost control as a cycle without an on-time control.
TEST_F(InjectionTest, LossRatesFollowTheConfiguredModels) {
  run(162,
      "plant { duration_s: 4 failsafe_after_periods: 1000 }\n"
      "injection { seed: 7\n"
      "  state_to_controller { loss { independent { probability: 0.1 } } }\n"
      "  control_to_plant { loss { gilbert_elliott { p_good_to_bad: 0.01 p_bad_to_good: 0.25 } } "
      "}\n"
      "}\n",
      /*with_monitor=*/false);
  if (HasFatalFailure()) return;
  EXPECT_NEAR(number(ctl_, "injected_loss_rate"), 0.1, 0.03) << diagnostics();
  EXPECT_NEAR(number(plant_kv_, "injected_loss_rate"), 0.01 / 0.26, 0.03) << diagnostics();
  // Every state the stage delivered reached the control path (stepped, rejected, or dropped by
  // the admission of a writer beyond its rate after a stall).
  EXPECT_EQ(number(ctl_, "states_received") + number(ctl_, "states_flood_dropped"),
            number(ctl_, "injected_samples") - number(ctl_, "injected_losses") -
                number(ctl_, "injected_overflows") - number(ctl_, "injected_pending"));
  // A lost control is a cycle without its on-time answer, except the answers to state 0 while
  // the plant waits for its first control (resent every 10 ms; a burst of a few lost there).
  EXPECT_GE(number(plant_kv_, "controls_missing") + 20, number(plant_kv_, "injected_losses"));
  EXPECT_GE(number(plant_kv_, "injected_samples"), 3000);
}

}  // namespace
