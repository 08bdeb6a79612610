// Version skew between hosts (docs/architecture.md, IDL contract): a process built from a
// different idl/ (tests/tools/quad_skew_publisher, built from tests/data/skew/vehicle_state.idl
// with its own contract hash) publishes states while a controller and a monitor run. Its writer
// matches none of their readers, no sample of it is decoded, and both services report the
// mismatch naming both contracts, then exit 0. Real Fast DDS, domains 125 and 126.

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "process_util.h"

namespace {

using quad::testing::ChildProcess;
using quad::testing::parseKeyValues;
using quad::testing::readFile;
using quad::testing::runToCompletion;
using quad::testing::ScopedTempDir;
using namespace std::chrono_literals;

double number(const std::map<std::string, std::string>& kv, const std::string& key) {
  const auto it = kv.find(key);
  if (it == kv.end()) {
    ADD_FAILURE() << "missing key " << key;
    return std::nan("");
  }
  return std::stod(it->second);
}

// GIVEN a controller and a monitor of this build WHEN a publisher of another contract
// (`legacy`: one without the contract mechanism) sends 300 states THEN it matches no reader,
// both services exit 0 with no state received or dropped as malformed, and each has reported
// the participant with both contracts.
void expectSkewRefused(int domain, bool legacy) {
  ScopedTempDir dir("quad_skew_");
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
  if (legacy) argv.push_back("--legacy");
  const auto skew = runToCompletion(argv, {}, 60s);
  ASSERT_EQ(skew.exit_code, 0) << skew.out << skew.err;
  const auto skew_kv = parseKeyValues(skew.out);
  EXPECT_EQ(number(skew_kv, "samples_sent"), 300) << skew.out;
  EXPECT_EQ(number(skew_kv, "readers_matched"), 0) << "a reader matched the skewed writer";

  controller.signal(SIGINT);
  monitor.signal(SIGINT);
  ASSERT_EQ(controller.waitFor(30s), std::optional<int>(0))
      << readFile(dir.path() + "/controller.err");
  ASSERT_EQ(monitor.waitFor(30s), std::optional<int>(0)) << readFile(dir.path() + "/monitor.err");
  const std::string theirs = legacy ? "<none>" : QUAD_SKEW_CONTRACT_HASH;
  const std::string message = "participant quad_skew_publisher uses IDL contract " + theirs +
                              std::string(legacy ? " (no quad-idl USER_DATA)" : "") +
                              ", this process " QUAD_IDL_CONTRACT_HASH
                              ": its endpoints are not matched";
  for (const char* service : {"controller", "monitor"}) {
    const auto kv = parseKeyValues(readFile(dir.path() + "/" + service + ".out"));
    const std::string err = readFile(dir.path() + "/" + service + ".err");
    EXPECT_GE(number(kv, "contract_mismatches"), 1) << service;
    EXPECT_EQ(number(kv, "malformed_samples"), 0) << service;
    EXPECT_NE(err.find(message), std::string::npos)
        << service << " did not report\n  " << message << "\n"
        << err;
  }
  EXPECT_EQ(number(parseKeyValues(readFile(dir.path() + "/controller.out")), "states_received"), 0);
  if (::testing::Test::HasFailure()) dir.keep();
}

TEST(ContractSkewTest, APublisherOfAnotherIdlContractIsReportedAndNotMatched) {
  expectSkewRefused(125, false);
}

TEST(ContractSkewTest, APublisherWithoutAContractIsReportedAndNotMatched) {
  expectSkewRefused(126, true);
}

}  // namespace
