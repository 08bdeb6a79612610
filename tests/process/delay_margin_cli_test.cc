// Process-level tests of sdre_delay_margin: --help, bad arguments, and the table for the fastest
// weight set of eq. (81), whose theory and measurement must agree to the period.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "process_util.h"

namespace {

using ::testing::ContainsRegex;
using ::testing::HasSubstr;

quad::testing::RunResult run(std::vector<std::string> args) {
  args.insert(args.begin(), QUAD_DELAY_MARGIN_BIN);
  return quad::testing::runToCompletion(args, {}, std::chrono::seconds(120));
}

class DelayMarginCli : public ::testing::Test {
 protected:
  quad::testing::ScopedTempDir tmp_{"delay_margin_"};
  std::string write(const std::string& name, const std::string& text) {
    const std::string path = tmp_.path() + "/" + name;
    std::ofstream(path) << text;
    return path;
  }
};

TEST_F(DelayMarginCli, HelpExitsZeroAndStatesBothDefinitions) {
  const auto r = run({"--help"});
  EXPECT_EQ(r.exit_code, 0);
  for (const char* word : {"--config", "--max-delay", "zero-order hold", "phase margin",
                           "bisection", "converges", "Exit status"}) {
    EXPECT_THAT(r.out, HasSubstr(word));
  }
}

TEST_F(DelayMarginCli, BadArgumentsExitTwoNamingTheOffender) {
  auto r = run({});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--config FILE is required"));
  const std::string cfg = write("a.pb.txt", "weights { name: \"a\" q_diag: 1 r_diag: 1 }\n");
  r = run({"--config", cfg, "--max-delay", "2.5"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--max-delay '2.5'"));
  r = run({"--config", cfg, "--max-delay", "10001"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--max-delay"));
}

TEST_F(DelayMarginCli, TheFastestWeightSetGoesUnstableAtFourPeriodsInTheoryAndMeasured) {
  // GIVEN Q = 100 I, R = I over 3 s at 1 kHz from eq. (82)
  const std::string cfg =
      write("fast.pb.txt",
            "weights { name: \"q100_r1\" q_diag: 100 r_diag: 1 }\nsimulation { duration_s: 3 }\n");
  const auto r = run({"--config", cfg, "--max-delay", "100"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // THEN both laws' rows give d_th = 4 and d_meas = 4 (theory tau = 3.70 periods on u2)
  EXPECT_THAT(r.out, ContainsRegex("q100_r1 +classic +\\| +3\\.70 .* 4 +\\| +4 +[0-9]+ "));
  EXPECT_THAT(r.out, ContainsRegex("q100_r1 +modified +\\| +3\\.70 .* 4 +\\| +4 +[0-9]+ "));
}

}  // namespace
