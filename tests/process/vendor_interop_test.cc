// Another DDS vendor reads the topics (docs/architecture.md, IDL contract): a Cyclone DDS reader
// built with Cyclone's idlc from the project's own idl/ (tests/tools/cyclone/quad_cyclone_reader)
// reads every topic of a flight of the services, without DDS-Security, and decodes every sample
// it reads to valid contents. The services accept it as a participant without an IDL contract.
// Real Fast DDS and real Cyclone DDS over UDP, domain 109.

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "process_util.h"
#include "summary_util.h"

namespace {

using quad::testing::ChildProcess;
using quad::testing::number;
using quad::testing::parseKeyValues;
using quad::testing::readFile;
using quad::testing::runToCompletion;
using quad::testing::ScopedTempDir;
using quad::testing::waitForFileContains;
using namespace std::chrono_literals;

// GIVEN a controller, the Cyclone reader and a 1 kHz plant on one domain, without
// DDS-Security WHEN an operator swaps the law twice, and then the plant and the reader are
// stopped THEN the reader has read states, controls,
// swap requests, controller statuses and plant reports of vehicle 1, none of them invalid, and
// the plant and the controller count it as a participant without an IDL contract.
TEST(VendorInteropTest, ACycloneDdsReaderBuiltFromTheIdlReadsEveryTopic) {
  ScopedTempDir dir("quad_interop_");
  const std::vector<std::string> common = {"--domain", "109", "--insecure", "--profiles",
                                           QUAD_PROFILES_FILE};
  auto with = [&](std::vector<std::string> argv) {
    argv.insert(argv.end(), common.begin(), common.end());
    return argv;
  };
  ChildProcess controller, reader, plant;
  controller.start(with({QUAD_CONTROLLER_BIN}), {}, dir.path() + "/controller.out",
                   dir.path() + "/controller.err");
  // Both fly and read until stopped below (their own limits only bound a failed test): each
  // swap needs states to flow, however long a quadctl takes to start (an instrumented build).
  reader.start({QUAD_CYCLONE_READER_BIN, "--domain", "109", "--vehicle", "1", "--seconds", "120"},
               {}, dir.path() + "/reader.out", dir.path() + "/reader.err");
  std::this_thread::sleep_for(1s);  // the reader on the domain before the first state
  plant.start(with({QUAD_PLANT_BIN, "--duration", "120"}), {}, dir.path() + "/plant.out",
              dir.path() + "/plant.err");
  ASSERT_TRUE(waitForFileContains(dir.path() + "/controller.err", "state writer matched", 30s))
      << readFile(dir.path() + "/controller.err");
  // Two requests: a reader of another participant may match a new writer after its first
  // (volatile) sample; the test asks for one of the two.
  for (const char* law : {"modified", "classic"}) {
    const auto swap =
        runToCompletion(with({QUAD_QUADCTL_BIN, "swap", law, "--timeout", "20"}), {}, 60s);
    EXPECT_EQ(swap.exit_code, 0) << swap.out << swap.err;
  }
  std::this_thread::sleep_for(1s);  // flight after the swaps: more than the 500 states below
  plant.signal(SIGINT);
  ASSERT_EQ(plant.waitFor(60s), std::optional<int>(0)) << readFile(dir.path() + "/plant.err");
  reader.signal(SIGINT);
  ASSERT_EQ(reader.waitFor(30s), std::optional<int>(0)) << readFile(dir.path() + "/reader.err");
  controller.signal(SIGINT);
  ASSERT_EQ(controller.waitFor(30s), std::optional<int>(0))
      << readFile(dir.path() + "/controller.err");

  const auto got = parseKeyValues(readFile(dir.path() + "/reader.out"));
  // Bounds for a loaded 2-core machine: at least 1 s at 1 kHz gives 1000 states and controls;
  // the status comes on every change and once a second, the report every 100 ms.
  const std::map<std::string, double> at_least = {{"vehicle_state", 500},
                                                  {"control_command", 500},
                                                  {"swap_request", 1},
                                                  {"controller_status", 2},
                                                  {"plant_report", 5}};
  for (const auto& [topic, minimum] : at_least) {
    EXPECT_GE(number(got, topic + "_samples"), minimum) << topic;
    EXPECT_EQ(number(got, topic + "_invalid"), 0) << topic;
  }
  EXPECT_LE(number(got, "swap_request_samples"), 2);
  EXPECT_GE(number(got, "vehicle_state_seq_max") - number(got, "vehicle_state_seq_min"), 500);
  for (const char* service : {"plant", "controller"}) {
    const auto kv = parseKeyValues(readFile(dir.path() + "/" + service + ".out"));
    EXPECT_GE(number(kv, "participants_without_contract"), 1) << service;
    EXPECT_EQ(number(kv, "contract_mismatches"), 0) << service;
  }
  if (::testing::Test::HasFailure()) dir.keep();
}

}  // namespace
