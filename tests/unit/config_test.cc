#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "common/config/experiment_config.h"
#include "config_test_util.h"

namespace {

using quad::config::ConfigError;
using quad::config::ExperimentConfig;
using quad::config::loadExperimentConfig;
using quad::config::parseExperimentConfig;

using namespace quad::config::test;  // NOLINT(google-build-using-namespace)

const char* const kSource = "test.pb.txt";
// The smallest valid configuration: one weight set, everything else default.
const std::string kOneWeight = "weights { name: \"a\" q_diag: 1 r_diag: 1 }\n";

std::string paperPath() {
  return std::string(QUAD_SOURCE_DIR) + "/deploy/config/paper_experiment.pb.txt";
}

/// The what() of the ConfigError that parsing text throws, or "<no error>".
std::string errorOf(const std::string& text) {
  return configErrorOf([&] { parseExperimentConfig(text, kSource); });
}

/// what() starts with "test.pb.txt:<line>:<col>: " (one-based numbers).
bool HasLocation(const std::string& err) {
  static const std::regex kLocation(R"(^test\.pb\.txt:[1-9][0-9]*:[1-9][0-9]*: \S)");
  return std::regex_search(err, kLocation);
}

// ---------------------------------------------------------------------------------------------
// Valid inputs

TEST(ExperimentConfig, ShippedPaperConfigGivesEquation81And82Values) {
  const ExperimentConfig cfg = loadExperimentConfig(paperPath());

  const quad::model::QuadrotorParams def;
  EXPECT_EQ(cfg.params.g, 9.81);
  EXPECT_EQ(cfg.params.m, 0.5);
  EXPECT_EQ(cfg.params.l, 0.3);
  EXPECT_EQ(cfg.params.ix, 0.0081);
  EXPECT_EQ(cfg.params.iy, 0.0081);
  EXPECT_EQ(cfg.params.iz, 0.0162);
  EXPECT_EQ(cfg.params.jr, 0.01);
  EXPECT_EQ(cfg.params.b, def.b);
  EXPECT_EQ(cfg.params.d, def.d);
  EXPECT_EQ(cfg.params.omega_min, def.omega_min);
  EXPECT_EQ(cfg.params.omega_max, def.omega_max);
  EXPECT_EQ(cfg.actuator, quad::model::ActuatorModel::kIdeal);

  // Eq. (81): (q, r) = (1, 100), (1, 1), (100, 1) with Q = q*I6, R = r*I3.
  ASSERT_EQ(cfg.weights.size(), 3u);
  const std::vector<std::string> names = {"q1_r100", "q1_r1", "q100_r1"};
  const std::vector<double> qs = {1.0, 1.0, 100.0};
  const std::vector<double> rs = {100.0, 1.0, 1.0};
  for (std::size_t i = 0; i < 3; ++i) {
    SCOPED_TRACE(names[i]);
    EXPECT_EQ(cfg.weights[i].name, names[i]);
    EXPECT_EQ(cfg.weights[i].weights.q, qs[i] * Matrix6d::Identity());
    EXPECT_EQ(cfg.weights[i].weights.r, rs[i] * Eigen::Matrix3d::Identity());
  }

  expectDefaultAltitude(cfg.altitude);

  EXPECT_EQ(cfg.simulation.duration_s, 5.0);
  EXPECT_EQ(cfg.simulation.dt_s, 1e-3);
  EXPECT_EQ(cfg.simulation.steps, 5000);
  // Eq. (82), bit for bit.
  EXPECT_EQ(cfg.simulation.x0, paperInitialState());
  EXPECT_EQ(cfg.simulation.delay_periods, 0);
}

TEST(ExperimentConfig, ReadsTheControlDelay) {
  const ExperimentConfig cfg =
      parseExperimentConfig(kOneWeight + "simulation { delay_periods: 25 }", kSource);
  EXPECT_EQ(cfg.simulation.delay_periods, 25);
}

TEST(ExperimentConfig, DefaultsApplyWhenBlocksAbsent) {
  const ExperimentConfig cfg = parseExperimentConfig(kOneWeight, kSource);

  expectDefaultParams(cfg.params);
  EXPECT_EQ(cfg.actuator, quad::model::ActuatorModel::kIdeal);

  expectDefaultAltitude(cfg.altitude);

  EXPECT_EQ(cfg.simulation.duration_s, 5.0);
  EXPECT_EQ(cfg.simulation.dt_s, 1e-3);
  EXPECT_EQ(cfg.simulation.steps, 5000);
  EXPECT_EQ(cfg.simulation.x0, paperInitialState());
}

TEST(ExperimentConfig, DefaultsApplyToFieldsAbsentFromPresentBlocks) {
  const ExperimentConfig cfg = parseExperimentConfig(
      kOneWeight + "params { m: 1.25 }\naltitude { r: 3 }\nsimulation { duration_s: 2 }\n",
      kSource);
  EXPECT_EQ(cfg.params.m, 1.25);
  EXPECT_EQ(cfg.params.g, quad::model::QuadrotorParams{}.g);
  EXPECT_EQ(cfg.altitude.r, 3.0);
  EXPECT_EQ(cfg.altitude.max_thrust, quad::control::AltitudeConfig{}.max_thrust);
  EXPECT_EQ(cfg.simulation.duration_s, 2.0);
  EXPECT_EQ(cfg.simulation.dt_s, 1e-3);
  EXPECT_EQ(cfg.simulation.steps, 2000);
  EXPECT_EQ(cfg.simulation.x0, paperInitialState());
}

TEST(ExperimentConfig, ScalarQAndRGiveMultiplesOfIdentity) {
  const ExperimentConfig cfg =
      parseExperimentConfig("weights { name: \"w\" q_diag: 2.5 r_diag: 0.5 }", kSource);
  ASSERT_EQ(cfg.weights.size(), 1u);
  EXPECT_EQ(cfg.weights[0].weights.q, 2.5 * Matrix6d::Identity());
  EXPECT_EQ(cfg.weights[0].weights.r, 0.5 * Eigen::Matrix3d::Identity());
}

TEST(ExperimentConfig, DiagonalQAndRGiveDiagonalMatrices) {
  const ExperimentConfig cfg = parseExperimentConfig(
      "weights { name: \"diag_1\" q_diag: [1, 0, 3, 4, 5, 6] r_diag: [7, 8, 9] }", kSource);
  ASSERT_EQ(cfg.weights.size(), 1u);
  Eigen::Matrix<double, 6, 1> q;
  q << 1, 0, 3, 4, 5, 6;
  const Matrix6d expected_q = q.asDiagonal();
  const Eigen::Matrix3d expected_r = Eigen::Vector3d(7, 8, 9).asDiagonal();
  EXPECT_EQ(cfg.weights[0].weights.q, expected_q);
  EXPECT_EQ(cfg.weights[0].weights.r, expected_r);
}

TEST(ExperimentConfig, ExplicitInitialStateIsUsedInOrder) {
  const ExperimentConfig cfg = parseExperimentConfig(
      kOneWeight + "simulation { initial_state: [1, 2, 3, 4, 5, 6, 0.7, 0.8, 0.9, 1, 1.1, 1.2] }",
      kSource);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(cfg.simulation.x0(i), i + 1.0);
  for (int i = 6; i < 12; ++i) EXPECT_DOUBLE_EQ(cfg.simulation.x0(i), 0.1 * (i + 1));
}

TEST(ExperimentConfig, RotorActuatorIsMapped) {
  const ExperimentConfig cfg =
      parseExperimentConfig(kOneWeight + "actuator: ACTUATOR_ROTOR", kSource);
  EXPECT_EQ(cfg.actuator, quad::model::ActuatorModel::kRotor);
}

TEST(ExperimentConfig, AcceptsStepCountWithinRoundingTolerance) {
  // 0.3 / 0.1 = 2.9999999999999996 in double.
  const ExperimentConfig cfg =
      parseExperimentConfig(kOneWeight + "simulation { duration_s: 0.3 dt_s: 0.1 }", kSource);
  EXPECT_EQ(cfg.simulation.steps, 3);
}

TEST(ExperimentConfig, AcceptsBoundaryValues) {
  const ExperimentConfig cfg =
      parseExperimentConfig(kOneWeight +
                                "params { jr: 0 omega_min: 0 }\n"
                                "altitude { q_zdot: 0 min_tilt_cos: 1 }\n"
                                "simulation { duration_s: 3600 dt_s: 0.1 }\n",
                            kSource);
  EXPECT_EQ(cfg.params.jr, 0.0);
  EXPECT_EQ(cfg.altitude.q_zdot, 0.0);
  EXPECT_EQ(cfg.altitude.min_tilt_cos, 1.0);
  EXPECT_EQ(cfg.simulation.steps, 36000);
}

// ---------------------------------------------------------------------------------------------
// Validation: every message names the source, the field path, the value and the allowed range.

struct BadCase {
  std::string text;      // appended to kOneWeight unless it defines its own weights
  std::string expected;  // substring of what()
};

void expectAll(const std::vector<BadCase>& cases, bool with_weight = true) {
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    EXPECT_TRUE(
        HasSubstr(errorOf((with_weight ? kOneWeight : std::string()) + c.text), c.expected));
  }
}

TEST(ExperimentConfig, RejectsNonPositiveMassWithFieldName) {
  EXPECT_EQ(errorOf(kOneWeight + "params { m: 0 }"),
            "test.pb.txt: params.m = 0: must be > 0 and finite");
}

TEST(ExperimentConfig, RejectsOutOfRangeParamsWithFieldName) {
  expectAll({
      {"params { g: 0 }", "test.pb.txt: params.g = 0: must be > 0"},
      {"params { g: -9.81 }", "params.g = -9.81: must be > 0"},
      {"params { m: -0.5 }", "params.m = -0.5: must be > 0"},
      {"params { l: 0 }", "params.l = 0: must be > 0"},
      {"params { ix: 0 }", "params.ix = 0: must be > 0"},
      {"params { iy: -1 }", "params.iy = -1: must be > 0"},
      {"params { iz: 0 }", "params.iz = 0: must be > 0"},
      {"params { jr: -0.01 }", "params.jr = -0.01: must be >= 0"},
      {"params { thrust_factor_b: 0 }", "params.thrust_factor_b = 0: must be > 0"},
      {"params { drag_factor_d: -1e-7 }", "params.drag_factor_d = -1e-07: must be > 0"},
      {"params { omega_min: -1 }", "params.omega_min = -1: must be >= 0"},
      {"params { omega_min: 500 }", "params.omega_max = 400: must be > params.omega_min (= 500)"},
      {"params { omega_min: 100 omega_max: 100 }",
       "params.omega_max = 100: must be > params.omega_min (= 100)"},
  });
}

TEST(ExperimentConfig, RejectsNegativeRWithFieldName) {
  const std::string text =
      "weights { name: \"ok\" q_diag: 1 r_diag: 1 }\n"
      "weights { name: \"bad\" q_diag: 1 r_diag: -1 }\n";
  EXPECT_EQ(errorOf(text), "test.pb.txt: weights[1].r_diag[0] = -1: must be > 0 and finite");
}

TEST(ExperimentConfig, RejectsBadWeightsWithFieldName) {
  expectAll(
      {
          {"", "test.pb.txt: weights: at least one weight set is required"},
          {"weights { q_diag: 1 r_diag: 1 }", "weights[0].name is missing or empty"},
          {"weights { name: \"\" q_diag: 1 r_diag: 1 }", "weights[0].name is missing or empty"},
          {"weights { name: \"Q1\" q_diag: 1 r_diag: 1 }",
           "weights[0].name = \"Q1\": must match [a-z0-9_]+"},
          {"weights { name: \"a/b\" q_diag: 1 r_diag: 1 }",
           "weights[0].name = \"a/b\": must match [a-z0-9_]+"},
          {"weights { name: \"a b\" q_diag: 1 r_diag: 1 }",
           "weights[0].name = \"a b\": must match [a-z0-9_]+"},
          {"weights { name: \"a\" r_diag: 1 }", "weights[0].q_diag has 0 values: expected 1"},
          {"weights { name: \"a\" q_diag: [1, 2] r_diag: 1 }",
           "weights[0].q_diag has 2 values: expected 1 (Q = q*I6) or 6"},
          {"weights { name: \"a\" q_diag: [1, 1, 1, 1, 1, 1, 1] r_diag: 1 }",
           "weights[0].q_diag has 7 values"},
          {"weights { name: \"a\" q_diag: -1 r_diag: 1 }",
           "weights[0].q_diag[0] = -1: must be >= 0 and finite"},
          {"weights { name: \"a\" q_diag: [1, 1, 1, 1, -2, 1] r_diag: 1 }",
           "weights[0].q_diag[4] = -2: must be >= 0 and finite"},
          {"weights { name: \"a\" q_diag: 0 r_diag: 1 }",
           "weights[0].q_diag is all zero: at least one value must be > 0"},
          {"weights { name: \"a\" q_diag: [0, 0, 0, 0, 0, 0] r_diag: 1 }",
           "weights[0].q_diag is all zero"},
          {"weights { name: \"a\" q_diag: [0, 1, 0, 1, 0, 1] r_diag: 1 }",
           "weights[0].q_diag[0] = 0: the weight on phi"},
          {"weights { name: \"a\" q_diag: [1, 1, 1, 1, 0, 1] r_diag: 1 }",
           "weights[0].q_diag[4] = 0: the weight on psi (entries 0, 2, 4 weigh the angles) must be "
           "> 0, else (Q, A1) is not detectable"},
          {"weights { name: \"a\" q_diag: 1 }", "weights[0].r_diag has 0 values: expected 1"},
          {"weights { name: \"a\" q_diag: 1 r_diag: [1, 1] }",
           "weights[0].r_diag has 2 values: expected 1 (R = r*I3) or 3"},
          {"weights { name: \"a\" q_diag: 1 r_diag: 0 }",
           "weights[0].r_diag[0] = 0: must be > 0 and finite"},
          {"weights { name: \"a\" q_diag: 1 r_diag: [1, 1, -3] }",
           "weights[0].r_diag[2] = -3: must be > 0 and finite"},
      },
      /*with_weight=*/false);
}

TEST(ExperimentConfig, RejectsDuplicateWeightNames) {
  const std::string text =
      "weights { name: \"q1_r1\" q_diag: 1 r_diag: 1 }\n"
      "weights { name: \"other\" q_diag: 1 r_diag: 1 }\n"
      "weights { name: \"q1_r1\" q_diag: 100 r_diag: 1 }\n";
  EXPECT_TRUE(HasSubstr(errorOf(text),
                        "test.pb.txt: weights[2].name = \"q1_r1\": duplicate of weights[0].name"));
}

TEST(ExperimentConfig, RejectsOutOfRangeAltitudeWithFieldName) {
  expectAll({
      {"altitude { q_z: 0 }", "test.pb.txt: altitude.q_z = 0: must be > 0 and finite"},
      {"altitude { q_zdot: -1 }", "altitude.q_zdot = -1: must be >= 0 and finite"},
      {"altitude { r: 0 }", "altitude.r = 0: must be > 0 and finite"},
      {"altitude { min_tilt_cos: 0 }", "altitude.min_tilt_cos = 0: must be in (0, 1]"},
      {"altitude { min_tilt_cos: 1.5 }", "altitude.min_tilt_cos = 1.5: must be in (0, 1]"},
      {"altitude { max_thrust: -20 }", "altitude.max_thrust = -20: must be > 0 and finite"},
  });
}

TEST(ExperimentConfig, RejectsOutOfRangeSimulationWithFieldName) {
  expectAll({
      {"simulation { duration_s: 0 }",
       "test.pb.txt: simulation.duration_s = 0: must be in (0, 3600]"},
      {"simulation { duration_s: 3601 }", "simulation.duration_s = 3601: must be in (0, 3600]"},
      {"simulation { dt_s: 0 }", "simulation.dt_s = 0: must be in (0, 0.1]"},
      {"simulation { dt_s: -0.001 }", "simulation.dt_s = -0.001: must be in (0, 0.1]"},
      {"simulation { dt_s: 0.2 }", "simulation.dt_s = 0.2: must be in (0, 0.1]"},
      {"simulation { duration_s: 1 dt_s: 0.003 }",
       "simulation.duration_s / simulation.dt_s = 333.3333333333333: must be an integer number "
       "of steps"},
      {"simulation { duration_s: 0.05 dt_s: 0.1 }",
       "simulation.duration_s / simulation.dt_s = 0.5: must be an integer number of steps"},
      {"simulation { duration_s: 3600 dt_s: 1e-5 }",
       "simulation.duration_s / simulation.dt_s = 3.6e+08: must be at most 1e6 steps"},
      {"simulation { initial_state: [0, 0, 0, 0, 0] }",
       "test.pb.txt: simulation.initial_state has 5 values: expected exactly 12"},
      {"simulation { initial_state: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0] }",
       "simulation.initial_state has 13 values: expected exactly 12"},
      {"simulation { delay_periods: 10001 }",
       "simulation.delay_periods = 10001: must be in [0, 10000]"},
  });
}

TEST(ExperimentConfig, RejectsNaNAndInfinityInEveryKindOfField) {
  expectAll({
      {"params { m: nan }", "params.m = nan: must be > 0 and finite"},
      {"params { g: inf }", "params.g = inf: must be > 0 and finite"},
      {"params { jr: inf }", "params.jr = inf: must be >= 0 and finite"},
      {"params { omega_max: inf }", "params.omega_max = inf: must be > params.omega_min"},
      {"params { omega_min: nan }", "params.omega_min = nan: must be >= 0 and finite"},
      {"altitude { q_z: -inf }", "altitude.q_z = -inf: must be > 0 and finite"},
      {"altitude { min_tilt_cos: nan }", "altitude.min_tilt_cos = nan: must be in (0, 1]"},
      {"altitude { max_thrust: infinity }", "altitude.max_thrust = inf: must be > 0 and finite"},
      {"simulation { duration_s: nan }", "simulation.duration_s = nan: must be in (0, 3600]"},
      {"simulation { dt_s: nan }", "simulation.dt_s = nan: must be in (0, 0.1]"},
      {"simulation { initial_state: [0, 0, 0, nan, 0, 0, 0, 0, 0, 0, 0, 0] }",
       "simulation.initial_state[3] = nan: must be in [-50, 50] [m/s]"},
      {"simulation { initial_state: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, -inf] }",
       "simulation.initial_state[11] = -inf: must be in [-50, 50] [rad/s]"},
      {"simulation { initial_state: [0, 1e308, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0] }",
       "simulation.initial_state[1] = 1e+308: must be in [-50, 50] [m/s]"},
  });
  expectAll(
      {
          {"weights { name: \"a\" q_diag: nan r_diag: 1 }",
           "weights[0].q_diag[0] = nan: must be >= 0 and finite"},
          {"weights { name: \"a\" q_diag: inf r_diag: 1 }",
           "weights[0].q_diag[0] = inf: must be >= 0 and finite"},
          {"weights { name: \"a\" q_diag: 1 r_diag: [1, nan, 1] }",
           "weights[0].r_diag[1] = nan: must be > 0 and finite"},
      },
      /*with_weight=*/false);
}

TEST(ExperimentConfig, ReportsEveryViolationOnItsOwnLine) {
  const std::string err = errorOf(kOneWeight + "params { m: 0 l: -1 }\naltitude { r: 0 }");
  EXPECT_EQ(err,
            "test.pb.txt: params.m = 0: must be > 0 and finite\n"
            "test.pb.txt: params.l = -1: must be > 0 and finite\n"
            "test.pb.txt: altitude.r = 0: must be > 0 and finite");
}

// ---------------------------------------------------------------------------------------------
// Parse errors: "<source>:<line>:<col>: <message>", one-based.

TEST(ExperimentConfig, SyntaxErrorReportsLineAndColumn) {
  const std::string err = errorOf(kOneWeight + "params {\n  m: 0.5\n  l: }\n");
  // Line 4 is "  l: }"; the unexpected "}" is at column 6.
  EXPECT_TRUE(HasSubstr(err, "test.pb.txt:4:6: ")) << err;
}

TEST(ExperimentConfig, UnterminatedBlockIsASyntaxError) {
  const std::string err = errorOf(kOneWeight + "params {\n  m: 0.5\n");
  EXPECT_TRUE(HasLocation(err)) << err;
}

TEST(ExperimentConfig, RejectsUnknownFieldWithLocation) {
  const std::string err = errorOf(kOneWeight + "params {\n  mass: 0.5\n}\n");
  // protobuf reports the position just after the unknown name, on its line (line 3).
  EXPECT_TRUE(HasLocation(err)) << err;
  EXPECT_TRUE(HasSubstr(err, "test.pb.txt:3:")) << err;
  EXPECT_TRUE(HasSubstr(err, "no field named \"mass\""));
}

TEST(ExperimentConfig, RejectsUnknownTopLevelField) {
  EXPECT_TRUE(HasSubstr(errorOf(kOneWeight + "duration_s: 5\n"), "no field named \"duration_s\""));
}

TEST(ExperimentConfig, RejectsUnknownEnumValue) {
  const std::string err = errorOf(kOneWeight + "actuator: ACTUATOR_JET\n");
  EXPECT_TRUE(HasLocation(err)) << err;
  EXPECT_TRUE(HasSubstr(err, "ACTUATOR_JET"));
}

TEST(ExperimentConfig, RejectsRepeatedSingularField) {
  const std::string err = errorOf(kOneWeight + "params { m: 1 m: 2 }\n");
  EXPECT_TRUE(HasLocation(err)) << err;
  EXPECT_TRUE(HasSubstr(err, "test.pb.txt:2:")) << err;
  EXPECT_TRUE(HasSubstr(err, "\"m\""));
}

TEST(ExperimentConfig, RejectsWrongValueType) {
  const std::string err = errorOf(kOneWeight + "params { m: \"heavy\" }\n");
  EXPECT_TRUE(HasLocation(err)) << err;
  EXPECT_TRUE(HasSubstr(err, "test.pb.txt:2:")) << err;
}

// ---------------------------------------------------------------------------------------------
// Files

TEST(ExperimentConfig, MissingFileGivesClearError) {
  const std::string path = "/nonexistent/dir/experiment.pb.txt";
  const std::string error = configErrorOf([&] { loadExperimentConfig(path); });
  EXPECT_TRUE(HasSubstr(error, path + ": cannot read experiment config"));
  EXPECT_TRUE(HasSubstr(error, "No such file or directory"));
}

TEST(ExperimentConfig, DirectoryGivesClearError) {
  const std::string dir = ::testing::TempDir();
  const std::string error = configErrorOf([&] { loadExperimentConfig(dir); });
  EXPECT_TRUE(HasSubstr(error, "cannot read experiment config: is a directory"));
}

TEST(ExperimentConfig, FileErrorsArePrefixedWithThePath) {
  const std::string error = fileErrorOf(loadExperimentConfig, "config_test_bad.pb.txt",
                                        "weights {\n  name: \"a\"\n  q_diag: 1\n  r_diag: -1\n}\n");
  EXPECT_EQ(error,
            ::testing::TempDir() +
                "/config_test_bad.pb.txt: weights[0].r_diag[0] = -1: must be > 0 and finite");
}

}  // namespace
