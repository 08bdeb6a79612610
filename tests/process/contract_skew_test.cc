// Version skew between hosts (docs/architecture.md, IDL contract): a process built from a
// different idl/ (tests/tools/quad_skew_publisher, built from tests/data/skew/vehicle_state.idl
// with its own contract hash) publishes states while a controller and a monitor run. Announcing
// its contract, it is ignored by both; announcing none, it is accepted and its samples that do
// not fit are refused. Real Fast DDS, domains 125 and 126.

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <map>
#include <string>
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
using namespace std::chrono_literals;

struct SkewRun {
  std::map<std::string, std::string> skew, controller, monitor;
  std::string controller_err, monitor_err;
};

// A controller and a monitor of this build on `domain`, and quad_skew_publisher (its
// VehicleState has one field more) sending 300 states, with its own contract or (no_contract)
// none. Both services are stopped with SIGINT and must exit 0.
SkewRun runSkew(ScopedTempDir& dir, int domain, bool no_contract) {
  SkewRun run;
  const std::string d = std::to_string(domain);
  const std::vector<std::string> common = {"--domain", d, "--profiles", QUAD_PROFILES_FILE};
  ChildProcess controller, monitor;
  std::vector<std::string> argv = {QUAD_CONTROLLER_BIN};
  argv.insert(argv.end(), common.begin(), common.end());
  controller.start(argv, {}, dir.path() + "/controller.out", dir.path() + "/controller.err");
  argv = {QUAD_MONITOR_BIN, "--log", dir.path() + "/run.qlog"};
  argv.insert(argv.end(), common.begin(), common.end());
  monitor.start(argv, {}, dir.path() + "/monitor.out", dir.path() + "/monitor.err");

  argv = {QUAD_SKEW_BIN, "--count", "300", "--rate", "200", "--duration", "5"};
  argv.insert(argv.end(), common.begin(), common.end());
  if (no_contract) argv.push_back("--no-contract");
  const auto skew = runToCompletion(argv, {}, 60s);
  EXPECT_EQ(skew.exit_code, 0) << skew.out << skew.err;
  run.skew = parseKeyValues(skew.out);
  EXPECT_EQ(number(run.skew, "samples_sent"), 300) << skew.out;

  controller.signal(SIGINT);
  monitor.signal(SIGINT);
  EXPECT_EQ(controller.waitFor(30s), std::optional<int>(0))
      << readFile(dir.path() + "/controller.err");
  EXPECT_EQ(monitor.waitFor(30s), std::optional<int>(0)) << readFile(dir.path() + "/monitor.err");
  run.controller_err = readFile(dir.path() + "/controller.err");
  run.monitor_err = readFile(dir.path() + "/monitor.err");
  run.controller = parseKeyValues(readFile(dir.path() + "/controller.out"));
  run.monitor = parseKeyValues(readFile(dir.path() + "/monitor.out"));
  return run;
}

// GIVEN a controller and a monitor of this build WHEN a publisher that announces another IDL
// contract sends 300 states THEN both services ignore its participant: its writer matches no
// reader, no sample of it is decoded, and each service has reported the participant with both
// contracts.
TEST(ContractSkewTest, AParticipantOfAnotherIdlContractIsIgnored) {
  ScopedTempDir dir("quad_skew_");
  const SkewRun run = runSkew(dir, 125, /*no_contract=*/false);
  EXPECT_EQ(number(run.skew, "readers_matched"), 0) << "a reader matched the skewed writer";
  const std::string message = "participant quad_skew_publisher uses IDL contract " QUAD_SKEW_CONTRACT_HASH
                              ", this process " QUAD_IDL_CONTRACT_HASH
                              ": ignored, none of its endpoints is matched";
  for (const auto* service : {&run.controller, &run.monitor}) {
    const std::string& err = service == &run.controller ? run.controller_err : run.monitor_err;
    EXPECT_GE(number(*service, "contract_mismatches"), 1) << err;
    EXPECT_EQ(number(*service, "participants_without_contract"), 0) << err;
    EXPECT_EQ(number(*service, "malformed_samples"), 0) << err;
    EXPECT_NE(err.find(message), std::string::npos) << "not reported:\n  " << message << "\n"
                                                    << err;
  }
  EXPECT_EQ(number(run.controller, "states_received"), 0);
  if (::testing::Test::HasFailure()) dir.keep();
}

// GIVEN the same WHEN the publisher announces no contract (another vendor's tool, a build
// without the mechanism) THEN it is accepted and matched, counted as a participant without a
// contract, and its samples, one double longer than this build's VehicleState, are refused
// by the readers' preallocated histories before decoding, as Fast DDS logs (architecture.md,
// Malformed samples): none reaches the controller's loop.
TEST(ContractSkewTest, AParticipantWithoutAContractIsAcceptedAndSamplesThatDoNotFitAreRefused) {
  ScopedTempDir dir("quad_skew_");
  const SkewRun run = runSkew(dir, 126, /*no_contract=*/true);
  EXPECT_GE(number(run.skew, "readers_matched"), 2) << "the controller's and the monitor's";
  for (const auto* service : {&run.controller, &run.monitor}) {
    const std::string& err = service == &run.controller ? run.controller_err : run.monitor_err;
    EXPECT_EQ(number(*service, "contract_mismatches"), 0) << err;
    EXPECT_GE(number(*service, "participants_without_contract"), 1) << err;
    EXPECT_NE(err.find("participant quad_skew_publisher announces no IDL contract"),
              std::string::npos)
        << err;
    EXPECT_NE(err.find("is larger than the history payload size"), std::string::npos) << err;
  }
  EXPECT_EQ(number(run.controller, "states_received"), 0);
  if (::testing::Test::HasFailure()) dir.keep();
}

}  // namespace
