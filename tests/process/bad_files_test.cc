// Bad files given to every DDS service (quad_plant, quad_controller, quad_monitor, quadctl) and
// to quad_runlog: each is a bad argument or config (exit 2) with a message naming the file and
// why, never a raw library exception or a runtime failure (exit 1). None of these runs gets as
// far as joining a domain; the domain ids are this test's own anyway (150..151).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "process_util.h"

namespace {

using namespace std::chrono_literals;
using quad::testing::RunResult;
using quad::testing::runToCompletion;
using ::testing::HasSubstr;
using ::testing::Not;

constexpr const char* kDomain = "150";

struct Service {
  const char* name;
  std::vector<std::string> argv;  // the program and the arguments it needs besides the flags
};

class BadFiles : public ::testing::Test {
 protected:
  std::vector<Service> services() const {
    return {{"quad_plant", {QUAD_PLANT_BIN}},
            {"quad_controller", {QUAD_CONTROLLER_BIN}},
            {"quad_monitor", {QUAD_MONITOR_BIN, "--log", dir_ + "/m.qlog"}},
            {"quadctl", {QUAD_QUADCTL_BIN, "--timeout", "1", "status"}}};
  }
  RunResult run(const Service& s, const std::vector<std::string>& flags,
                const quad::testing::EnvVars& env = {}) const {
    std::vector<std::string> argv = {s.argv[0], "--domain", kDomain};
    argv.insert(argv.end(), flags.begin(), flags.end());
    argv.insert(argv.end(), s.argv.begin() + 1, s.argv.end());
    return runToCompletion(argv, env, 30s);
  }
  std::string write(const std::string& name, const std::string& bytes) const {
    const std::string path = dir_ + "/" + name;
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
  }
  static std::string randomBytes(std::size_t n, uint32_t seed) {
    std::mt19937 gen(seed);
    std::string s(n, '\0');
    for (char& c : s) c = static_cast<char>(gen() & 0xFF);
    return s;
  }

  quad::testing::ScopedTempDir tmp_{"quad_bad_files_"};
  const std::string dir_ = tmp_.path();
};

// GIVEN a --config that is a directory, fails to read (/proc/self/mem: EIO at offset 0) or never
// ends (/dev/zero) WHEN any service starts THEN exit 2 naming the file and why, never the raw
// basic_filebuf::underflow exception of a stream read.
TEST_F(BadFiles, UnreadableConfigExitsTwoInEveryService) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {dir_, "is a directory"},
      {"/proc/self/mem", "read error: "},
      {"/dev/zero", "longer than 1048576 bytes"}};
  for (const Service& s : services()) {
    for (const auto& [path, why] : cases) {
      const RunResult r = run(s, {"--config", path});
      EXPECT_EQ(r.exit_code, 2) << s.name << " " << path << ": " << r.err;
      EXPECT_THAT(r.err, HasSubstr(path + ": cannot read system config: " + why)) << s.name;
      EXPECT_THAT(r.err, Not(HasSubstr("basic_filebuf"))) << s.name;
    }
  }
}

// GIVEN a config file that sets no field WHEN any service starts THEN it refuses it (exit 2)
// naming the file: running on the defaults is what omitting --config means.
TEST_F(BadFiles, EmptyConfigFileIsRefusedInEveryService) {
  const std::string empty = write("empty.pb.txt", "");
  const std::string comments = write("comments.pb.txt", "# nothing set here\n\n");
  for (const Service& s : services()) {
    for (const std::string& file : {empty, comments}) {
      const RunResult r = run(s, {"--config", file});
      EXPECT_EQ(r.exit_code, 2) << s.name << " " << file << ": " << r.err;
      EXPECT_THAT(r.err, HasSubstr(file + ": sets no field")) << s.name;
      EXPECT_THAT(r.err, HasSubstr("omit --config")) << s.name;
    }
  }
}

// GIVEN a --profiles file (or $QUAD_DDS_PROFILES) that is garbage, empty, binary, a directory or
// XML without the participant profile WHEN any service starts THEN exit 2 naming the source and
// the file, with Fast DDS's own parser messages on stderr (stdout stays the summary's).
TEST_F(BadFiles, BadProfilesFileExitsTwoInEveryService) {
  const std::vector<std::string> files = {
      write("garbage.xml", "<?xml version=\"1.0\"?>\n<profiles><x>\n"),
      write("empty.xml", ""),
      write("binary.xml", randomBytes(4096, 7)),
      write("other.xml",
            "<?xml version=\"1.0\"?>\n<profiles xmlns=\"http://www.eprosima.com/XMLSchemas/"
            "fastRTPS_Profiles\"><participant profile_name=\"other\"><rtps/></participant>"
            "</profiles>\n"),
      dir_,
  };
  for (const Service& s : services()) {
    for (const std::string& file : files) {
      const RunResult r = run(s, {"--profiles", file});
      EXPECT_EQ(r.exit_code, 2) << s.name << " " << file << ": " << r.err;
      EXPECT_THAT(r.err, HasSubstr("--profiles = '" + file + "'")) << s.name;
      EXPECT_TRUE(r.out.empty()) << s.name << " " << file << ": " << r.out;
    }
    const RunResult env = run(s, {}, {{"QUAD_DDS_PROFILES", files[0]}});
    EXPECT_EQ(env.exit_code, 2) << s.name << ": " << env.err;
    EXPECT_THAT(env.err, HasSubstr("$QUAD_DDS_PROFILES = '" + files[0] + "'")) << s.name;
  }
}

// GIVEN an initial state far outside the physical ranges WHEN the plant starts THEN exit 2
// naming the entry and its range.
TEST_F(BadFiles, InitialStateOutsideThePhysicalRangesExitsTwo) {
  const std::string cfg =
      write("x0.pb.txt", "plant { initial_state: [0, 0, 0, 0, 1e308, 0, 0, 0, 0, 0, 0, 0] }\n");
  const RunResult r = run(services()[0], {"--config", cfg});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("plant.initial_state[4] = 1e+308: must be in [-1000, 1000] [m]"));
}

// GIVEN random bytes as a run log WHEN quad_runlog reads it THEN exit 2, "is not a run log";
// GIVEN an empty file THEN a warning and exit 0.
TEST_F(BadFiles, RunlogRefusesAFileThatIsNotARunLogAndWarnsOnAnEmptyOne) {
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    const std::string file =
        write("random" + std::to_string(seed) + ".qlog", randomBytes(1000 * seed, seed));
    for (const std::vector<std::string>& argv :
         {std::vector<std::string>{QUAD_RUNLOG_BIN, "summary", file},
          {QUAD_RUNLOG_BIN, "csv", file, dir_ + "/csv"}}) {
      const RunResult r = runToCompletion(argv, {}, 30s);
      EXPECT_EQ(r.exit_code, 2) << argv[1] << " " << file << ": " << r.err;
      EXPECT_THAT(r.err, HasSubstr("'" + file + "' is not a run log: ")) << argv[1];
    }
  }
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/csv"));
  const std::string config = write("config.pb.txt", "vehicle_id: 3\n");
  const RunResult text = runToCompletion({QUAD_RUNLOG_BIN, "summary", config}, {}, 30s);
  EXPECT_EQ(text.exit_code, 2) << text.err;
  EXPECT_THAT(text.err, HasSubstr("is not a run log"));

  const std::string empty = write("empty.qlog", "");
  const RunResult r = runToCompletion({QUAD_RUNLOG_BIN, "summary", empty}, {}, 30s);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("warning: '" + empty + "' is empty"));
  EXPECT_EQ(quad::testing::parseKeyValues(r.out)["records_written"], "0");
}

}  // namespace
