// The latency lab's real-time run library (services/lab/realtime) over real processes and real
// Fast DDS: one short case flown by runRealtime, its figures against the configured injection,
// the trajectory against the run's length, and the errors it reports. Domains 194-195; every
// wait is bounded (RealtimeRunSpec::timeout_s).

#include "services/lab/realtime/realtime_run.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "common/config/config_error.h"
#include "process_util.h"
#include "services/lab/realtime/realtime_margin.h"

namespace quad::lab {
namespace {

std::string binDir() {
  return std::filesystem::path(QUAD_PLANT_BIN).parent_path().parent_path();
}

RealtimeRunSpec spec(const std::string& dir, int domain, const std::string& config) {
  RealtimeRunSpec s;
  s.system_config_text = config;
  s.domain_id = domain;
  s.bin_dir = binDir();
  s.profiles = QUAD_PROFILES_FILE;
  s.work_dir = dir;
  s.timeout_s = 60;
  return s;
}

template <typename E>
std::string errorOf(const RealtimeRunSpec& s) {
  try {
    runRealtime(s);
  } catch (const E& e) {
    return e.what();
  }
  return "<no error>";
}

// GIVEN 1 s at 200 Hz (a 5 ms period, which a loaded machine still holds), Q = I, R = I, 12 ms
// on the controls (2.4 periods) and max_control_age_periods 10 WHEN runRealtime flies it THEN
// both processes exit 0, the trajectory has steps + 1 rows at t = k dt, the figures follow the
// injection (loop latency and measured delay p50 within [12 - 0.2, 12 + 2] ms, the inputs 2
// periods old in the median), no failsafe, and the run converges.
TEST(RealtimeRun, AShortDelayedRunGivesSaneFiguresAndTheWholeTrajectory) {
  quad::testing::ScopedTempDir dir("quad_realtime_run_");
  const RealtimeRunResult r = runRealtime(
      spec(dir.path() + "/run", 194,
           "loop { rate_hz: 200 }\n"
           "plant { duration_s: 1 max_control_age_periods: 10 failsafe_after_periods: 20 }\n"
           "injection { control_to_plant { delay_ms: 12 } }\n"));
  EXPECT_EQ(r.plant_exit, 0);
  EXPECT_EQ(r.controller_exit, 0);
  EXPECT_FALSE(r.terminal);
  EXPECT_EQ(r.steps, 200u);
  EXPECT_EQ(r.cycles, 200u);
  EXPECT_EQ(r.rate_hz, 200.0);
  ASSERT_EQ(r.trajectory.x.size(), 201u);
  ASSERT_EQ(r.trajectory.u_applied.size(), 201u);
  ASSERT_EQ(r.trajectory.answered.size(), 201u);
  for (std::size_t k = 0; k < r.trajectory.t.size(); ++k) {
    ASSERT_NEAR(r.trajectory.t[k], 5e-3 * static_cast<double>(k), 1e-12) << "row " << k;
  }
  EXPECT_EQ(r.trajectory.x.front(), model::paperInitialState());
  EXPECT_EQ(r.trajectory.u_applied[100], r.trajectory.u[100]);  // ideal actuator, no clamp here
  EXPECT_FALSE(r.trajectory.left_envelope);

  EXPECT_TRUE(r.injected);
  EXPECT_EQ(r.injected_configured_p50_ms, 12.0);
  EXPECT_EQ(r.injected_configured_p99_ms, 12.0);
  EXPECT_GE(r.injected_measured_p50_ms, 12.0);
  EXPECT_LE(r.injected_measured_p50_ms, 14.0);
  EXPECT_GE(r.loop_latency_p50_ms, 11.8);
  EXPECT_LE(r.loop_latency_p50_ms, 14.0);
  EXPECT_GE(r.loop_latency_p99_ms, r.loop_latency_p50_ms);
  EXPECT_GE(r.loop_latency_max_ms, r.loop_latency_p99_ms);
  EXPECT_EQ(r.answer_lag_p50_periods, 2.0);
  EXPECT_GE(r.answer_lag_max_periods, r.answer_lag_p50_periods);
  EXPECT_EQ(r.max_control_age_periods, 10u);
  EXPECT_EQ(r.failsafe_entries, 0u);
  // 200 cycles, the first 2 before the first late answer; a late release may bunch two
  // answers into one cycle (the older then counts late).
  EXPECT_GE(r.controls_applied_late, 150u);
  // State 0's before the loop starts, and the odd one a plant that overran more than a period
  // (a host stall) catches on time.
  EXPECT_GT(r.controls_applied_late, 10 * r.controls_on_time);
  EXPECT_EQ(r.final_attitude_norm, r.trajectory.x.back().segment<6>(6).norm());
  EXPECT_LT(r.final_attitude_norm, r.trajectory.x.front().segment<6>(6).norm());
  EXPECT_EQ(r.plant_summary.at("mode"), "realtime");
  EXPECT_GE(std::stod(r.controller_summary.at("states_received")), 200.0);
  EXPECT_GT(r.wall_time_s, 1.0);
  for (const char* f : {"system.pb.txt", "trajectory.csv", "plant.out", "plant.log",
                        "controller.out", "controller.log"}) {
    EXPECT_TRUE(std::filesystem::exists(dir.path() + "/run/" + f)) << f;
  }
  const RealtimeMarginRun verdict = classifyRealtimeRun(r, 12.0);
  EXPECT_TRUE(verdict.converging);
  EXPECT_LT(verdict.peak_last_quarter, verdict.peak_third_quarter);
}

// GIVEN Q = 100 I, R = I (delay margin 4 periods) and 30 ms on the controls (still well over 4
// periods when a loaded machine makes the plant overrun and fall behind) WHEN runRealtime flies
// it THEN the plant ends in its terminal safe state (exit 3): a result, not an error, whose
// trajectory stops at the last valid state and which the margin counts as not converging.
TEST(RealtimeRun, ADivergingRunEndsInTheTerminalSafeStateAndDoesNotConverge) {
  quad::testing::ScopedTempDir dir("quad_realtime_run_");
  const RealtimeRunResult r = runRealtime(
      spec(dir.path(), 195,
           "plant { duration_s: 3 max_control_age_periods: 100 failsafe_after_periods: 150 }\n"
           "controller { weights { q_diag: 100 r_diag: 1 } }\n"
           "injection { control_to_plant { delay_ms: 30 } }\n"));
  EXPECT_EQ(r.plant_exit, 3);
  EXPECT_TRUE(r.terminal);
  EXPECT_TRUE(r.trajectory.left_envelope);
  EXPECT_LT(r.trajectory.x.size(), 3001u);
  EXPECT_EQ(r.plant_summary.at("terminal"), "state_envelope");
  EXPECT_FALSE(classifyRealtimeRun(r, 30.0).converging);
}

// GIVEN a run of 5 s WHEN timeout_s is 1 s THEN runRealtime stops both processes and says so.
TEST(RealtimeRun, ARunBeyondItsTimeoutIsStoppedAndReported) {
  quad::testing::ScopedTempDir dir("quad_realtime_run_");
  RealtimeRunSpec s = spec(dir.path(), 195, "plant { duration_s: 5 }\n");
  s.timeout_s = 1.0;
  const auto start = std::chrono::steady_clock::now();
  const std::string err = errorOf<std::runtime_error>(s);
  EXPECT_NE(err.find("quad_plant did not finish within timeout_s = 1"), std::string::npos) << err;
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
}

// GIVEN a QoS profiles file that does not exist WHEN runRealtime starts the services THEN the
// plant refuses it (exit 2) and the error names its status, its log's reason and the
// controller's status and log.
TEST(RealtimeRun, AServiceThatRefusesToStartIsReportedWithItsLog) {
  quad::testing::ScopedTempDir dir("quad_realtime_run_");
  RealtimeRunSpec s = spec(dir.path(), 195, "plant { duration_s: 1 }\n");
  s.profiles = dir.path() + "/missing_qos.xml";
  const std::string err = errorOf<std::runtime_error>(s);
  EXPECT_NE(err.find("quad_plant exited with status 2"), std::string::npos) << err;
  EXPECT_NE(err.find("quad_controller exited with status "), std::string::npos) << err;
  EXPECT_NE(err.find("missing_qos.xml"), std::string::npos) << err;
}

TEST(RealtimeRun, RefusesABadSpecOrConfigBeforeStartingAnything) {
  quad::testing::ScopedTempDir dir("quad_realtime_run_");
  RealtimeRunSpec s = spec(dir.path(), 195, "plant { duration_s: -1 }\n");
  EXPECT_NE(errorOf<config::ConfigError>(s).find("plant.duration_s = -1"), std::string::npos);
  s.system_config_text = "plant { mode: PLANT_LOCKSTEP }\n";
  EXPECT_NE(errorOf<std::invalid_argument>(s).find("PLANT_REALTIME"), std::string::npos);
  s.system_config_text = "plant { duration_s: 0 }\n";
  EXPECT_NE(errorOf<std::invalid_argument>(s).find("bounded"), std::string::npos);
  s.system_config_text = "plant { duration_s: 1 }\n";
  s.bin_dir = dir.path() + "/nowhere";
  EXPECT_NE(errorOf<std::runtime_error>(s).find("nowhere/controller/quad_controller: not an "
                                                "executable file"),
            std::string::npos);
  s.bin_dir = binDir();
  s.domain_id = 233;
  EXPECT_NE(errorOf<std::invalid_argument>(s).find("domain_id = 233"), std::string::npos);
  s.domain_id = 195;
  s.timeout_s = 0;
  EXPECT_NE(errorOf<std::invalid_argument>(s).find("timeout_s"), std::string::npos);
}

TEST(RealtimeRun, TrajectoryParserNamesTheBadLine) {
  const model::Quadrotor plant(model::QuadrotorParams{}, model::ActuatorModel::kIdeal);
  std::string header = "seq,t";
  for (int i = 1; i <= 12; ++i) header += ",x" + std::to_string(i);
  header += ",u1,u2,u3,u4,answered_seq,controller,failsafe\n";
  const std::string row0 = "0,0,1,0,0,0,0,0,0.5,0,0,0,0,0,4.9,0,0,0,0,classic,0\n";
  const sim::Trajectory t = parseTrajectoryCsv(header + row0, plant, "t.csv");
  ASSERT_EQ(t.x.size(), 1u);
  EXPECT_EQ(t.x[0](0), 1.0);
  EXPECT_EQ(t.x[0](6), 0.5);
  EXPECT_EQ(t.u[0](0), 4.9);
  EXPECT_EQ(t.answered[0], 0);
  const auto error = [&](const std::string& text) {
    try {
      parseTrajectoryCsv(text, plant, "t.csv");
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("<no error>");
  };
  EXPECT_NE(error("seq,t\n").find("t.csv:1: expected the header"), std::string::npos);
  EXPECT_NE(error(header + "0,0,1\n").find("t.csv:2: a row has 21 fields, this one 3"),
            std::string::npos);
  EXPECT_NE(error(header + row0 + "1,0.001,nan,0,0,0,0,0,0.5,0,0,0,0,0,4.9,0,0,0,0,classic,0\n")
                .find("t.csv:3: field 3 = 'nan': not a finite number"),
            std::string::npos);
  EXPECT_NE(error(header + row0 + row0).find("t.csv:3: seq 0: expected 1"), std::string::npos);
}

TEST(RealtimeMargin, TheDelayedConfigSetsTheDelayTheMaxAgeAndAFailsafeBeyondIt) {
  const std::string text = delayedConfigText(
      "plant { duration_s: 2 failsafe_after_periods: 20 }\n"
      "injection { control_to_plant { jitter { uniform { width_ms: 1 } } } }\n",
      7.5, 40);
  const config::SystemConfig cfg = config::parseSystemConfig(text, "delayed");
  ASSERT_TRUE(cfg.injection.control_to_plant.has_value());
  EXPECT_EQ(cfg.plant.max_control_age_periods, 40);
  EXPECT_EQ(cfg.plant.failsafe_after_periods, 90u);
  EXPECT_EQ(cfg.plant.duration_s, 2.0);
  EXPECT_NE(text.find("delay_ms: 7.5"), std::string::npos) << text;
  EXPECT_NE(text.find("width_ms: 1"), std::string::npos) << text;  // other fields kept
}

}  // namespace
}  // namespace quad::lab
