// quadlab on a small CAMPAIGN_REALTIME campaign: quad_controller and quad_plant over real Fast
// DDS (domain 200), the delay and jitter injected on the controls, the figures from the real
// runs in the table, cases.csv and junit.xml.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "process_util.h"

namespace {

using ::testing::HasSubstr;

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::stringstream s(text);
  std::string field;
  while (std::getline(s, field, sep)) out.push_back(field);
  if (!text.empty() && text.back() == sep && sep != '\n') out.emplace_back();
  return out;
}

TEST(QuadlabRealtime, FliesEachCaseOverDdsWithItsInjectionAndJudgesTheRealFigures) {
  // GIVEN two real-time cases of 2 s at 1 kHz, modified law, Q = I, R = I (margin 40 periods):
  // a must-pass undelayed one judged by its deviation from the offline run, and an informative
  // one with 5 periods (5 ms) of delay plus U[0, 2] ms of jitter on the controls whose latency
  // bound of 1 ms it cannot meet. (No must-pass failsafe criterion: a host stall of this shared
  // VM longer than the failsafe's 20 ms enters it.)
  quad::testing::ScopedTempDir tmp("quadlab_rt_");
  const std::string spec = tmp.path() + "/rt.pb.txt";
  std::ofstream(spec)
      << "name: \"rt\" mode: CAMPAIGN_REALTIME scenario { duration_s: 2 }\n"
         "case_group { name: \"nominal\" law: CONTROLLER_MODIFIED weights { name: \"q1_r1\" "
         "q_diag: 1 r_diag: 1 } criteria { max_attitude_deviation: 1 } }\n"
         "case_group { name: \"latency\" must_pass: false law: CONTROLLER_MODIFIED weights { "
         "name: \"q1_r1\" q_diag: 1 r_diag: 1 } delay_periods: 5 jitter { uniform { width_ms: 2 "
         "} } criteria { no_failsafe: true max_loop_latency_p99_ms: 1 } }\n";
  const std::string out = tmp.path() + "/out";
  const auto r = quad::testing::runToCompletion(
      {QUAD_QUADLAB_BIN, "--campaign", spec, "--out", out, "--domain", "200", "--bin-dir",
       QUAD_SERVICES_BIN_DIR, "--profiles", QUAD_PROFILES_FILE},
      {}, std::chrono::seconds(120));
  // THEN it exits 0: the must-pass case passed, the informative one failed as expected
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_THAT(r.out, HasSubstr("2 cases: 1 passed, 0 failed (must pass), 1 failed (informative)"));
  const auto csv = split(quad::testing::readFile(out + "/cases.csv"), '\n');
  ASSERT_EQ(csv.size(), 3u);
  const auto header = split(csv[0], ',');
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  const auto nominal = split(csv[1], ',');
  const auto delayed = split(csv[2], ',');
  // the undelayed run flew the whole scenario close to the offline run
  EXPECT_EQ(nominal[col["stop"]], "none");
  EXPECT_LT(std::stod(nominal[col["max_attitude_deviation"]]), 1.0);
  EXPECT_EQ(nominal[col["deviation_check"]], "PASS");
  EXPECT_EQ(nominal[col["verdict"]], "PASS");
  EXPECT_FALSE(nominal[col["loop_latency_p99_ms"]].empty());
  // the delayed run's loop latency includes the injected 5 ms (plus up to 2 ms of jitter)
  EXPECT_EQ(delayed[col["jitter"]], "uniform:2ms");
  EXPECT_EQ(delayed[col["delay_ms"]], "5");
  EXPECT_GE(std::stod(delayed[col["loop_latency_p99_ms"]]), 5.0);
  EXPECT_EQ(delayed[col["latency_check"]], "FAIL");
  EXPECT_EQ(delayed[col["verdict"]], "FAIL-INFO");
  // the failsafe criterion is judged on the plant's own count
  EXPECT_EQ(delayed[col["failsafe_check"]],
            delayed[col["failsafe_entries"]] == "0" ? "PASS" : "FAIL");
  // and the JUnit report shows it as skipped with the latency violation
  const std::string xml = quad::testing::readFile(out + "/junit.xml");
  EXPECT_THAT(xml, HasSubstr("<skipped message=\"informative case (must_pass: false) failed: "));
  EXPECT_THAT(xml, HasSubstr("max_loop_latency_p99_ms: "));
  EXPECT_THAT(xml, HasSubstr("<property name=\"mode\" value=\"realtime\"/>"));
  // each run kept its files
  EXPECT_TRUE(std::ifstream(out + "/runs/case_1/trajectory.csv").good());
  EXPECT_THAT(quad::testing::readFile(out + "/runs/case_1/system.pb.txt"),
              HasSubstr("delay_ms: 5"));
}

}  // namespace
