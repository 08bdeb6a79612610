#include "common/config/system_config.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include "config_test_util.h"

namespace {

using quad::config::ConfigError;
using quad::config::defaultSystemConfig;
using quad::config::loadSystemConfig;
using quad::config::parseSystemConfig;
using quad::config::PlantMode;
using quad::config::SystemConfig;
using quad::config::validateWeightDiagonals;
using quad::config::weightsFromDiagonals;
using quad::control::ControllerKind;
using namespace quad::config::test;  // NOLINT(google-build-using-namespace)
using Q6 = std::array<double, 6>;
using R3 = std::array<double, 3>;

const char* const kSource = "sys.pb.txt";

std::string examplePath() {
  return std::string(QUAD_SOURCE_DIR) + "/deploy/config/system.pb.txt";
}

/// The what() of the ConfigError that parsing text throws, or "<no error>".
std::string errorOf(const std::string& text) {
  return configErrorOf([&] { parseSystemConfig(text, kSource); });
}

/// Every documented default of system.proto.
void expectDefaults(const SystemConfig& cfg) {
  EXPECT_EQ(cfg.vehicle_id, 1u);

  expectDefaultParams(cfg.params);
  EXPECT_EQ(cfg.actuator, quad::model::ActuatorModel::kIdeal);

  EXPECT_EQ(cfg.loop.rate_hz, 1000.0);
  EXPECT_EQ(cfg.loop.dt_s, 1e-3);
  EXPECT_EQ(cfg.loop.deadline_periods, 5.0);
  EXPECT_DOUBLE_EQ(cfg.loop.deadline_s, 5e-3);

  EXPECT_EQ(cfg.plant.mode, PlantMode::kRealtime);
  EXPECT_EQ(cfg.plant.duration_s, 10.0);
  EXPECT_EQ(cfg.plant.steps, 10000);
  EXPECT_EQ(cfg.plant.x0, paperInitialState());  // eq. (82), bit for bit
  EXPECT_EQ(cfg.plant.failsafe_after_periods, 20u);
  EXPECT_EQ(cfg.plant.start_timeout_s, 30.0);
  EXPECT_EQ(cfg.plant.lockstep_timeout_s, 5.0);
  EXPECT_DOUBLE_EQ(cfg.plant.lockstep_resend_s, 0.05);
  EXPECT_FALSE(cfg.plant.lockstep_paced);
  EXPECT_DOUBLE_EQ(cfg.plant.report_period_s, 0.1);
  EXPECT_EQ(cfg.plant.state_envelope.max_abs_position_m, 1e6);
  EXPECT_EQ(cfg.plant.state_envelope.max_abs_velocity_mps, 1e3);
  EXPECT_EQ(cfg.plant.state_envelope.max_abs_angle_rad, 20.0);
  EXPECT_EQ(cfg.plant.state_envelope.max_abs_angular_rate_radps, 200.0);

  EXPECT_EQ(cfg.controller.initial, ControllerKind::kClassic);
  EXPECT_EQ(cfg.controller.weights.q, Matrix6d::Identity());
  EXPECT_EQ(cfg.controller.weights.r, Eigen::Matrix3d::Identity());
  EXPECT_EQ(cfg.controller.q_diag, (Q6{1, 1, 1, 1, 1, 1}));
  EXPECT_EQ(cfg.controller.r_diag, (R3{1, 1, 1}));
  expectDefaultAltitude(cfg.controller.altitude);
  EXPECT_DOUBLE_EQ(cfg.controller.status_period_s, 1.0);

  EXPECT_EQ(cfg.monitor.window_s, 1.0);
  EXPECT_EQ(cfg.monitor.every_nth_cycle, 10u);
  EXPECT_DOUBLE_EQ(cfg.monitor.flush_period_s, 0.2);
  EXPECT_EQ(cfg.monitor.transient_s, 1.0);
  EXPECT_EQ(cfg.monitor.max_vehicles, 8u);

  EXPECT_EQ(cfg.injection.seed, 1u);
  EXPECT_FALSE(cfg.injection.state_to_controller.has_value());
  EXPECT_FALSE(cfg.injection.control_to_plant.has_value());

  EXPECT_EQ(cfg.discovery.new_participants_per_s, 5.0);
  EXPECT_EQ(cfg.discovery.new_participant_burst, 20u);
  EXPECT_EQ(cfg.discovery.rate_limited_hold_s, 2.0);
}

// ---------------------------------------------------------------------------------------------
// Valid inputs

TEST(SystemConfig, EmptyTextGivesEveryDocumentedDefault) {
  // GIVEN no fields at all WHEN parsed THEN every block takes the defaults of system.proto.
  const SystemConfig cfg = parseSystemConfig("", kSource);
  expectDefaults(cfg);
  EXPECT_EQ(cfg.plant.loop_thread_priority, 0);  // normal scheduling unless asked
  EXPECT_EQ(cfg.controller.control_thread_priority, 0);
}

TEST(SystemConfig, DefaultSystemConfigEqualsParseOfEmptyText) {
  expectDefaults(defaultSystemConfig());
}

TEST(SystemConfig, ShippedExampleParsesToThePaperScenario) {
  // The example writes every default out explicitly, and flies the loop SCHED_FIFO with plant
  // and controller on one CPU (the deployment settings, docs/benchmarks.md, Participants that
  // come and go).
  const SystemConfig cfg = loadSystemConfig(examplePath());
  expectDefaults(cfg);
  EXPECT_EQ(cfg.plant.loop_thread_priority, 20);
  EXPECT_EQ(cfg.controller.control_thread_priority, 20);
  // Plant and controller of the one-host deployment share CPU 1 (docs/benchmarks.md).
  EXPECT_EQ(cfg.plant.cpu_affinity, std::vector<int>{1});
  EXPECT_EQ(cfg.controller.cpu_affinity, std::vector<int>{1});
}

TEST(SystemConfig, StepIsTheReciprocalOfTheRate) {
  for (const double rate : {1.0, 250.0, 400.0, 1000.0, 3000.0, 10000.0}) {
    SCOPED_TRACE(rate);
    const SystemConfig cfg =
        parseSystemConfig("loop { rate_hz: " + std::to_string(rate) +
                              " deadline_periods: 3 }\nplant { duration_s: 0 }",
                          kSource);
    EXPECT_EQ(cfg.loop.dt_s, 1.0 / rate);
    EXPECT_EQ(cfg.loop.deadline_s, 3.0 / rate);
  }
}

TEST(SystemConfig, StepsAreDurationTimesRate) {
  EXPECT_EQ(parseSystemConfig("loop { rate_hz: 250 } plant { duration_s: 2 }", kSource).plant.steps,
            500);
  // 0.3 * 10 = 3.0000000000000004 in double: within the rounding tolerance.
  EXPECT_EQ(
      parseSystemConfig("loop { rate_hz: 10 } plant { duration_s: 0.3 }", kSource).plant.steps, 3);
  // Largest documented run: 86400 s at 10 kHz still fits a long.
  EXPECT_EQ(
      parseSystemConfig("loop { rate_hz: 10000 } plant { duration_s: 86400 }", kSource).plant.steps,
      864000000L);
}

TEST(SystemConfig, ZeroDurationMeansUnbounded) {
  const SystemConfig cfg = parseSystemConfig("plant { duration_s: 0 }", kSource);
  EXPECT_EQ(cfg.plant.duration_s, 0.0);
  EXPECT_EQ(cfg.plant.steps, 0);
}

TEST(SystemConfig, EnumsAndFlagsAreMapped) {
  const SystemConfig cfg = parseSystemConfig(
      "actuator: ACTUATOR_ROTOR\n"
      "plant { mode: PLANT_LOCKSTEP lockstep_paced: true }\n"
      "controller { initial_controller: CONTROLLER_MODIFIED }\n",
      kSource);
  EXPECT_EQ(cfg.actuator, quad::model::ActuatorModel::kRotor);
  EXPECT_EQ(cfg.plant.mode, PlantMode::kLockstep);
  EXPECT_TRUE(cfg.plant.lockstep_paced);
  EXPECT_EQ(cfg.controller.initial, ControllerKind::kModified);
}

TEST(SystemConfig, MillisecondFieldsAreConvertedToSeconds) {
  const SystemConfig cfg = parseSystemConfig(
      "plant { lockstep_resend_ms: 20 report_period_ms: 300 }\n"
      "controller { status_period_ms: 250 }\n"
      "monitor { flush_period_ms: 10 }\n",
      kSource);
  EXPECT_DOUBLE_EQ(cfg.plant.lockstep_resend_s, 0.02);
  EXPECT_DOUBLE_EQ(cfg.plant.report_period_s, 0.3);
  EXPECT_DOUBLE_EQ(cfg.controller.status_period_s, 0.25);
  EXPECT_DOUBLE_EQ(cfg.monitor.flush_period_s, 0.01);
}

TEST(SystemConfig, ScalarWeightsFillTheDiagonals) {
  const SystemConfig cfg =
      parseSystemConfig("controller { weights { q_diag: 100 r_diag: 0.5 } }", kSource);
  EXPECT_EQ(cfg.controller.q_diag, (Q6{100, 100, 100, 100, 100, 100}));
  EXPECT_EQ(cfg.controller.r_diag, (R3{0.5, 0.5, 0.5}));
  EXPECT_EQ(cfg.controller.weights.q, 100.0 * Matrix6d::Identity());
  EXPECT_EQ(cfg.controller.weights.r, 0.5 * Eigen::Matrix3d::Identity());
}

TEST(SystemConfig, DiagonalWeightsAreUsedInOrder) {
  const SystemConfig cfg = parseSystemConfig(
      "controller { weights { name: \"diag_1\" q_diag: [1, 0, 3, 4, 5, 6] r_diag: [7, 8, 9] } }",
      kSource);
  EXPECT_EQ(cfg.controller.q_diag, (Q6{1, 0, 3, 4, 5, 6}));
  EXPECT_EQ(cfg.controller.r_diag, (R3{7, 8, 9}));
  Eigen::Matrix<double, 6, 1> q;
  q << 1, 0, 3, 4, 5, 6;
  const Matrix6d expected_q = q.asDiagonal();
  const Eigen::Matrix3d expected_r = Eigen::Vector3d(7, 8, 9).asDiagonal();
  EXPECT_EQ(cfg.controller.weights.q, expected_q);
  EXPECT_EQ(cfg.controller.weights.r, expected_r);
}

TEST(SystemConfig, ExplicitInitialStateIsUsedInOrder) {
  const SystemConfig cfg = parseSystemConfig(
      "plant { initial_state: [1, 2, 3, 4, 5, 6, 0.7, 0.8, 0.9, 1, 1.1, 1.2] }", kSource);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(cfg.plant.x0(i), i + 1.0);
  for (int i = 6; i < 12; ++i) EXPECT_DOUBLE_EQ(cfg.plant.x0(i), 0.1 * (i + 1));
}

TEST(SystemConfig, AcceptsBoundaryValues) {
  const SystemConfig lo = parseSystemConfig(
      "vehicle_id: 0\n"
      "loop { rate_hz: 1 deadline_periods: 1 }\n"
      "plant { duration_s: 0 failsafe_after_periods: 1 start_timeout_s: 1e-6 "
      "lockstep_timeout_s: 1e-6 lockstep_resend_ms: 1 report_period_ms: 10 "
      "loop_thread_priority: 0 initial_state: [-1000, -50, -1000, -50, -1000, -50, "
      "-3.141592653589793, -50, -3.141592653589793, -50, -3.141592653589793, -50] }\n"
      "controller { status_period_ms: 10 control_thread_priority: 0 "
      "max_swap_requests_per_s: 0.01 swap_request_burst: 1 }\n"
      "monitor { window_s: 0.1 every_nth_cycle: 1 flush_period_ms: 10 transient_s: 1e-6 "
      "max_vehicles: 1 }\n"
      "discovery { new_participants_per_s: 0.1 new_participant_burst: 1 "
      "rate_limited_hold_s: 0.5 }\n",
      kSource);
  EXPECT_EQ(lo.vehicle_id, 0u);
  const SystemConfig hi = parseSystemConfig(
      "vehicle_id: 2147483647\n"
      "loop { rate_hz: 10000 deadline_periods: 1000 }\n"
      "plant { duration_s: 86400 failsafe_after_periods: 100000 start_timeout_s: 3600 "
      "lockstep_timeout_s: 3600 lockstep_resend_ms: 10000 report_period_ms: 40 "
      "loop_thread_priority: 99 initial_state: [1000, 50, 1000, 50, 1000, 50, "
      "3.141592653589793, 50, 3.141592653589793, 50, 3.141592653589793, 50] }\n"
      "controller { status_period_ms: 60000 control_thread_priority: 99 "
      "max_swap_requests_per_s: 1000 swap_request_burst: 1000 }\n"
      "monitor { window_s: 3600 every_nth_cycle: 1000000 flush_period_ms: 500 transient_s: 60 "
      "max_vehicles: 64 }\n"
      "discovery { new_participants_per_s: 10000 new_participant_burst: 1000 "
      "rate_limited_hold_s: 3600 }\n",
      kSource);
  EXPECT_EQ(hi.vehicle_id, 2147483647u);
  EXPECT_EQ(hi.plant.failsafe_after_periods, 100000u);
  EXPECT_EQ(hi.plant.loop_thread_priority, 99);
  EXPECT_EQ(lo.monitor.max_vehicles, 1u);
  EXPECT_EQ(hi.monitor.max_vehicles, 64u);
  EXPECT_EQ(lo.discovery.new_participants_per_s, 0.1);
  EXPECT_EQ(lo.discovery.new_participant_burst, 1u);
  EXPECT_EQ(lo.discovery.rate_limited_hold_s, 0.5);
  EXPECT_EQ(hi.discovery.new_participants_per_s, 10000.0);
  EXPECT_EQ(hi.discovery.new_participant_burst, 1000u);
  EXPECT_EQ(hi.discovery.rate_limited_hold_s, 3600.0);
  EXPECT_EQ(hi.plant.x0(10), 3.141592653589793);
  EXPECT_EQ(hi.controller.control_thread_priority, 99);
  EXPECT_EQ(lo.controller.swap_request_burst, 1u);
  EXPECT_EQ(hi.controller.max_swap_requests_per_s, 1000.0);
  EXPECT_EQ(defaultSystemConfig().controller.test_clock_shift_ns, 0);
  EXPECT_EQ(parseSystemConfig("controller { test_clock_shift_ms: -86400000 }", kSource)
                .controller.test_clock_shift_ns,
            -86400000LL * 1000000LL);
  EXPECT_EQ(parseSystemConfig("controller { test_clock_shift_ms: 37.5 }", kSource)
                .controller.test_clock_shift_ns,
            37500000);
}

TEST(SystemConfig, OwnershipStrengthAndInstanceName) {
  const SystemConfig d = defaultSystemConfig();
  EXPECT_EQ(d.controller.ownership_strength, quad::config::kDefaultOwnershipStrength);
  EXPECT_EQ(d.controller.ownership_strength, 100u);
  EXPECT_TRUE(d.controller.instance_name.empty());  // the service picks <host>-<pid>
  const SystemConfig lo = parseSystemConfig(
      "controller { ownership_strength: 1 instance_name: 'a' }", kSource);
  EXPECT_EQ(lo.controller.ownership_strength, 1u);
  EXPECT_EQ(lo.controller.instance_name, "a");
  const SystemConfig hi = parseSystemConfig(
      "controller { ownership_strength: 1000000 "
      "instance_name: 'standby-2.rack_A-0123456789012345678901234567890' }",
      kSource);
  EXPECT_EQ(hi.controller.ownership_strength, 1000000u);
  EXPECT_EQ(hi.controller.instance_name.size(), quad::config::kMaxInstanceNameLength);
}

TEST(SystemConfig, CpuAffinityIsEmptyByDefaultAndTakenAscending) {
  const SystemConfig d = defaultSystemConfig();
  EXPECT_TRUE(d.plant.cpu_affinity.empty());  // every CPU available
  EXPECT_TRUE(d.controller.cpu_affinity.empty());
  const SystemConfig c = parseSystemConfig(
      "plant { cpu_affinity: [3, 0, 1023] }\ncontroller { cpu_affinity: 1 }", kSource);
  EXPECT_EQ(c.plant.cpu_affinity, (std::vector<int>{0, 3, 1023}));
  EXPECT_EQ(c.controller.cpu_affinity, (std::vector<int>{1}));
}

TEST(SystemConfig, RejectsACpuIdBeyondTheRangeOrListedTwice) {
  EXPECT_EQ(errorOf("plant { cpu_affinity: [1, 1024] }"),
            "sys.pb.txt: plant.cpu_affinity[1] = 1024: must be a CPU id in [0, 1023]");
  EXPECT_EQ(errorOf("controller { cpu_affinity: [1, 0, 1] }"),
            "sys.pb.txt: controller.cpu_affinity[2] = 1: listed twice (each CPU at most once)");
  EXPECT_TRUE(HasSubstr(errorOf("plant { cpu_affinity: -1 }"), "sys.pb.txt:1:"));
}

TEST(SystemConfig, DefaultInstanceNameIsValidAndNamesThisProcess) {
  const std::string name = quad::config::defaultInstanceName();
  EXPECT_EQ(quad::config::instanceNameError(name), "") << name;
  EXPECT_NE(name.find(std::to_string(static_cast<long>(getpid()))), std::string::npos) << name;
}

// ---------------------------------------------------------------------------------------------
// Validation: every message names the source, the field path, the value and the allowed range.

struct BadCase {
  std::string text;
  std::string expected;  // substring of what()
};

void expectAll(const std::vector<BadCase>& cases) {
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    EXPECT_TRUE(HasSubstr(errorOf(c.text), c.expected));
  }
}

TEST(SystemConfig, RejectsOutOfRangeTopLevelFieldsWithFieldPath) {
  EXPECT_EQ(errorOf("vehicle_id: 2147483648"),
            "sys.pb.txt: vehicle_id = 2147483648: must be in [0, 2147483647] (< 2^31)");
  expectAll({
      {"vehicle_id: 4294967295", "sys.pb.txt: vehicle_id = 4294967295: must be in [0, "},
      {"params { m: 0 }", "sys.pb.txt: params.m = 0: must be > 0 and finite"},
      {"params { jr: -1 }", "params.jr = -1: must be >= 0 and finite"},
      {"params { omega_min: 500 }", "params.omega_max = 400: must be > params.omega_min (= 500)"},
  });
}

TEST(SystemConfig, RejectsOutOfRangeLoopWithFieldPath) {
  expectAll({
      {"loop { rate_hz: 0.5 }", "sys.pb.txt: loop.rate_hz = 0.5: must be in [1, 10000]"},
      {"loop { rate_hz: 10001 }", "loop.rate_hz = 10001: must be in [1, 10000]"},
      {"loop { rate_hz: -1000 }", "loop.rate_hz = -1000: must be in [1, 10000]"},
      {"loop { deadline_periods: 0.5 }", "loop.deadline_periods = 0.5: must be in [1, 1000]"},
      {"loop { deadline_periods: 1001 }", "loop.deadline_periods = 1001: must be in [1, 1000]"},
  });
}

TEST(SystemConfig, RejectsOutOfRangePlantWithFieldPath) {
  expectAll({
      {"plant { duration_s: -1 }", "sys.pb.txt: plant.duration_s = -1: must be in [0, 86400]"},
      {"plant { duration_s: 86401 }", "plant.duration_s = 86401: must be in [0, 86400]"},
      {"plant { failsafe_after_periods: 0 }",
       "plant.failsafe_after_periods = 0: must be in [1, 100000]"},
      {"plant { failsafe_after_periods: 100001 }",
       "plant.failsafe_after_periods = 100001: must be in [1, 100000]"},
      {"plant { start_timeout_s: 0 }", "plant.start_timeout_s = 0: must be in (0, 3600]"},
      {"plant { start_timeout_s: 3601 }", "plant.start_timeout_s = 3601: must be in (0, 3600]"},
      {"plant { lockstep_timeout_s: -5 }", "plant.lockstep_timeout_s = -5: must be in (0, 3600]"},
      {"plant { lockstep_resend_ms: 0.5 }",
       "plant.lockstep_resend_ms = 0.5: must be in [1, 10000]"},
      {"plant { lockstep_resend_ms: 20000 }",
       "plant.lockstep_resend_ms = 20000: must be in [1, 10000]"},
      {"plant { report_period_ms: 5 }", "plant.report_period_ms = 5: must be in [10, 1000]"},
      {"plant { report_period_ms: 1001 }", "plant.report_period_ms = 1001: must be in [10, 1000]"},
      {"plant { initial_state: [0, 0, 0] }",
       "sys.pb.txt: plant.initial_state has 3 values: expected exactly 12"},
      {"plant { max_control_age_periods: 10001 }",
       "plant.max_control_age_periods = 10001: must be in [0, 10000]"},
      {"plant { mode: PLANT_LOCKSTEP max_control_age_periods: 3 }",
       "plant.max_control_age_periods = 3: late controls are applied only with plant.mode "
       "PLANT_REALTIME"},
  });
}

TEST(SystemConfig, MaxControlAgeIsTakenInRealTimeAndZeroByDefault) {
  EXPECT_EQ(parseSystemConfig("", kSource).plant.max_control_age_periods, 0);
  EXPECT_EQ(parseSystemConfig("plant { max_control_age_periods: 10000 }", kSource)
                .plant.max_control_age_periods,
            10000);
  EXPECT_EQ(parseSystemConfig("plant { mode: PLANT_LOCKSTEP max_control_age_periods: 0 }", kSource)
                .plant.max_control_age_periods,
            0);
}

TEST(SystemConfig, RejectsABadStateEnvelopeOrAnInitialStateOutsideIt) {
  expectAll({
      {"plant { state_envelope { max_abs_position_m: 0 } }",
       "sys.pb.txt: plant.state_envelope.max_abs_position_m = 0: must be in (0, 1000000000]"},
      {"plant { state_envelope { max_abs_velocity_mps: -1 } }",
       "plant.state_envelope.max_abs_velocity_mps = -1: must be in (0, 1000000000]"},
      {"plant { state_envelope { max_abs_angle_rad: inf } }",
       "plant.state_envelope.max_abs_angle_rad = inf: must be in (0, 1000000000]"},
      {"plant { state_envelope { max_abs_angular_rate_radps: 2e9 } }",
       "plant.state_envelope.max_abs_angular_rate_radps = 2e+09: must be in (0, 1000000000]"},
      {"plant { initial_state: [0, 0, 0, 0, 0, 0, 0, 0, 1e308, 0, 0, 0] }",
       "sys.pb.txt: plant.initial_state[8] = 1e+308: must be finite and |theta| <= 20 rad "
       "(plant.state_envelope.max_abs_angle_rad)"},
      {"plant { initial_state: [3, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 6] "
       "state_envelope { max_abs_angular_rate_radps: 5 max_abs_position_m: 2 } }",
       "plant.initial_state[0] = 3: must be finite and |x| <= 2 m "
       "(plant.state_envelope.max_abs_position_m)\n"
       "sys.pb.txt: plant.initial_state[11] = 6: must be finite and |psidot| <= 5 rad/s "
       "(plant.state_envelope.max_abs_angular_rate_radps)"},
  });
  const SystemConfig inside = parseSystemConfig(
      "plant { initial_state: [2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, -5] "
      "state_envelope { max_abs_angular_rate_radps: 5 max_abs_position_m: 2 } }",
      kSource);
  EXPECT_EQ(inside.plant.state_envelope.max_abs_position_m, 2.0);
  EXPECT_EQ(inside.plant.state_envelope.max_abs_angular_rate_radps, 5.0);
  EXPECT_EQ(inside.plant.state_envelope.max_abs_velocity_mps, 1e3);
}

TEST(SystemConfig, RejectsFractionalStepCount) {
  // 10.0005 s at 1 kHz is 10000.5 steps.
  EXPECT_EQ(errorOf("plant { duration_s: 10.0005 }"),
            "sys.pb.txt: plant.duration_s * loop.rate_hz = 10000.5: must be a whole number of "
            "steps (within 1e-9 relative) unless duration_s is 0");
  expectAll({
      {"loop { rate_hz: 3 } plant { duration_s: 1.5 }",
       "plant.duration_s * loop.rate_hz = 4.5: must be a whole number of steps"},
      // Less than one step is not a run either.
      {"plant { duration_s: 1e-4 }",
       "plant.duration_s * loop.rate_hz = 0.1: must be a whole number of steps"},
  });
}

TEST(SystemConfig, RejectsOutOfRangeControllerWithFieldPath) {
  expectAll({
      {"controller { status_period_ms: 9 }",
       "sys.pb.txt: controller.status_period_ms = 9: must be in [10, 60000]"},
      {"controller { status_period_ms: 60001 }",
       "controller.status_period_ms = 60001: must be in [10, 60000]"},
      {"controller { altitude { q_z: 0 } }",
       "sys.pb.txt: controller.altitude.q_z = 0: must be > 0 and finite"},
      {"controller { altitude { min_tilt_cos: 1.5 } }",
       "controller.altitude.min_tilt_cos = 1.5: must be in (0, 1]"},
  });
}

TEST(SystemConfig, RejectsBadControllerWeightsWithFieldPath) {
  expectAll({
      {"controller { weights { } }",
       "sys.pb.txt: controller.weights.q_diag has 0 values: expected 1 (Q = q*I6) or 6"},
      {"controller { weights { q_diag: 1 } }",
       "controller.weights.r_diag has 0 values: expected 1 (R = r*I3) or 3"},
      {"controller { weights { q_diag: [1, 1] r_diag: 1 } }",
       "controller.weights.q_diag has 2 values"},
      {"controller { weights { q_diag: -1 r_diag: 1 } }",
       "controller.weights.q_diag[0] = -1: must be >= 0 and finite"},
      {"controller { weights { q_diag: 0 r_diag: 1 } }",
       "controller.weights.q_diag is all zero: at least one value must be > 0"},
      {"controller { weights { q_diag: [1, 1, 0, 1, 1, 1] r_diag: 1 } }",
       "controller.weights.q_diag[2] = 0: the weight on theta (entries 0, 2, 4 weigh the "
       "angles) must be > 0"},
      {"controller { weights { q_diag: 1 r_diag: [1, 0, 1] } }",
       "controller.weights.r_diag[1] = 0: must be > 0 and finite"},
      {"controller { weights { name: \"Q1\" q_diag: 1 r_diag: 1 } }",
       "controller.weights.name = \"Q1\": must match [a-z0-9_]+"},
      {"controller { weights { name: \"\" q_diag: 1 r_diag: 1 } }",
       "controller.weights.name = \"\": must match [a-z0-9_]+"},
  });
}

TEST(SystemConfig, InjectionIsConvertedPerDirection) {
  const SystemConfig cfg = parseSystemConfig(
      "injection { seed: 9 control_to_plant { delay_ms: 2 jitter { spikes { probability: 0.1 "
      "min_ms: 3 max_ms: 30 alpha: 2 } } loss { gilbert_elliott { p_good_to_bad: 0.01 "
      "p_bad_to_good: 0.5 } } order: DELIVER_FIFO max_queue: 100 } }",
      kSource);
  EXPECT_EQ(cfg.injection.seed, 9u);
  EXPECT_FALSE(cfg.injection.state_to_controller.has_value());
  ASSERT_TRUE(cfg.injection.control_to_plant.has_value());
  const quad::impair::ImpairmentConfig& c = *cfg.injection.control_to_plant;
  EXPECT_EQ(c.fixed_delay_ms, 2.0);
  EXPECT_EQ(c.jitter.kind, quad::impair::JitterKind::kSpikes);
  EXPECT_EQ(c.jitter.spike_probability, 0.1);
  EXPECT_EQ(c.jitter.spike_min_ms, 3.0);
  EXPECT_EQ(c.jitter.spike_max_ms, 30.0);
  EXPECT_EQ(c.jitter.spike_alpha, 2.0);
  EXPECT_EQ(c.loss.kind, quad::impair::LossKind::kGilbertElliott);
  EXPECT_EQ(c.loss.p_good_to_bad, 0.01);
  EXPECT_EQ(c.loss.p_bad_to_good, 0.5);
  EXPECT_EQ(c.loss.loss_good, 0.0);
  EXPECT_EQ(c.loss.loss_bad, 1.0);
  EXPECT_EQ(c.ordering, quad::impair::Ordering::kFifo);
  EXPECT_EQ(c.max_queue, 100u);
  EXPECT_EQ(quad::impair::checkImpairment(c), "");

  // An empty block enables the stage with no impairment (a direction is on when present).
  const SystemConfig empty = parseSystemConfig("injection { state_to_controller {} }", kSource);
  ASSERT_TRUE(empty.injection.state_to_controller.has_value());
  EXPECT_EQ(empty.injection.state_to_controller->fixed_delay_ms, 0.0);
  EXPECT_EQ(empty.injection.state_to_controller->jitter.kind, quad::impair::JitterKind::kNone);
  EXPECT_EQ(empty.injection.state_to_controller->ordering, quad::impair::Ordering::kReleaseTime);
}

TEST(SystemConfig, RejectsOutOfRangeInjectionWithFieldPath) {
  expectAll({
      {"injection { control_to_plant { delay_ms: -1 } }",
       "injection.control_to_plant.delay_ms = -1: must be in [0, 10000]"},
      {"injection { state_to_controller { delay_ms: 10001 } }",
       "injection.state_to_controller.delay_ms = 10001: must be in [0, 10000]"},
      {"injection { control_to_plant { jitter { uniform { width_ms: -0.5 } } } }",
       "injection.control_to_plant.jitter.uniform.width_ms = -0.5: must be in [0, 10000]"},
      {"injection { control_to_plant { jitter { normal { stddev_ms: nan } } } }",
       "injection.control_to_plant.jitter.normal.stddev_ms = nan: must be in [0, 10000]"},
      {"injection { control_to_plant { jitter { spikes { probability: 1.5 } } } }",
       "injection.control_to_plant.jitter.spikes.probability = 1.5: must be in [0, 1]"},
      {"injection { control_to_plant { jitter { spikes { min_ms: 0 } } } }",
       "injection.control_to_plant.jitter.spikes.min_ms = 0: must be in (0, 10000]"},
      {"injection { control_to_plant { jitter { spikes { min_ms: 10 max_ms: 5 } } } }",
       "injection.control_to_plant.jitter.spikes.max_ms = 5: must be in "
       "[injection.control_to_plant.jitter.spikes.min_ms (= 10), 10000] [ms]"},
      {"injection { control_to_plant { jitter { spikes { alpha: 0 } } } }",
       "injection.control_to_plant.jitter.spikes.alpha = 0: must be in (0, 10]"},
      {"injection { control_to_plant { loss { independent { probability: -0.1 } } } }",
       "injection.control_to_plant.loss.independent.probability = -0.1: must be in [0, 1]"},
      {"injection { control_to_plant { loss { gilbert_elliott { p_good_to_bad: 2 } } } }",
       "injection.control_to_plant.loss.gilbert_elliott.p_good_to_bad = 2: must be in [0, 1]"},
      {"injection { control_to_plant { loss { gilbert_elliott { p_bad_to_good: 0 } } } }",
       "injection.control_to_plant.loss.gilbert_elliott.p_bad_to_good = 0: must be in (0, 1]"},
      {"injection { control_to_plant { loss { gilbert_elliott { loss_bad: 1.1 } } } }",
       "injection.control_to_plant.loss.gilbert_elliott.loss_bad = 1.1: must be in [0, 1]"},
      {"injection { control_to_plant { max_queue: 0 } }",
       "injection.control_to_plant.max_queue = 0: must be in [1, 65536]"},
      {"injection { control_to_plant { max_queue: 65537 } }",
       "injection.control_to_plant.max_queue = 65537: must be in [1, 65536]"},
  });
}

TEST(SystemConfig, RejectsOutOfRangeMonitorWithFieldPath) {
  expectAll({
      {"monitor { window_s: 0.05 }", "sys.pb.txt: monitor.window_s = 0.05: must be in [0.1, 3600]"},
      {"monitor { window_s: 3601 }", "monitor.window_s = 3601: must be in [0.1, 3600]"},
      {"plant { loop_thread_priority: 100 }",
       "plant.loop_thread_priority = 100: must be in [0, 99]"},
      {"controller { control_thread_priority: 100 }",
       "controller.control_thread_priority = 100: must be in [0, 99]"},
      {"controller { max_swap_requests_per_s: 0 }",
       "controller.max_swap_requests_per_s = 0: must be in [0.01, 1000]"},
      {"controller { max_swap_requests_per_s: 1001 }",
       "controller.max_swap_requests_per_s = 1001: must be in [0.01, 1000]"},
      {"controller { swap_request_burst: 0 }",
       "controller.swap_request_burst = 0: must be in [1, 1000]"},
      {"controller { test_clock_shift_ms: 86400001 }",
       "controller.test_clock_shift_ms = 86400001: must be in [-86400000, 86400000]"},
      {"controller { test_clock_shift_ms: nan }",
       "controller.test_clock_shift_ms = nan: must be in [-86400000, 86400000]"},
      {"controller { ownership_strength: 0 }",
       "controller.ownership_strength = 0: must be in [1, 1000000]"},
      {"controller { ownership_strength: 1000001 }",
       "controller.ownership_strength = 1000001: must be in [1, 1000000]"},
      {"controller { instance_name: '' }",
       "controller.instance_name = '': must have 1 to 48 characters, has 0"},
      {"controller { instance_name: 'a b' }",
       "controller.instance_name = 'a b': allowed characters are A-Z a-z 0-9 . _ -"},
      {"controller { instance_name: '0123456789012345678901234567890123456789012345678' }",
       "must have 1 to 48 characters, has 49"},
      {"monitor { every_nth_cycle: 0 }", "monitor.every_nth_cycle = 0: must be in [1, 1000000]"},
      {"monitor { every_nth_cycle: 1000001 }",
       "monitor.every_nth_cycle = 1000001: must be in [1, 1000000]"},
      {"monitor { flush_period_ms: 5 }", "monitor.flush_period_ms = 5: must be in [10, 500]"},
      {"monitor { flush_period_ms: 501 }", "monitor.flush_period_ms = 501: must be in [10, 500]"},
      {"monitor { state_rate_hz: 50 }", "state_rate_hz"},  // replaced by every_nth_cycle
      {"plant { report_period_ms: 500 }",
       "plant.report_period_ms = 500: must be <= 400 / loop.rate_hz * 1000 (at most 400 loop "
       "samples per report)"},
      {"monitor { transient_s: 0 }", "monitor.transient_s = 0: must be in (0, 60]"},
      {"monitor { transient_s: 61 }", "monitor.transient_s = 61: must be in (0, 60]"},
      {"monitor { max_vehicles: 0 }", "monitor.max_vehicles = 0: must be in [1, 64]"},
      {"monitor { max_vehicles: 65 }", "monitor.max_vehicles = 65: must be in [1, 64]"},
      {"discovery { new_participants_per_s: 0.05 }",
       "discovery.new_participants_per_s = 0.05: must be in [0.1, 10000]"},
      {"discovery { new_participants_per_s: 10001 }",
       "discovery.new_participants_per_s = 10001: must be in [0.1, 10000]"},
      {"discovery { new_participant_burst: 0 }",
       "discovery.new_participant_burst = 0: must be in [1, 1000]"},
      {"discovery { new_participant_burst: 1001 }",
       "discovery.new_participant_burst = 1001: must be in [1, 1000]"},
      {"discovery { rate_limited_hold_s: 0.4 }",
       "discovery.rate_limited_hold_s = 0.4: must be in [0.5, 3600]"},
      {"discovery { rate_limited_hold_s: 3601 }",
       "discovery.rate_limited_hold_s = 3601: must be in [0.5, 3600]"},
      // Physical ranges of the initial state, by kind of entry.
      {"plant { initial_state: [0, 0, 0, 0, 1e308, 0, 0, 0, 0, 0, 0, 0] }",
       "plant.initial_state[4] = 1e+308: must be in [-1000, 1000] [m]"},
      {"plant { initial_state: [-1000.5, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0] }",
       "plant.initial_state[0] = -1000.5: must be in [-1000, 1000] [m]"},
      {"plant { initial_state: [0, 0, 0, 50.1, 0, 0, 0, 0, 0, 0, 0, 0] }",
       "plant.initial_state[3] = 50.1: must be in [-50, 50] [m/s]"},
      {"plant { initial_state: [0, 0, 0, 0, 0, 0, 0, 0, 3.2, 0, 0, 0] }",
       "plant.initial_state[8] = 3.2: must be in [-pi, pi] [rad]"},
      {"plant { initial_state: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, -51] }",
       "plant.initial_state[11] = -51: must be in [-50, 50] [rad/s]"},
  });
}

TEST(SystemConfig, RejectsNaNAndInfinityInEveryKindOfField) {
  expectAll({
      {"params { g: nan }", "params.g = nan: must be > 0 and finite"},
      {"loop { rate_hz: nan }", "loop.rate_hz = nan: must be in [1, 10000]"},
      {"loop { rate_hz: inf }", "loop.rate_hz = inf: must be in [1, 10000]"},
      {"loop { deadline_periods: nan }", "loop.deadline_periods = nan: must be in [1, 1000]"},
      {"plant { duration_s: nan }", "plant.duration_s = nan: must be in [0, 86400]"},
      {"plant { duration_s: inf }", "plant.duration_s = inf: must be in [0, 86400]"},
      {"plant { start_timeout_s: nan }", "plant.start_timeout_s = nan: must be in (0, 3600]"},
      {"plant { lockstep_timeout_s: inf }", "plant.lockstep_timeout_s = inf: must be in (0, 3600]"},
      {"plant { lockstep_resend_ms: nan }",
       "plant.lockstep_resend_ms = nan: must be in [1, 10000]"},
      {"plant { report_period_ms: -inf }", "plant.report_period_ms = -inf: must be in [10, 1000]"},
      {"plant { initial_state: [0, 0, 0, 0, 0, 0, nan, 0, 0, 0, 0, 0] }",
       "plant.initial_state[6] = nan: must be in [-pi, pi] [rad]"},
      {"controller { weights { q_diag: nan r_diag: 1 } }",
       "controller.weights.q_diag[0] = nan: must be >= 0 and finite"},
      {"controller { weights { q_diag: 1 r_diag: [1, 1, inf] } }",
       "controller.weights.r_diag[2] = inf: must be > 0 and finite"},
      {"controller { altitude { max_thrust: nan } }",
       "controller.altitude.max_thrust = nan: must be > 0 and finite"},
      {"controller { status_period_ms: nan }",
       "controller.status_period_ms = nan: must be in [10, 60000]"},
      {"monitor { window_s: nan }", "monitor.window_s = nan: must be in [0.1, 3600]"},
      {"monitor { flush_period_ms: nan }", "monitor.flush_period_ms = nan: must be in [10, 500]"},
      {"monitor { transient_s: nan }", "monitor.transient_s = nan: must be in (0, 60]"},
      {"discovery { new_participants_per_s: nan }",
       "discovery.new_participants_per_s = nan: must be in [0.1, 10000]"},
      {"discovery { rate_limited_hold_s: inf }",
       "discovery.rate_limited_hold_s = inf: must be in [0.5, 3600]"},
  });
}

TEST(SystemConfig, ReportsEveryViolationOnItsOwnLine) {
  EXPECT_EQ(errorOf("loop { rate_hz: 0 }\nmonitor { window_s: 0 }\n"),
            "sys.pb.txt: loop.rate_hz = 0: must be in [1, 10000]\n"
            "sys.pb.txt: monitor.window_s = 0: must be in [0.1, 3600]");
}

// ---------------------------------------------------------------------------------------------
// Parse errors

TEST(SystemConfig, RejectsUnknownFieldWithLocation) {
  const std::string err = errorOf("plant {\n  mode: PLANT_REALTIME\n  rate_hz: 500\n}\n");
  EXPECT_TRUE(HasSubstr(err, "sys.pb.txt:3:")) << err;
  EXPECT_TRUE(HasSubstr(err, "no field named \"rate_hz\""));
}

TEST(SystemConfig, RejectsUnknownTopLevelFieldAndEnumValue) {
  EXPECT_TRUE(HasSubstr(errorOf("domain_id: 3\n"), "no field named \"domain_id\""));
  EXPECT_TRUE(HasSubstr(errorOf("plant { mode: PLANT_TURBO }\n"), "PLANT_TURBO"));
}

TEST(SystemConfig, RejectsNegativeUnsignedField) {
  const std::string err = errorOf("vehicle_id: -1\n");
  EXPECT_TRUE(HasSubstr(err, "sys.pb.txt:1:")) << err;
}

// ---------------------------------------------------------------------------------------------
// Files

TEST(SystemConfig, MissingFileGivesClearError) {
  const std::string path = "/nonexistent/dir/system.pb.txt";
  const std::string error = configErrorOf([&] { loadSystemConfig(path); });
  EXPECT_TRUE(HasSubstr(error, path + ": cannot read system config"));
  EXPECT_TRUE(HasSubstr(error, "No such file or directory"));
}

TEST(SystemConfig, FileErrorsArePrefixedWithThePath) {
  const std::string error = fileErrorOf(loadSystemConfig, "system_config_test_bad.pb.txt",
                                        "monitor {\n  transient_s: 0\n}\n");
  EXPECT_EQ(error,
            ::testing::TempDir() +
                "/system_config_test_bad.pb.txt: monitor.transient_s = 0: must be in (0, 60]");
}

// ---------------------------------------------------------------------------------------------
// Run-time weight diagonals (weight-swap requests)

TEST(WeightDiagonals, AcceptsEquation81AndZeroRateWeights) {
  EXPECT_EQ(validateWeightDiagonals({1, 1, 1, 1, 1, 1}, {100, 100, 100}), "");
  EXPECT_EQ(validateWeightDiagonals({100, 100, 100, 100, 100, 100}, {1, 1, 1}), "");
  EXPECT_EQ(validateWeightDiagonals({1, 0, 2, 0, 3, 0}, {1, 2, 3}), "");
}

TEST(WeightDiagonals, NamesTheOffendingEntryAndRange) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(validateWeightDiagonals({1, 1, 1, 1, 1, 1}, {1, 0, 1}),
            "r_diag[1] = 0: must be > 0 and finite");
  EXPECT_EQ(validateWeightDiagonals({1, -1, 1, 1, 1, 1}, {1, 1, 1}),
            "q_diag[1] = -1: must be >= 0 and finite");
  EXPECT_EQ(validateWeightDiagonals({1, 1, 1, 1, 1, nan}, {1, 1, 1}),
            "q_diag[5] = nan: must be >= 0 and finite");
  EXPECT_EQ(validateWeightDiagonals({1, 1, 1, 1, 1, 1}, {1, 1, inf}),
            "r_diag[2] = inf: must be > 0 and finite");
  EXPECT_TRUE(HasSubstr(validateWeightDiagonals({1, 1, 1, 1, 0, 1}, {1, 1, 1}),
                        "q_diag[4] = 0: the weight on psi (entries 0, 2, 4 weigh the angles) "
                        "must be > 0"));
  EXPECT_EQ(validateWeightDiagonals({0, 0, 0, 0, 0, 0}, {1, 1, 1}),
            "q_diag is all zero: at least one value must be > 0");
}

TEST(WeightDiagonals, JoinsSeveralProblemsOnOneLine) {
  EXPECT_EQ(validateWeightDiagonals({1, 1, 1, 1, 1, 1}, {0, 1, -2}),
            "r_diag[0] = 0: must be > 0 and finite; r_diag[2] = -2: must be > 0 and finite");
}

TEST(WeightDiagonals, BuildsDiagonalMatrices) {
  const quad::control::SdreWeights w = weightsFromDiagonals({1, 2, 3, 4, 5, 6}, {7, 8, 9});
  Eigen::Matrix<double, 6, 1> q;
  q << 1, 2, 3, 4, 5, 6;
  const Matrix6d expected_q = q.asDiagonal();
  const Eigen::Matrix3d expected_r = Eigen::Vector3d(7, 8, 9).asDiagonal();
  EXPECT_EQ(w.q, expected_q);
  EXPECT_EQ(w.r, expected_r);
}

TEST(WeightDiagonals, BuildingInvalidWeightsThrowsWithTheMessage) {
  try {
    weightsFromDiagonals({1, 1, 0, 1, 1, 1}, {1, 1, 1});
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(HasSubstr(e.what(), "q_diag[2] = 0: the weight on theta"));
  }
}

}  // namespace
