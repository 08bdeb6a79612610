// The pure logic of quadlab (services/lab/campaign.h) and its offline runner: case expansion,
// criteria, the CSV / table / JUnit formatting, and the deterministic runs' figures.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "common/config/campaign_config.h"
#include "services/lab/campaign.h"
#include "services/lab/offline_runner.h"
#include "services/lab/realtime_cases.h"

namespace {

using quad::config::CampaignConfig;
using quad::config::PassCriteria;
using quad::control::ControllerKind;
using quad::lab::CaseOutcome;
using quad::lab::CaseResult;
using quad::lab::Stop;
using quad::lab::Verdict;
using ::testing::HasSubstr;
using ::testing::Not;

CampaignConfig parse(const std::string& text) {
  return quad::config::parseCampaignConfig(text, "t.pb.txt", "");
}

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::stringstream s(line);
  std::string field;
  while (std::getline(s, field, sep)) out.push_back(field);
  if (!line.empty() && line.back() == sep) out.emplace_back();
  return out;
}

/// The lines of text (a final newline ends the last line, it does not start another).
std::vector<std::string> lines(const std::string& text) {
  auto out = split(text, '\n');
  if (!out.empty() && out.back().empty()) out.pop_back();
  return out;
}

TEST(LabCases, ExpandsEveryCombinationOnceInTheDocumentedOrder) {
  // GIVEN 2 weight sets x 2 laws x 3 delays x 2 jitters x 1 loss x 2 repetitions, seed 7
  const CampaignConfig c = parse(
      "name: \"c\" mode: CAMPAIGN_REALTIME seed: 7 scenario { rate_hz: 500 }\n"
      "case_group { name: \"a\" weights { name: \"w1\" q_diag: 1 r_diag: 1 }\n"
      "  weights { name: \"w2\" q_diag: 2 r_diag: 1 } delay_periods: [0, 2, 5]\n"
      "  jitter { } jitter { uniform { width_ms: 1 } } repetitions: 2 }\n"
      "case_group { name: \"b\" law: CONTROLLER_MODIFIED weights { name: \"w1\" q_diag: 1 "
      "r_diag: 1 } }");
  const auto cases = quad::lab::expandCases(c);
  // THEN the count is the product, group a first, indices consecutive, names unique
  ASSERT_EQ(cases.size(), 2u * 2 * 3 * 2 * 2 + 1);
  ASSERT_EQ(static_cast<long>(cases.size()), c.total_cases);
  std::set<std::string> names;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    EXPECT_EQ(cases[i].index, static_cast<long>(i));
    names.insert(std::to_string(cases[i].group) + cases[i].name);
  }
  EXPECT_EQ(names.size(), cases.size());
  // ordered by weight set, law, delay, jitter, repetition
  EXPECT_EQ(cases[0].name, "law=classic weights=w1 delay=0 jitter=none loss=none rep=0");
  EXPECT_EQ(cases[1].repetition, 1u);
  EXPECT_EQ(cases[1].seed, 8u);
  EXPECT_EQ(cases[2].jitter.label, "uniform:1ms");
  EXPECT_EQ(cases[4].delay_periods, 2);
  EXPECT_DOUBLE_EQ(cases[4].delay_ms, 4.0);  // 2 periods at 500 Hz
  EXPECT_EQ(cases[12].law, ControllerKind::kModified);
  EXPECT_EQ(cases[24].weights.name, "w2");
  EXPECT_EQ(cases.back().group, 1);
  EXPECT_EQ(cases.back().law, ControllerKind::kModified);
}

CaseOutcome outcome(double deviation, double norm, long failsafe = 0,
                    std::optional<double> p99 = std::nullopt) {
  CaseOutcome o;
  o.max_attitude_deviation = deviation;
  o.final_attitude_norm = norm;
  o.failsafe_entries = failsafe;
  o.loop_latency_p99_ms = p99;
  o.converging = true;
  return o;
}

TEST(LabCriteria, UnsetCriteriaAreNotChecked) {
  const auto j = quad::lab::judge(PassCriteria{}, true, outcome(1e9, 1e9, 5));
  EXPECT_EQ(j.verdict, Verdict::kPass);
  EXPECT_FALSE(j.deviation.checked);
  EXPECT_FALSE(j.latency.checked);
  EXPECT_EQ(j.violations(), "");
}

TEST(LabCriteria, EachCriterionFailsJustAboveItsBoundAndPassesAtIt) {
  PassCriteria c;
  c.max_attitude_deviation = 0.5;
  c.max_final_attitude_norm = 0.1;
  c.no_failsafe = true;
  c.max_loop_latency_p99_ms = 2.0;
  EXPECT_EQ(quad::lab::judge(c, true, outcome(0.5, 0.1, 0, 2.0)).verdict, Verdict::kPass);
  const auto dev = quad::lab::judge(c, true, outcome(0.5000001, 0.1, 0, 2.0));
  EXPECT_EQ(dev.verdict, Verdict::kFail);
  EXPECT_FALSE(dev.deviation.pass);
  EXPECT_TRUE(dev.final_norm.pass);
  EXPECT_EQ(dev.violations(), "max_attitude_deviation: 0.5 > 0.5");
  EXPECT_FALSE(quad::lab::judge(c, true, outcome(0.1, 0.11, 0, 2.0)).final_norm.pass);
  const auto fs = quad::lab::judge(c, true, outcome(0.1, 0.01, 2, 2.0));
  EXPECT_EQ(fs.violations(), "no_failsafe: 2 failsafe entries");
  const auto lat = quad::lab::judge(c, true, outcome(0.1, 0.01, 0, 2.5));
  EXPECT_EQ(lat.violations(), "max_loop_latency_p99_ms: 2.5 > 2");
  const auto none = quad::lab::judge(c, true, outcome(0.1, 0.01, 0, std::nullopt));
  EXPECT_EQ(none.violations(), "max_loop_latency_p99_ms: no loop latency measured");
  // NaN never passes
  EXPECT_FALSE(quad::lab::judge(c, true, outcome(std::nan(""), 0.01, 0, 1.0)).deviation.pass);
}

TEST(LabCriteria, AStoppedRunFailsTheTrajectoryCriteriaAndAnInformativeCaseIsMarked) {
  PassCriteria c;
  c.max_attitude_deviation = 10;
  c.max_final_attitude_norm = 10;
  CaseOutcome o = outcome(0.0, 0.0);
  o.stop = Stop::kLeftEnvelope;
  o.stop_detail = "at t = 1.2 s";
  const auto must = quad::lab::judge(c, true, o);
  EXPECT_EQ(must.verdict, Verdict::kFail);
  EXPECT_THAT(must.violations(),
              HasSubstr("max_attitude_deviation: the run stopped early (left_envelope: at t = "
                        "1.2 s)"));
  EXPECT_EQ(quad::lab::judge(c, false, o).verdict, Verdict::kFailInformative);
  EXPECT_STREQ(quad::lab::toString(Verdict::kFailInformative), "FAIL-INFO");
}

TEST(LabFormat, AFailedRunIsAnErrorInTheTallyAndTheJunitReport) {
  // GIVEN an informative group whose only case's run failed, with no criteria at all
  const CampaignConfig c = parse(
      "name: \"e\" case_group { name: \"g\" must_pass: false law: CONTROLLER_CLASSIC weights "
      "{ name: \"w\" q_diag: 1 r_diag: 1 } }");
  CaseResult r;
  r.spec = quad::lab::expandCases(c).at(0);
  r.outcome.stop = Stop::kRuntimeError;
  r.outcome.stop_detail = "quad_plant exited 1: <no first control>";
  r.judgement = quad::lab::judge(c.groups[0].criteria, false, r.outcome);
  // THEN it is an error, not a pass, and the report says why
  EXPECT_EQ(r.judgement.verdict, Verdict::kError);
  const std::vector<CaseResult> results{r};
  EXPECT_EQ(quad::lab::tally(results).errors, 1);
  const std::string xml = quad::lab::junitXml(c, results);
  EXPECT_THAT(xml, HasSubstr("tests=\"1\" failures=\"0\" errors=\"1\" skipped=\"0\""));
  EXPECT_THAT(xml, HasSubstr("<error type=\"runtime\" message=\"quad_plant exited 1: &lt;no "
                             "first control&gt;\">"));
  EXPECT_THAT(quad::lab::resultsTable(c, results),
              HasSubstr("1 cases: 0 passed, 0 failed (must pass), 0 failed (informative), 1 "
                        "errors"));
}

TEST(LabFormat, MarginTableAndCsvShowTheRealtimeColumnsOnlyWhenMeasured) {
  quad::lab::MarginRow a;
  a.weights = "q100_r1";
  a.theory_periods = 3.69812;
  a.theory_critical_periods = 4;
  a.undelayed_converges = true;
  a.found = true;
  a.first_diverging = 4;
  a.runs = 5;
  quad::lab::MarginRow b = a;
  b.law = ControllerKind::kModified;
  b.found = false;  // nothing diverged up to the maximum
  // GIVEN no real-time measurement: no real-time columns, empty CSV fields
  std::string table = quad::lab::marginsTable({a, b}, 50, 0.0, 1000.0);
  EXPECT_THAT(table, Not(HasSubstr("d_rt")));
  EXPECT_THAT(table, ::testing::ContainsRegex("q100_r1 +modified .*\\| +> 50 +5 "));
  auto csv = lines(quad::lab::marginsCsv({a}, 1000.0));
  ASSERT_EQ(csv.size(), 2u);
  EXPECT_EQ(split(csv[0], ',').size(), split(csv[1], ',').size());
  EXPECT_THAT(csv[1], ::testing::EndsWith(",,,,,,,"));
  // WHEN the first row was measured in real time (diverging at 4 ms = 4 periods)
  a.realtime_measured = true;
  a.realtime_undelayed_converges = true;
  a.realtime_found = true;
  a.realtime_first_diverging_ms = 4;
  a.realtime_first_diverging_periods = 4;
  a.realtime_first_diverging_lag_periods = 4;
  a.realtime_runs = 5;
  table = quad::lab::marginsTable({a, b}, 50, 20.0, 1000.0);
  EXPECT_THAT(table, HasSubstr("d_rt[T]"));
  EXPECT_THAT(table, ::testing::ContainsRegex("q100_r1 +classic .*\\| +4 +4 +5 "));
  EXPECT_THAT(table, ::testing::ContainsRegex("q100_r1 +modified .*\\| +- +- +0 "));
  csv = lines(quad::lab::marginsCsv({a, b}, 1000.0));
  EXPECT_THAT(csv[1], ::testing::EndsWith(",1,1,4,4,4,5,0"));
  EXPECT_EQ(split(csv[0], ',').size(), split(csv[2], ',').size());
}

TEST(LabFormat, XmlEscapeHandlesMarkupQuotesAndControlCharacters) {
  EXPECT_EQ(quad::lab::xmlEscape("a<b>&\"c\"'d'"), "a&lt;b&gt;&amp;&quot;c&quot;&apos;d&apos;");
  EXPECT_EQ(quad::lab::xmlEscape(std::string("x\x01y\tz\n", 6)), "x?y\tz\n");
  EXPECT_EQ(quad::lab::xmlEscape("plain"), "plain");
}

TEST(LabFormat, FiguresUseSixSignificantDigitsAndSpellNonFinite) {
  EXPECT_EQ(quad::lab::formatFigure(0.123456789), "0.123457");
  EXPECT_EQ(quad::lab::formatFigure(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(quad::lab::formatFigure(std::nan("")), "nan");
}

/// Two groups, one must-pass case failing and one informative case failing.
struct Fixture {
  CampaignConfig campaign = parse(
      "name: \"fx\" case_group { name: \"strict\" law: CONTROLLER_CLASSIC weights { name: \"w\" "
      "q_diag: 1 r_diag: 1 } delay_periods: [0, 3] criteria { max_final_attitude_norm: 0.1 } }\n"
      "case_group { name: \"info\" must_pass: false law: CONTROLLER_MODIFIED weights { name: "
      "\"w\" q_diag: 1 r_diag: 1 } delay_periods: 9 criteria { max_final_attitude_norm: 0.1 } }");
  std::vector<CaseResult> results;
  Fixture() {
    const auto cases = quad::lab::expandCases(campaign);
    const double norms[] = {0.05, 0.2, 0.3};
    for (std::size_t i = 0; i < cases.size(); ++i) {
      CaseResult r;
      r.spec = cases[i];
      r.outcome = outcome(0.01 * static_cast<double>(i), norms[i]);
      r.outcome.wall_time_s = 0.25;
      const auto& g = campaign.groups[static_cast<std::size_t>(r.spec.group)];
      r.judgement = quad::lab::judge(g.criteria, g.must_pass, r.outcome);
      r.theory_margin_periods = 40.1218;
      results.push_back(r);
    }
  }
};

TEST(LabFormat, CsvHasOneRowPerCaseWithTheHeaderColumns) {
  const Fixture f;
  const auto rows = lines(quad::lab::casesCsv(f.campaign, f.results));
  ASSERT_EQ(rows.size(), 4u);
  const auto header = split(rows[0], ',');
  EXPECT_EQ(header.front(), "case");
  for (std::size_t i = 1; i < rows.size(); ++i) {
    EXPECT_EQ(split(rows[i], ',').size(), header.size()) << rows[i];
  }
  const auto col = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const auto r1 = split(rows[2], ',');
  EXPECT_EQ(r1[col("group")], "strict");
  EXPECT_EQ(r1[col("delay_periods")], "3");
  EXPECT_EQ(r1[col("final_attitude_norm")], "0.2");
  EXPECT_EQ(r1[col("final_norm_check")], "FAIL");
  EXPECT_EQ(r1[col("deviation_check")], "-");
  EXPECT_EQ(r1[col("loop_latency_p99_ms")], "");
  EXPECT_EQ(r1[col("verdict")], "FAIL");
  EXPECT_EQ(split(rows[3], ',')[col("verdict")], "FAIL-INFO");
  EXPECT_EQ(split(rows[1], ',')[col("verdict")], "PASS");
}

TEST(LabFormat, TableRowsCarryTheCsvFiguresAndEndWithTheTally) {
  const Fixture f;
  const auto table = lines(quad::lab::resultsTable(f.campaign, f.results));
  ASSERT_EQ(table.size(), 5u);
  EXPECT_EQ(table.back(), "3 cases: 1 passed, 1 failed (must pass), 1 failed (informative)");
  EXPECT_THAT(table[2], ::testing::MatchesRegex(
                            "1 +strict +classic +w +3 +3 +none +none +0 +none +1 +0 +0\\.01 +- "
                            "+0\\.2 +FAIL +0 +- +- +- +FAIL"));
}

TEST(LabFormat, JunitHasASuitePerGroupAFailureForMustPassAndSkippedForInformative) {
  const Fixture f;
  const std::string xml = quad::lab::junitXml(f.campaign, f.results);
  EXPECT_THAT(xml, HasSubstr("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites "
                             "name=\"fx\" tests=\"3\" failures=\"1\" errors=\"0\" skipped=\"1\""));
  EXPECT_THAT(xml, HasSubstr("<testsuite name=\"strict\" tests=\"2\" failures=\"1\" errors=\"0\" "
                             "skipped=\"0\" time=\"0.500\">"));
  EXPECT_THAT(xml, HasSubstr("<testsuite name=\"info\" tests=\"1\" failures=\"0\" errors=\"0\" "
                             "skipped=\"1\""));
  EXPECT_THAT(xml, HasSubstr("<testcase classname=\"fx.strict\" name=\"law=classic weights=w "
                             "delay=3 jitter=none loss=none rep=0\" time=\"0.250\">\n"
                             "      <failure type=\"criteria\" message=\"max_final_attitude_norm:"
                             " 0.2 &gt; 0.1\">"));
  EXPECT_THAT(xml, HasSubstr("<skipped message=\"informative case (must_pass: false) failed: "
                             "max_final_attitude_norm: 0.3 &gt; 0.1\"/>"));
  // one <failure>, balanced elements
  const auto count = [&](const std::string& s) {
    std::size_t n = 0;
    for (auto p = xml.find(s); p != std::string::npos; p = xml.find(s, p + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("<failure"), 1u);
  EXPECT_EQ(count("<testcase "), 3u);
  EXPECT_EQ(count("</testcase>"), 3u);
  EXPECT_EQ(count("<testsuite "), 2u);
  EXPECT_EQ(count("</testsuite>"), 2u);
}

TEST(LabOffline, TheUndelayedCaseEqualsItsReferenceAndADelayBeyondTheMarginDiverges) {
  // GIVEN q100_r1 (theoretical margin 3.7 periods) over 1 s
  const CampaignConfig c = parse(
      "name: \"c\" scenario { duration_s: 1 } case_group { name: \"g\" law: CONTROLLER_MODIFIED "
      "weights { name: \"q100_r1\" q_diag: 100 r_diag: 1 } delay_periods: [0, 2, 8] }");
  quad::lab::OfflineRunner runner(c);
  const auto cases = quad::lab::expandCases(c);
  const CaseOutcome d0 = runner.run(cases[0]);
  const CaseOutcome d2 = runner.run(cases[1]);
  const CaseOutcome d8 = runner.run(cases[2]);
  // THEN d = 0 is the reference itself: no deviation, converging
  EXPECT_EQ(d0.stop, Stop::kNone);
  EXPECT_EQ(d0.max_attitude_deviation, 0.0);
  EXPECT_TRUE(d0.converging);
  const auto& ref = runner.reference(ControllerKind::kModified, cases[0].weights);
  EXPECT_EQ(ref.x.size(), 1001u);
  EXPECT_EQ(d0.final_attitude_norm, ref.x.back().segment<6>(6).norm());
  // d = 2 (inside the margin) deviates but converges; d = 8 leaves the envelope
  EXPECT_GT(d2.max_attitude_deviation, 0.0);
  EXPECT_TRUE(d2.converging);
  EXPECT_EQ(d8.stop, Stop::kLeftEnvelope);
  EXPECT_FALSE(d8.converging);
  // the same case twice gives the same figures (deterministic)
  const CaseOutcome again = runner.run(cases[1]);
  EXPECT_EQ(again.max_attitude_deviation, d2.max_attitude_deviation);
  EXPECT_EQ(again.cost, d2.cost);
  // theory: the least attitude margin lies between 3 and 4 periods
  const double theory = runner.theoryMarginPeriods(ControllerKind::kModified, cases[0].weights);
  EXPECT_GT(theory, 3.0);
  EXPECT_LT(theory, 4.0);
}

TEST(LabOffline, AttitudeDeviationIsTheInfinityNormOverTheCommonRows) {
  quad::sim::Trajectory a, b;
  a.x.assign(3, quad::model::State::Zero());
  b.x.assign(2, quad::model::State::Zero());
  a.x[1](8) = 0.3;   // theta
  b.x[1](9) = -0.5;  // theta_dot
  a.x[2](6) = 7.0;   // beyond b's rows: not compared
  EXPECT_DOUBLE_EQ(quad::lab::attitudeDeviation(a, b), 0.5);
  EXPECT_EQ(quad::lab::attitudeDeviation(a, quad::sim::Trajectory{}), 0.0);
}

TEST(LabRealtime, TheCaseConfigCarriesScenarioLawWeightsAndInjectionAndValidates) {
  // GIVEN a real-time campaign at 500 Hz with a 6-period delay, 2 ms uniform jitter and loss
  const CampaignConfig c = parse(
      "name: \"rt\" mode: CAMPAIGN_REALTIME seed: 11 scenario { duration_s: 2 rate_hz: 500 "
      "initial_state: [0, 0, 0, 0, 1, 0, 0.5, 0, 0.25, 0, 0.1, 0] }\n"
      "case_group { name: \"g\" law: CONTROLLER_MODIFIED weights { name: \"w\" q_diag: "
      "[1, 2, 3, 4, 5, 6] r_diag: [7, 8, 9] } delay_periods: [0, 6] jitter { uniform { "
      "width_ms: 2 } } loss { independent { probability: 0.05 } } repetitions: 2 }");
  const auto cases = quad::lab::expandCases(c);
  ASSERT_EQ(cases.size(), 4u);
  const quad::lab::CaseSpec& s = cases[3];  // delay 6, repetition 1
  const quad::config::pb::SystemConfig m = quad::lab::realtimeCaseConfig(c, s);
  // THEN the config holds the scenario, the law, the weights and the injection
  EXPECT_EQ(m.loop().rate_hz(), 500.0);
  EXPECT_EQ(m.plant().mode(), quad::config::pb::PLANT_REALTIME);
  EXPECT_EQ(m.plant().duration_s(), 2.0);
  ASSERT_EQ(m.plant().initial_state_size(), 12);
  EXPECT_EQ(m.plant().initial_state(8), 0.25);
  EXPECT_EQ(m.controller().initial_controller(), quad::config::pb::CONTROLLER_MODIFIED);
  ASSERT_EQ(m.controller().weights().q_diag_size(), 6);
  EXPECT_EQ(m.controller().weights().q_diag(5), 6.0);
  EXPECT_EQ(m.controller().weights().r_diag(2), 9.0);
  EXPECT_EQ(m.injection().seed(), 12u);  // campaign seed + repetition
  EXPECT_FALSE(m.injection().has_state_to_controller());
  const auto& link = m.injection().control_to_plant();
  EXPECT_DOUBLE_EQ(link.delay_ms(), 12.0);  // 6 periods at 500 Hz
  EXPECT_EQ(link.jitter().uniform().width_ms(), 2.0);
  EXPECT_EQ(link.loss().independent().probability(), 0.05);
  // late controls up to (12 + 2) ms = 7 periods + 20 old are applied; the failsafe waits 7 more
  EXPECT_EQ(m.plant().max_control_age_periods(), 27u);
  EXPECT_EQ(m.plant().failsafe_after_periods(), 20u + 7u);
  // and it is a valid system config
  const auto typed = quad::config::validateSystemConfig(m, "case");
  EXPECT_EQ(typed.plant.max_control_age_periods, 27);
  ASSERT_TRUE(typed.injection.control_to_plant.has_value());
  EXPECT_EQ(typed.injection.control_to_plant->loss.kind, quad::impair::LossKind::kIndependent);
  EXPECT_NO_THROW(quad::config::parseSystemConfig(quad::lab::realtimeCaseConfigText(c, s), "t"));
}

TEST(LabRealtime, AnUndelayedCaseHasNoInjectionStageAndAFixedAgeIsKept) {
  const CampaignConfig c = parse(
      "name: \"rt\" mode: CAMPAIGN_REALTIME scenario { max_control_age_periods: 5 } "
      "case_group { name: \"g\" law: CONTROLLER_CLASSIC weights { name: \"w\" q_diag: 1 "
      "r_diag: 1 } }");
  const auto m = quad::lab::realtimeCaseConfig(c, quad::lab::expandCases(c).at(0));
  EXPECT_FALSE(m.injection().has_control_to_plant());
  EXPECT_EQ(m.plant().max_control_age_periods(), 5u);
  EXPECT_EQ(m.plant().failsafe_after_periods(), 20u);
  EXPECT_EQ(m.controller().initial_controller(), quad::config::pb::CONTROLLER_CLASSIC);
}

TEST(LabRealtime, JitterBoundsAreTheDocumentedOnes) {
  quad::impair::JitterConfig j;
  EXPECT_EQ(quad::lab::jitterBoundMs(j), 0.0);
  j.kind = quad::impair::JitterKind::kNormal;
  j.normal_stddev_ms = 1.5;
  EXPECT_EQ(quad::lab::jitterBoundMs(j), 6.0);
  j.kind = quad::impair::JitterKind::kSpikes;
  j.spike_max_ms = 40;
  EXPECT_EQ(quad::lab::jitterBoundMs(j), 40.0);
}

TEST(LabRealtime, ARealtimeOutcomeTakesTheRunsFiguresAndATerminalPlantStops) {
  const CampaignConfig c = parse(
      "name: \"rt\" mode: CAMPAIGN_REALTIME scenario { duration_s: 0.5 } case_group { name: "
      "\"g\" law: CONTROLLER_MODIFIED weights { name: \"w\" q_diag: 1 r_diag: 1 } }");
  quad::lab::OfflineRunner runner(c);
  const auto spec = quad::lab::expandCases(c).at(0);
  quad::lab::RealtimeRunResult run;
  run.trajectory = runner.reference(spec.law, spec.weights);  // as if flown exactly offline
  run.failsafe_entries = 0;
  run.loop_latency_p99_ms = 0.25;
  run.wall_time_s = 1.5;
  auto o = quad::lab::realtimeOutcome(run, runner, spec);
  EXPECT_EQ(o.stop, Stop::kNone);
  EXPECT_EQ(o.max_attitude_deviation, 0.0);
  EXPECT_TRUE(o.converging);
  EXPECT_EQ(*o.loop_latency_p99_ms, 0.25);
  EXPECT_EQ(o.wall_time_s, 1.5);
  run.failsafe_entries = 2;
  o = quad::lab::realtimeOutcome(run, runner, spec);
  EXPECT_EQ(o.failsafe_entries, 2);
  EXPECT_FALSE(o.converging);  // the hover failsafe is not the law under test
  run.failsafe_entries = 0;
  run.terminal = true;
  run.trajectory.left_envelope = true;
  o = quad::lab::realtimeOutcome(run, runner, spec);
  EXPECT_EQ(o.stop, Stop::kLeftEnvelope);
  EXPECT_THAT(o.stop_detail, HasSubstr("terminal safe state"));
  EXPECT_FALSE(o.converging);
}

}  // namespace
