// A real-time link whose round trip exceeds a loop period, over real processes and real Fast
// DDS: with plant.max_control_age_periods the plant applies the late controls (zero-order hold
// of the newest answer) and flies; without it every control is late and the plant hovers in the
// failsafe (docs/architecture.md, Latency injection). Domains 190-191; every wait is bounded.
//
// 1 kHz, Q = I6, R = I3 (the defaults; delay margin 41 periods, docs/model_and_control.md), a
// fixed 3 ms on the controls. failsafe_after_periods is 50 instead of 20 so that one host stall
// of the 2-core VM (up to ~30 ms, docs/benchmarks.md) does not count as a failsafe entry; a run
// with every control late still enters it after 50 ms.

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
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

using Row = quad::testing::TrajectoryCsvRow;

class LateControlTest : public ::testing::Test {
 protected:
  void run(int domain, const std::string& config_text) {
    dir_ = quad::testing::makeTempDir("quad_late_control_");
    const std::string config = dir_ + "/system.pb.txt";
    std::ofstream(config) << config_text;
    const auto start = [&](ChildProcess* p, const char* bin, const std::string& tag,
                           std::vector<std::string> extra) {
      std::vector<std::string> argv = {
          bin,          "--config",        config, "--domain", std::to_string(domain),
          "--profiles", QUAD_PROFILES_FILE};
      argv.insert(argv.end(), extra.begin(), extra.end());
      p->start(argv, {}, dir_ + "/" + tag + ".out", dir_ + "/" + tag + ".err");
    };
    start(&controller_, QUAD_CONTROLLER_BIN, "controller", {});
    start(&plant_, QUAD_PLANT_BIN, "plant", {"--trajectory", dir_ + "/trajectory.csv"});
    ASSERT_EQ(plant_.waitFor(60s), std::optional<int>(0)) << diagnostics();
    controller_.signal(SIGINT);
    ASSERT_EQ(controller_.waitFor(30s), std::optional<int>(0)) << diagnostics();
    plant_kv_ = parseKeyValues(readFile(dir_ + "/plant.out"));
    rows_ = quad::testing::readTrajectoryCsv(dir_ + "/trajectory.csv");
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
  std::string diagnostics() const {
    return "\n--- plant.out\n" + readFile(dir_ + "/plant.out") + "\n--- plant.err\n" +
           readFile(dir_ + "/plant.err") + "\n--- controller.err\n" +
           readFile(dir_ + "/controller.err");
  }

  std::string dir_;
  ChildProcess controller_, plant_;
  KeyValues plant_kv_;
  std::vector<Row> rows_;
};

// GIVEN 3 ms injected on the controls at 1 kHz (every control arrives 3-4 periods after its
// state) and max_control_age_periods 20 WHEN the system flies 3 s THEN the plant never enters the
// failsafe, applies most controls late, its rows answer states 3-5 periods back in the median,
// and the attitude converges.
TEST_F(LateControlTest, ADelayAboveAPeriodIsFlownWithLateControls) {
  run(190,
      "plant { duration_s: 3 max_control_age_periods: 20 failsafe_after_periods: 50 }\n"
      "injection { control_to_plant { delay_ms: 3 } }\n");
  if (HasFatalFailure()) return;
  EXPECT_EQ(number(plant_kv_, "max_control_age_periods"), 20);
  EXPECT_EQ(number(plant_kv_, "failsafe_entries"), 0) << diagnostics();
  // 3000 cycles. On a loaded machine the release thread delivers controls in bursts (two in one
  // cycle: the older is replaced and counted late, and the cycle before has none), and a plant
  // that overruns (falls behind its schedule) receives some controls on time (1960 applied late,
  // 27 on time, 64 overruns in the worst run seen, with a sanitizer build beside it).
  EXPECT_GE(number(plant_kv_, "controls_applied_late"), 1000) << diagnostics();
  EXPECT_GT(number(plant_kv_, "controls_applied_late"), 4 * number(plant_kv_, "controls_on_time"));

  ASSERT_EQ(rows_.size(), 3001u);
  std::vector<long> lag;
  for (const Row& r : rows_) {
    EXPECT_EQ(r.failsafe, 0) << "row " << r.seq;
    if (r.answered_seq >= 0 && r.seq >= 10) lag.push_back(r.seq - r.answered_seq);
  }
  ASSERT_GE(lag.size(), 2900u);
  std::nth_element(lag.begin(), lag.begin() + lag.size() / 2, lag.end());
  const long median_lag = lag[lag.size() / 2];
  EXPECT_GE(median_lag, 3) << diagnostics();
  EXPECT_LE(median_lag, 5) << diagnostics();
  // The attitude converges (Q = I decays with a time constant of about 1 s: 7 % of ||x_I(0)||
  // is left after 3 s): below 10 % of ||x_I(0)|| at the end, and still shrinking (the peak over
  // the last quarter below that of the third, sim::classifyConvergence's test).
  const double initial = rows_.front().attitudeNorm();
  EXPECT_LT(rows_.back().attitudeNorm(), 0.1 * initial) << diagnostics();
  const auto peak = [&](std::size_t from, std::size_t to) {
    double m = 0.0;
    for (std::size_t k = from; k < to; ++k) m = std::max(m, rows_[k].attitudeNorm());
    return m;
  };
  EXPECT_LT(peak(2250, 3001), peak(1500, 2250));
  // The summary's norm is Eigen's (its own summation order), the row's a plain sum of squares of
  // the CSV's digits: equal to rounding.
  EXPECT_NEAR(number(plant_kv_, "final_attitude_norm"), rows_.back().attitudeNorm(),
              1e-12 * rows_.back().attitudeNorm());
}

// GIVEN the same link with max_control_age_periods 0 (the default) WHEN the system flies 1 s
// THEN the controls are late and the plant enters the failsafe. (A plant that overruns on a
// loaded machine gets some controls on time, which may end the failsafe again: 861 late, 136 on
// time, 346 overruns in the worst run seen, failsafe entered once.)
TEST_F(LateControlTest, WithoutAMaxAgeTheSameLinkEntersTheFailsafe) {
  run(191,
      "plant { duration_s: 1 failsafe_after_periods: 50 }\n"
      "injection { control_to_plant { delay_ms: 3 } }\n");
  if (HasFatalFailure()) return;
  EXPECT_GE(number(plant_kv_, "failsafe_entries"), 1) << diagnostics();
  EXPECT_EQ(number(plant_kv_, "controls_applied_late"), 0);
  EXPECT_GE(number(plant_kv_, "controls_late"), 500);
  EXPECT_GE(number(plant_kv_, "failsafe_cycles"), 1);
}

}  // namespace
