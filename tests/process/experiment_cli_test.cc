// Process-level tests of the sdre_experiment command: it is run as a real process on the
// shipped config and on broken inputs, and its files, output and exit codes are checked.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "process_util.h"

namespace {

using ::testing::HasSubstr;

struct RunResult {
  int exit_code;
  std::string output;  // stdout and stderr
};

// Runs sdre_experiment with the space-separated `args`.
RunResult run(const std::string& args) {
  std::vector<std::string> argv = {QUAD_EXPERIMENT_BIN};
  std::istringstream words(args);
  for (std::string w; words >> w;) argv.push_back(w);
  const auto r = quad::testing::runToCompletion(argv, {}, std::chrono::seconds(120));
  return {r.exit_code, r.out + r.err};
}

// A fresh directory, removed with its contents when the test program exits.
std::string tempDir() {
  static std::vector<std::unique_ptr<quad::testing::ScopedTempDir>> dirs;
  dirs.push_back(std::make_unique<quad::testing::ScopedTempDir>("sdre_experiment_"));
  return dirs.back()->path();
}

std::vector<std::vector<double>> readCsv(const std::string& path, std::string* header) {
  std::ifstream f(path);
  std::vector<std::vector<double>> rows;
  std::getline(f, *header);
  std::string line;
  while (std::getline(f, line)) {
    std::vector<double> row;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) row.push_back(std::stod(cell));
    rows.push_back(row);
  }
  return rows;
}

const std::string kPaperConfig =
    std::string(QUAD_SOURCE_DIR) + "/deploy/config/paper_experiment.pb.txt";

TEST(ExperimentCli, ReproducesThePaperRunsAsCsvAndSummary) {
  const std::string out = tempDir();
  ASSERT_FALSE(out.empty());
  const RunResult r = run("--config " + kPaperConfig + " --out " + out + "/runs");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* name : {"q1_r100", "q1_r1", "q100_r1"}) {
    EXPECT_THAT(r.output, HasSubstr(name));
    for (const char* method : {"classic", "modified"}) {
      SCOPED_TRACE(std::string(name) + "_" + method);
      std::string header;
      const auto rows = readCsv(out + "/runs/" + name + "_" + method + ".csv", &header);
      EXPECT_EQ(header, "t,x1,x2,x3,x4,x5,x6,x7,x8,x9,x10,x11,x12,u1,u2,u3,u4");
      ASSERT_EQ(rows.size(), 5001u);  // t = 0, 1 ms, ..., 5 s
      for (const auto& row : rows) ASSERT_EQ(row.size(), 17u);
      // Eq. (82) initial state, and the final time.
      EXPECT_DOUBLE_EQ(rows.front()[7], M_PI / 4);
      EXPECT_DOUBLE_EQ(rows.front()[9], M_PI / 2);
      EXPECT_DOUBLE_EQ(rows.front()[11], 3 * M_PI / 4);
      EXPECT_NEAR(rows.back()[0], 5.0, 1e-9);
      // The attitude has converged by the end.
      double norm2 = 0;
      for (int i = 7; i <= 12; ++i) norm2 += rows.back()[i] * rows.back()[i];
      EXPECT_LT(std::sqrt(norm2), 0.06);
    }
  }
  EXPECT_THAT(r.output, HasSubstr("stability report"));
  // The summary rows: weights, method, then 10 numeric columns; check what is not timing.
  std::istringstream lines(r.output);
  std::string line;
  int rows = 0;
  while (std::getline(lines, line)) {
    std::istringstream cols(line);
    std::string weights, method;
    double final_norm, settle, cost, peak_u, peak_u1, max_diff, med, p99, nk, total;
    if (!(cols >> weights >> method) || (method != "classic" && method != "modified")) continue;
    ASSERT_TRUE(cols >> final_norm >> settle >> cost >> peak_u >> peak_u1 >> max_diff >> med >>
                p99 >> nk >> total)
        << line;
    ++rows;
    SCOPED_TRACE(line);
    EXPECT_LT(final_norm, 0.06);
    EXPECT_GT(settle, 0.0);
    EXPECT_LT(settle, 5.0);
    EXPECT_GT(cost, 0.0);
    EXPECT_LT(max_diff, 0.05);  // classic vs modified, rad
    EXPECT_LE(peak_u1, 20.0);   // max_thrust of the config
    if (method == "classic") {
      EXPECT_GE(nk, 1.0);  // at least one Lyapunov solve per step
    } else {
      EXPECT_EQ(nk, 0.0);  // the modified law solves no Riccati equation per step
    }
  }
  EXPECT_EQ(rows, 6);
}

TEST(ExperimentCli, AppliesTheConfiguredControlDelay) {
  // GIVEN the modified law (its control depends on the state alone) with a delay of 5 steps
  const std::string out = tempDir();
  const std::string cfg = out + "/delay.pb.txt";
  std::ofstream(cfg) << "weights { name: \"w\" q_diag: 1 r_diag: 1 }\n"
                        "simulation { duration_s: 0.1 delay_periods: 5 }\n";
  const RunResult r = run("--config " + cfg + " --out " + out + "/runs");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("control delay 5 steps"));
  std::string header;
  const auto rows = readCsv(out + "/runs/w_modified.csv", &header);
  ASSERT_EQ(rows.size(), 101u);
  // THEN rows 0..5 hold the first control, and the state moves under it
  for (std::size_t k = 1; k <= 5; ++k) {
    for (int i = 13; i < 17; ++i) EXPECT_EQ(rows[k][i], rows[0][i]) << "row " << k;
  }
  EXPECT_NE(rows[6][14], rows[0][14]);
  EXPECT_NE(rows[5][7], rows[0][7]);
}

TEST(ExperimentCli, HelpExitsZeroAndDescribesTheFlags) {
  const RunResult r = run("--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("--config FILE"));
  EXPECT_THAT(r.output, HasSubstr("--out DIR"));
}

TEST(ExperimentCli, MissingOrUnknownArgumentsExitTwo) {
  EXPECT_EQ(run("").exit_code, 2);
  EXPECT_EQ(run("--config " + kPaperConfig).exit_code, 2);
  const RunResult r = run("--config " + kPaperConfig + " --out /tmp --speed 3");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("unknown argument '--speed'"));
}

TEST(ExperimentCli, BadOrUnusableWeightsExitTwoNamingTheField) {
  const std::string dir = tempDir();
  const std::string path = dir + "/bad.pb.txt";
  const struct {
    const char* text;
    const char* field;
  } cases[] = {
      {"weights { name: \"w\" q_diag: 1 r_diag: -3 }\n", "weights[0].r_diag[0]"},
      // psi unweighted: (Q, A1) not detectable, which the laws cannot use.
      {"weights { name: \"w\" q_diag: [1, 1, 1, 1, 0, 1] r_diag: 1 }\n", "weights[0].q_diag[4]"},
  };
  for (const auto& c : cases) {
    std::ofstream(path) << c.text;
    const RunResult r = run("--config " + path + " --out " + dir);
    EXPECT_EQ(r.exit_code, 2) << c.text;
    EXPECT_THAT(r.output, HasSubstr(c.field));
  }
}

// GIVEN a long experiment WHEN it gets SIGINT THEN it ends at once (a batch tool keeps the
// default action: nothing to shut down cleanly, no signal is swallowed).
TEST(ExperimentCli, SigintEndsALongRun) {
  const std::string dir = tempDir();
  const std::string path = dir + "/long.pb.txt";
  std::ofstream(path) << "weights { name: \"w\" q_diag: 1 r_diag: 1 }\n"
                      << "simulation { duration_s: 1000 dt_s: 0.001 }\n";
  quad::testing::ChildProcess child;
  child.start({QUAD_EXPERIMENT_BIN, "--config", path, "--out", dir}, {}, dir + "/out",
              dir + "/err");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  child.signal(SIGINT);
  const auto status = child.waitFor(std::chrono::seconds(10));
  ASSERT_TRUE(status.has_value()) << "still running 10 s after SIGINT";
  EXPECT_EQ(*status, 128 + SIGINT);
}

TEST(ExperimentCli, MissingConfigFileExitsTwo) {
  const RunResult r = run("--config /nonexistent/x.pb.txt --out /tmp");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("/nonexistent/x.pb.txt"));
}

}  // namespace
