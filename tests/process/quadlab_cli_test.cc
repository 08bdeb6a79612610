// Process-level tests of quadlab on small deterministic campaigns: exit statuses, the printed
// table against DIR/cases.csv, the JUnit XML structure, the margin table, and bad specs.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "process_util.h"

namespace {

using ::testing::HasSubstr;

quad::testing::RunResult run(std::vector<std::string> args) {
  args.insert(args.begin(), QUAD_QUADLAB_BIN);
  return quad::testing::runToCompletion(args, {}, std::chrono::seconds(60));
}

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::stringstream s(text);
  std::string field;
  while (std::getline(s, field, sep)) out.push_back(field);
  if (!text.empty() && text.back() == sep && sep != '\n') out.emplace_back();
  return out;
}

std::vector<std::string> words(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  std::string w;
  while (s >> w) out.push_back(w);
  return out;
}

std::size_t count(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (auto p = text.find(needle); p != std::string::npos; p = text.find(needle, p + 1)) ++n;
  return n;
}

// q100_r1 (theoretical margin 3.7 periods) over 1 s: d = 0 and 2 converge, d = 8 leaves the
// envelope.
const std::string kWeights = "weights { name: \"q100_r1\" q_diag: 100 r_diag: 1 }";
std::string campaign(const std::string& strict_delays) {
  return "name: \"tiny\"\nscenario { duration_s: 1 }\n"
         "case_group { name: \"strict\" " +
         kWeights + " delay_periods: [" + strict_delays +
         "] criteria { max_attitude_deviation: 2 no_failsafe: true } }\n"
         "case_group { name: \"info\" must_pass: false law: CONTROLLER_CLASSIC " +
         kWeights + " delay_periods: 8 criteria { max_final_attitude_norm: 1 } }\n";
}

class QuadlabCli : public ::testing::Test {
 protected:
  quad::testing::ScopedTempDir tmp_{"quadlab_"};
  std::string write(const std::string& name, const std::string& text) {
    const std::string path = tmp_.path() + "/" + name;
    std::ofstream(path) << text;
    return path;
  }
  std::string out(const std::string& name) { return tmp_.path() + "/" + name; }
};

TEST_F(QuadlabCli, HelpExitsZeroAndStatesModesCriteriaOutputsAndExitStatus) {
  const auto r = run({"--help"});
  EXPECT_EQ(r.exit_code, 0);
  for (const char* word :
       {"--campaign", "--out", "--bin-dir", "--domain", "--profiles", "CAMPAIGN_DETERMINISTIC",
        "CAMPAIGN_REALTIME", "max_attitude_deviation", "no_failsafe", "cases.csv", "junit.xml",
        "margins.csv", "<skipped>", "Exit status", "[ms]", "[rad, rad/s]"}) {
    EXPECT_THAT(r.out, HasSubstr(word));
  }
}

TEST_F(QuadlabCli, BadArgumentsAndBadSpecsExitTwoNamingTheOffender) {
  auto r = run({});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--campaign FILE is required"));
  r = run({"--campaign", out("none.pb.txt")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("none.pb.txt: cannot read campaign config"));
  r = run({"--campaign",
           write("bad.pb.txt",
                 "name: \"b\" case_group { name: \"g\" "
                 "delay_periods: 20000 }"),
           "--out", out("o")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("bad.pb.txt: case_group[0].delay_periods[0] = 20000: must be in "
                               "[0, 10000]"));
  r = run({"--campaign", write("rt.pb.txt",
                               "name: \"b\" case_group { name: \"g\" jitter { "
                               "normal { stddev_ms: 1 } } }")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("case_group[0].jitter: CAMPAIGN_REALTIME only"));
  r = run({"--campaign", write("ok.pb.txt", campaign("0")), "--domain", "300"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--domain '300': must be a whole number in [0, 232]"));
  EXPECT_FALSE(std::ifstream(out("o") + "/cases.csv").good());
}

TEST_F(QuadlabCli, PassingCampaignExitsZeroAndItsTableCsvAndJunitAgree) {
  // GIVEN must-pass delays 0 and 2 (inside the margin), and one informative case beyond it
  const auto r = run({"--campaign", write("c.pb.txt", campaign("0, 2")), "--out", out("o")});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  // THEN the CSV has one row per case (2 laws x 2 delays + 1)
  const auto csv = split(quad::testing::readFile(out("o") + "/cases.csv"), '\n');
  ASSERT_EQ(csv.size(), 6u);
  const auto header = split(csv[0], ',');
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  // and every table row shows the CSV's fields, in the table's column order
  const std::vector<std::string> shown = {"case",
                                          "group",
                                          "law",
                                          "weights",
                                          "delay_periods",
                                          "delay_ms",
                                          "jitter",
                                          "loss",
                                          "rep",
                                          "stop",
                                          "converging",
                                          "cost",
                                          "max_attitude_deviation",
                                          "deviation_check",
                                          "final_attitude_norm",
                                          "final_norm_check",
                                          "failsafe_entries",
                                          "failsafe_check",
                                          "loop_latency_p99_ms",
                                          "latency_check",
                                          "verdict"};
  std::vector<std::vector<std::string>> table;
  for (const auto& line : split(r.out, '\n')) {
    const auto w = words(line);
    if (w.size() == shown.size() && std::regex_match(w[0], std::regex("[0-9]+"))) {
      table.push_back(w);
    }
  }
  ASSERT_EQ(table.size(), 5u) << r.out;
  for (std::size_t i = 0; i < table.size(); ++i) {
    const auto row = split(csv[i + 1], ',');
    ASSERT_EQ(row.size(), header.size());
    for (std::size_t k = 0; k < shown.size(); ++k) {
      const std::string expected = row[col.at(shown[k])].empty() ? "-" : row[col.at(shown[k])];
      EXPECT_EQ(table[i][k], expected) << "case " << i << " column " << shown[k];
    }
  }
  EXPECT_EQ(split(csv[1], ',')[col["max_attitude_deviation"]], "0");  // d = 0 is the reference
  EXPECT_EQ(split(csv[5], ',')[col["stop"]], "left_envelope");
  EXPECT_EQ(split(csv[5], ',')[col["verdict"]], "FAIL-INFO");
  EXPECT_THAT(r.out, HasSubstr("5 cases: 4 passed, 0 failed (must pass), 1 failed (informative)"));
  EXPECT_THAT(r.out, HasSubstr("\nfailed=0\n"));
  // and the JUnit report has one suite per group, one testcase per case, no failure
  const std::string xml = quad::testing::readFile(out("o") + "/junit.xml");
  EXPECT_EQ(xml.rfind("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"tiny\" "
                      "tests=\"5\" failures=\"0\" errors=\"0\" skipped=\"1\"",
                      0),
            0u);
  EXPECT_EQ(count(xml, "<testsuite "), 2u);
  EXPECT_EQ(count(xml, "</testsuite>"), 2u);
  EXPECT_EQ(count(xml, "<testcase "), 5u);
  EXPECT_EQ(count(xml, "</testcase>"), 5u);
  EXPECT_EQ(count(xml, "<failure"), 0u);
  EXPECT_EQ(count(xml, "<skipped "), 1u);
  EXPECT_THAT(xml, HasSubstr("<testsuite name=\"strict\" tests=\"4\" failures=\"0\""));
  EXPECT_THAT(xml, HasSubstr("<testsuite name=\"info\" tests=\"1\" failures=\"0\" errors=\"0\" "
                             "skipped=\"1\""));
  EXPECT_THAT(xml, HasSubstr("informative case (must_pass: false) failed: "
                             "max_final_attitude_norm: the run stopped early (left_envelope"));
  EXPECT_FALSE(std::ifstream(out("o") + "/margins.csv").good());  // no margin block
}

TEST_F(QuadlabCli, AFailingMustPassCaseExitsOneWithAFailureElement) {
  // GIVEN the must-pass group also flies d = 8, beyond the margin
  const auto r = run({"--campaign", write("c.pb.txt", campaign("0, 8")), "--out", out("o")});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_THAT(r.out, HasSubstr("\nfailed=2\n"));
  const std::string xml = quad::testing::readFile(out("o") + "/junit.xml");
  EXPECT_THAT(xml, HasSubstr("failures=\"2\""));
  EXPECT_EQ(count(xml, "<failure "), 2u);
  EXPECT_THAT(xml, HasSubstr("<testcase classname=\"tiny.strict\" name=\"law=classic "
                             "weights=q100_r1 delay=8 jitter=none loss=none rep=0\""));
  EXPECT_THAT(xml, HasSubstr("<failure type=\"criteria\" message=\"max_attitude_deviation: the "
                             "run stopped early (left_envelope: at t = "));
}

TEST_F(QuadlabCli, MarginBlockWritesTheTableWithTheoryBesideTheBisection) {
  const auto r = run({"--campaign",
                      write("m.pb.txt",
                            "name: \"m\" scenario { duration_s: 1 } case_group { "
                            "name: \"g\" law: CONTROLLER_MODIFIED " +
                                kWeights + " }\nmargin { " + kWeights + " max_delay_periods: 50 }"),
                      "--out", out("o")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // THEN both laws' rows: theory 3.7 periods (d_th = 4), measured d_meas = 4
  EXPECT_THAT(r.out,
              ::testing::ContainsRegex("q100_r1 +classic +\\| +3\\.698[0-9]* .* 4 .*\\| +4 "));
  EXPECT_THAT(r.out,
              ::testing::ContainsRegex("q100_r1 +modified +\\| +3\\.698[0-9]* .* 4 .*\\| +4 "));
  const auto csv = split(quad::testing::readFile(out("o") + "/margins.csv"), '\n');
  ASSERT_EQ(csv.size(), 3u);
  EXPECT_EQ(csv[0].rfind("law,weights,rate_hz,theory_margin_periods,", 0), 0u);
  EXPECT_THAT(csv[1], ::testing::MatchesRegex("classic,q100_r1,1000,3\\.698[0-9]*,3\\.698[0-9]*,4,"
                                              ".*,1,1,4,[0-9]+,.*"));
}

TEST_F(QuadlabCli, AnUnwritableOutputFolderIsARuntimeFailure) {
  const std::string file = write("not_a_folder", "x");
  const auto r = run({"--campaign", write("c.pb.txt", campaign("0")), "--out", file});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_THAT(r.err, HasSubstr("quadlab: cannot create folder '" + file + "'"));
}

}  // namespace
