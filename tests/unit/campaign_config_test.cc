// The campaign loader (common/config/campaign_config.h): defaults, sweeps, and errors that name
// the field path and the allowed range.
#include "common/config/campaign_config.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "config_test_util.h"

namespace {

using quad::config::CampaignConfig;
using quad::config::CampaignMode;
using quad::config::parseCampaignConfig;
using quad::control::ControllerKind;

using namespace quad::config::test;  // NOLINT(google-build-using-namespace)

const char* const kSource = "c.pb.txt";
const std::string kMinimal = "name: \"c\"\ncase_group { name: \"g\" }\n";

CampaignConfig parse(const std::string& text) {
  return parseCampaignConfig(text, kSource, "");
}

std::string errorOf(const std::string& text) {
  return configErrorOf([&] { parse(text); });
}

TEST(CampaignConfig, MinimalCampaignTakesTheDocumentedDefaults) {
  const CampaignConfig c = parse(kMinimal);
  EXPECT_EQ(c.name, "c");
  EXPECT_EQ(c.mode, CampaignMode::kDeterministic);
  EXPECT_EQ(c.scenario.duration_s, 5.0);
  EXPECT_EQ(c.scenario.rate_hz, 1000.0);
  EXPECT_EQ(c.scenario.steps, 5000);
  EXPECT_EQ(c.scenario.x0, paperInitialState());
  ASSERT_EQ(c.groups.size(), 1u);
  const auto& g = c.groups[0];
  EXPECT_EQ(g.laws,
            (std::vector<ControllerKind>{ControllerKind::kClassic, ControllerKind::kModified}));
  ASSERT_EQ(g.weights.size(), 3u);  // eq. (81)
  EXPECT_EQ(g.weights[0].name, "q1_r100");
  EXPECT_EQ(g.weights[0].weights.r(1, 1), 100.0);
  EXPECT_EQ(g.weights[2].name, "q100_r1");
  EXPECT_EQ(g.weights[2].weights.q(5, 5), 100.0);
  EXPECT_EQ(g.delay_periods, std::vector<long>{0});
  ASSERT_EQ(g.jitter.size(), 1u);
  EXPECT_EQ(g.jitter[0].label, "none");
  EXPECT_EQ(g.loss[0].label, "none");
  EXPECT_EQ(g.repetitions, 1u);
  EXPECT_TRUE(g.must_pass);
  EXPECT_FALSE(g.criteria.max_attitude_deviation.has_value());
  EXPECT_FALSE(g.criteria.no_failsafe);
  EXPECT_EQ(c.total_cases, 6);
  EXPECT_FALSE(c.margin.has_value());
  EXPECT_TRUE(c.system_config_path.empty());
  expectDefaultParams(c.system.params);
}

TEST(CampaignConfig, DelayListAndRangeAreConcatenatedInOrder) {
  const CampaignConfig c = parse(
      "name: \"c\" case_group { name: \"g\" law: CONTROLLER_MODIFIED delay_periods: [7, 1] "
      "delay_range { first: 10 last: 16 step: 3 } }");
  EXPECT_EQ(c.groups[0].delay_periods, (std::vector<long>{7, 1, 10, 13, 16}));
  EXPECT_EQ(c.groups[0].laws, std::vector<ControllerKind>{ControllerKind::kModified});
  EXPECT_EQ(c.total_cases, 15);  // 1 law x 3 weight sets x 5 delays
}

TEST(CampaignConfig, RealtimeTakesJitterLossRepetitionsAndLatencyCriterion) {
  const CampaignConfig c = parse(
      "name: \"rt\" mode: CAMPAIGN_REALTIME seed: 40\n"
      "case_group { name: \"g\" weights { name: \"w\" q_diag: 1 r_diag: 1 } law: "
      "CONTROLLER_CLASSIC\n"
      "  jitter { uniform { width_ms: 2 } } jitter { normal { stddev_ms: 0.5 } }\n"
      "  loss { independent { probability: 0.1 } }\n"
      "  loss { gilbert_elliott { p_good_to_bad: 0.01 p_bad_to_good: 0.5 } }\n"
      "  repetitions: 3 criteria { max_loop_latency_p99_ms: 4 no_failsafe: true } }");
  const auto& g = c.groups[0];
  EXPECT_EQ(c.mode, CampaignMode::kRealtime);
  EXPECT_EQ(c.seed, 40u);
  ASSERT_EQ(g.jitter.size(), 2u);
  EXPECT_EQ(g.jitter[0].label, "uniform:2ms");
  EXPECT_EQ(g.jitter[0].config.uniform_width_ms, 2.0);
  EXPECT_EQ(g.jitter[1].label, "normal:0.5ms");
  ASSERT_EQ(g.loss.size(), 2u);
  EXPECT_EQ(g.loss[0].label, "indep:0.1");
  EXPECT_EQ(g.loss[1].label, "ge:0.01/0.5/0/1");
  EXPECT_EQ(g.loss[1].config.p_bad_to_good, 0.5);
  EXPECT_EQ(g.repetitions, 3u);
  EXPECT_EQ(*g.criteria.max_loop_latency_p99_ms, 4.0);
  EXPECT_EQ(c.total_cases, 12);  // 1 x 1 x 1 delay x 2 x 2 x 3
}

TEST(CampaignConfig, JitterLossRepetitionsAndLatencyAreRealtimeOnly) {
  const std::string err = errorOf(
      "name: \"c\" case_group { name: \"g\" jitter { uniform { width_ms: 1 } } "
      "loss { independent { probability: 0.1 } } repetitions: 2 "
      "criteria { max_loop_latency_p99_ms: 3 } }");
  EXPECT_TRUE(HasSubstr(err, "c.pb.txt: case_group[0].jitter: CAMPAIGN_REALTIME only"));
  EXPECT_TRUE(HasSubstr(err, "case_group[0].loss: CAMPAIGN_REALTIME only"));
  EXPECT_TRUE(
      HasSubstr(err, "case_group[0].repetitions = 2: must be 1 with CAMPAIGN_DETERMINISTIC"));
  EXPECT_TRUE(
      HasSubstr(err, "case_group[0].criteria.max_loop_latency_p99_ms: CAMPAIGN_REALTIME only"));
}

TEST(CampaignConfig, RejectsOutOfRangeFieldsNamingPathAndRange) {
  struct Case {
    std::string text, expected;
  };
  const Case cases[] = {
      {"case_group { name: \"g\" }", "c.pb.txt: name: required"},
      {"name: \"Bad\" case_group { name: \"g\" }", "name = \"Bad\": must match [a-z0-9_]+"},
      {"name: \"c\"", "case_group: at least one group is required"},
      {"name: \"c\" case_group { }", "case_group[0].name: required"},
      {"name: \"c\" case_group { name: \"g\" } case_group { name: \"g\" }",
       "case_group[1].name = \"g\": duplicate of case_group[0].name"},
      {"name: \"c\" scenario { duration_s: 0 } case_group { name: \"g\" }",
       "scenario.duration_s = 0: must be in (0, 600]"},
      {"name: \"c\" scenario { duration_s: 601 } case_group { name: \"g\" }",
       "scenario.duration_s = 601: must be in (0, 600]"},
      {"name: \"c\" scenario { rate_hz: 0.5 } case_group { name: \"g\" }",
       "scenario.rate_hz = 0.5: must be in [1, 10000]"},
      {"name: \"c\" scenario { duration_s: 0.0015 } case_group { name: \"g\" }",
       "scenario.duration_s * scenario.rate_hz = 1.5: must be a whole number of steps"},
      {"name: \"c\" scenario { duration_s: 0.005 } case_group { name: \"g\" }",
       "scenario.duration_s * scenario.rate_hz = 5: must be at least 8 steps"},
      {"name: \"c\" scenario { initial_state: [0, 0] } case_group { name: \"g\" }",
       "scenario.initial_state"},
      {"name: \"c\" case_group { name: \"g\" delay_periods: 10001 }",
       "case_group[0].delay_periods[0] = 10001: must be in [0, 10000]"},
      {"name: \"c\" case_group { name: \"g\" delay_range { first: 5 last: 2 } }",
       "case_group[0].delay_range.last = 2: must be in [case_group[0].delay_range.first (= 5), "
       "10000] [periods]"},
      {"name: \"c\" case_group { name: \"g\" delay_range { last: 2 step: 0 } }",
       "case_group[0].delay_range.step = 0: must be in [1, 10000]"},
      {"name: \"c\" case_group { name: \"g\" delay_periods: 2 delay_range { last: 3 } }",
       "case_group[0]: delay 2 [periods] listed twice"},
      {"name: \"c\" case_group { name: \"g\" law: CONTROLLER_CLASSIC law: CONTROLLER_CLASSIC }",
       "case_group[0].law[1] = CONTROLLER_CLASSIC: listed twice"},
      {"name: \"c\" case_group { name: \"g\" weights { q_diag: 1 r_diag: 1 } }",
       "case_group[0].weights[0].name"},
      {"name: \"c\" case_group { name: \"g\" weights { name: \"w\" q_diag: 1 r_diag: -1 } }",
       "case_group[0].weights[0].r_diag[0] = -1"},
      {"name: \"c\" case_group { name: \"g\" criteria { max_attitude_deviation: -1 } }",
       "case_group[0].criteria.max_attitude_deviation = -1: must be in [0, 1000]"},
      {"name: \"c\" case_group { name: \"g\" criteria { max_final_attitude_norm: nan } }",
       "case_group[0].criteria.max_final_attitude_norm = nan"},
      {"name: \"c\" mode: CAMPAIGN_REALTIME case_group { name: \"g\" repetitions: 1001 }",
       "case_group[0].repetitions = 1001: must be in [1, 1000]"},
      {"name: \"c\" mode: CAMPAIGN_REALTIME case_group { name: \"g\" criteria { "
       "max_loop_latency_p99_ms: 0 } }",
       "case_group[0].criteria.max_loop_latency_p99_ms = 0: must be in (0, 60000]"},
      {"name: \"c\" mode: CAMPAIGN_REALTIME case_group { name: \"g\" jitter { spikes { "
       "probability: 2 } } }",
       "case_group[0].jitter[0].spikes.probability = 2: must be in [0, 1]"},
      {"name: \"c\" mode: CAMPAIGN_REALTIME case_group { name: \"g\" loss { gilbert_elliott { "
       "p_bad_to_good: 0 } } }",
       "case_group[0].loss[0].gilbert_elliott.p_bad_to_good = 0: must be in (0, 1]"},
      {"name: \"c\" case_group { name: \"g\" } margin { max_delay_periods: 0 }",
       "margin.max_delay_periods = 0: must be in [1, 10000]"},
      {"name: \"c\" case_group { name: \"g\" } system_config: \"\"",
       "system_config: must name a file"},
      {"name: \"c\" scenario { max_control_age_periods: 10001 } case_group { name: \"g\" }",
       "scenario.max_control_age_periods = 10001: must be in [0, 10000]"},
      {"name: \"c\" case_group { name: \"g\" } margin { realtime_max_delay_ms: 5 }",
       "margin.realtime_max_delay_ms: CAMPAIGN_REALTIME only"},
      {"name: \"c\" mode: CAMPAIGN_REALTIME case_group { name: \"g\" } margin { "
       "realtime_max_delay_ms: 0 }",
       "margin.realtime_max_delay_ms = 0: must be in (0, 10000]"},
  };
  for (const auto& c : cases) {
    EXPECT_TRUE(HasSubstr(errorOf(c.text), c.expected)) << c.text;
  }
}

TEST(CampaignConfig, BoundsTheNumberOfCases) {
  // 2 laws x 3 weight sets x 1001 delays = 6006 per group; two groups exceed 10000.
  const std::string group = "delay_range { first: 0 last: 1000 }";
  const std::string ok = "name: \"c\" case_group { name: \"a\" " + group + " }";
  EXPECT_EQ(parse(ok).total_cases, 6006);
  const std::string err = errorOf(ok + " case_group { name: \"b\" " + group + " }");
  EXPECT_TRUE(HasSubstr(err, "case_group: 12012 cases in all"));
  EXPECT_TRUE(HasSubstr(err, "must be at most 10000"));
}

TEST(CampaignConfig, UnknownFieldAndSyntaxErrorAreReported) {
  EXPECT_TRUE(HasSubstr(errorOf(kMinimal + "bogus: 1\n"), "c.pb.txt:3:"));
  EXPECT_TRUE(HasSubstr(errorOf(kMinimal + "bogus: 1\n"), "bogus"));
}

TEST(CampaignConfig, LoadsTheNamedSystemConfigRelativeToTheCampaignFile) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "campaign_cfg";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "sys.pb.txt") << "params { m: 0.7 }\n";
  std::ofstream(dir / "c.pb.txt") << kMinimal << "system_config: \"sys.pb.txt\"\n";
  const CampaignConfig c = quad::config::loadCampaignConfig((dir / "c.pb.txt").string());
  EXPECT_EQ(c.system.params.m, 0.7);
  EXPECT_EQ(c.system_config_path, (dir / "sys.pb.txt").string());
  // An error in the system config names that file and its field.
  std::ofstream(dir / "sys.pb.txt") << "params { m: -1 }\n";
  const std::string err =
      configErrorOf([&] { quad::config::loadCampaignConfig((dir / "c.pb.txt").string()); });
  EXPECT_TRUE(HasSubstr(err, (dir / "sys.pb.txt").string() + ": params.m = -1"));
  std::filesystem::remove_all(dir);
}

TEST(CampaignConfig, ShippedExampleCampaignLoads) {
  const CampaignConfig c = quad::config::loadCampaignConfig(std::string(QUAD_SOURCE_DIR) +
                                                            "/deploy/config/paper_campaign.pb.txt");
  EXPECT_EQ(c.mode, CampaignMode::kDeterministic);
  EXPECT_GE(c.total_cases, 300);
  EXPECT_TRUE(c.margin.has_value());
}

}  // namespace
