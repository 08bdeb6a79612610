// Malformed samples from a hostile participant (tests/tools/quad_hostile) on every topic, while
// the services run: every receiver drops them, counts them (malformed_samples= in its summary)
// and goes on; nothing aborts. Real Fast DDS, one DDS domain per test (120-124). Every wait is
// bounded for a loaded 2-core machine.

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "process_util.h"

namespace {

using quad::testing::ChildProcess;
using quad::testing::parseKeyValues;
using quad::testing::readFile;
using quad::testing::runToCompletion;
using quad::testing::ScopedTempDir;
using namespace std::chrono_literals;

const std::vector<std::string> kKinds = {
    "bad-encapsulation", "truncated", "random", "oversized", "huge-sequence-length", "long-string"};

double number(const std::map<std::string, std::string>& kv, const std::string& key) {
  const auto it = kv.find(key);
  if (it == kv.end()) {
    ADD_FAILURE() << "missing key " << key;
    return std::nan("");
  }
  return std::stod(it->second);
}

class HostileInputTest : public ::testing::Test {
 protected:
  void setUpRun(int domain, const std::string& config_text) {
    domain_ = std::to_string(domain);
    config_ = dir_.path() + "/system.pb.txt";
    std::ofstream(config_) << config_text;
  }
  void TearDown() override {
    if (HasFailure()) {
      dir_.keep();
      std::printf("outputs kept in %s\n", dir_.path().c_str());
    }
  }
  std::vector<std::string> common() const {
    return {"--config", config_, "--domain", domain_, "--profiles", QUAD_PROFILES_FILE};
  }
  void start(ChildProcess* p, const std::string& bin, const std::string& tag,
             std::vector<std::string> extra = {}) {
    std::vector<std::string> argv = {bin};
    for (const auto& a : common()) argv.push_back(a);
    for (const auto& a : extra) argv.push_back(a);
    p->start(argv, {}, file(tag + ".out"), file(tag + ".err"));
  }
  // Sends `count` samples of every kind on `topic`, one kind after the other; each run must
  // find `readers` matched readers and send everything (exit 0).
  void sendEveryKind(const std::string& topic, int readers = 1, int count = 10) {
    for (const auto& kind : kKinds) {
      const auto r = runToCompletion(
          {QUAD_HOSTILE_BIN, "--domain", domain_, "--profiles", QUAD_PROFILES_FILE, "--topic",
           topic, "--kind", kind, "--count", std::to_string(count), "--rate", "200", "--wait", "30",
           "--readers", std::to_string(readers), "--seed", "7"},
          {}, 90s);
      EXPECT_EQ(r.exit_code, 0) << topic << " " << kind << ":\n" << r.out << r.err;
      EXPECT_EQ(parseKeyValues(r.out)["samples_sent"], std::to_string(count)) << r.out;
    }
  }
  // SIGINT, then the exit status within a generous bound (134 would be the abort).
  std::optional<int> stop(ChildProcess* p) {
    p->signal(SIGINT);
    return p->waitFor(30s);
  }
  std::string file(const std::string& name) const { return dir_.path() + "/" + name; }
  std::string text(const std::string& name) const { return readFile(file(name)); }
  std::string diagnostics() const {
    std::string out;
    for (const char* tag : {"plant", "controller", "monitor"}) {
      out += std::string("\n--- ") + tag + ".err\n" + text(std::string(tag) + ".err");
    }
    return out;
  }

  ScopedTempDir dir_{"quad_hostile_"};
  std::string domain_;
  std::string config_;
};

// GIVEN the plant flying in real time under the controller WHEN malformed controls of every
// kind arrive mid-flight THEN the plant flies on, ends its run with exit 0 and its summary, and
// counts the malformed samples.
TEST_F(HostileInputTest, PlantFliesOnThroughMalformedControls) {
  setUpRun(120, "loop { rate_hz: 200 }\nplant { mode: PLANT_REALTIME duration_s: 25 }\n");
  ChildProcess controller, plant;
  start(&controller, QUAD_CONTROLLER_BIN, "controller");
  start(&plant, QUAD_PLANT_BIN, "plant");
  ASSERT_TRUE(quad::testing::waitForFileContains(file("plant.err"), "first control received", 60s))
      << diagnostics();
  sendEveryKind("quad/control_command");
  ASSERT_TRUE(plant.running()) << "plant ended during the malformed samples" << diagnostics();
  ASSERT_EQ(plant.waitFor(90s), std::optional<int>(0)) << diagnostics();
  EXPECT_EQ(stop(&controller), std::optional<int>(0)) << diagnostics();
  const auto kv = parseKeyValues(text("plant.out"));
  EXPECT_GE(number(kv, "malformed_samples"), 10) << text("plant.out");
  EXPECT_GE(number(kv, "cycles"), 4000) << text("plant.out");
  EXPECT_LT(number(kv, "final_attitude_norm"), 0.1) << text("plant.out");
  EXPECT_NE(text("plant.err").find("quad/control_command: malformed sample dropped"),
            std::string::npos)
      << diagnostics();
}

// GIVEN a controller and a monitor WHEN malformed states of every kind arrive THEN both run on,
// exit 0 on SIGINT and count them.
TEST_F(HostileInputTest, ControllerAndMonitorSurviveMalformedStates) {
  setUpRun(121, "vehicle_id: 1\n");
  ChildProcess controller, monitor;
  start(&controller, QUAD_CONTROLLER_BIN, "controller");
  start(&monitor, QUAD_MONITOR_BIN, "monitor", {"--log", file("run.qlog")});
  sendEveryKind("quad/vehicle_state", 2);
  ASSERT_TRUE(controller.running()) << diagnostics();
  ASSERT_TRUE(monitor.running()) << diagnostics();
  EXPECT_EQ(stop(&controller), std::optional<int>(0)) << diagnostics();
  EXPECT_EQ(stop(&monitor), std::optional<int>(0)) << diagnostics();
  EXPECT_GE(number(parseKeyValues(text("controller.out")), "malformed_samples"), 10)
      << text("controller.out");
  EXPECT_GE(number(parseKeyValues(text("monitor.out")), "malformed_samples"), 10)
      << text("monitor.out");
}

// GIVEN a controller WHEN malformed swap requests of every kind arrive THEN it still answers
// quadctl and exits 0 on SIGINT, having counted them.
TEST_F(HostileInputTest, ControllerSurvivesMalformedSwapRequests) {
  setUpRun(122, "vehicle_id: 1\n");
  ChildProcess controller;
  start(&controller, QUAD_CONTROLLER_BIN, "controller");
  sendEveryKind("quad/swap_request");
  ASSERT_TRUE(controller.running()) << diagnostics();
  const auto status = runToCompletion({QUAD_QUADCTL_BIN, "--domain", domain_, "--profiles",
                                       QUAD_PROFILES_FILE, "--timeout", "20", "status"},
                                      {}, 60s);
  EXPECT_EQ(status.exit_code, 0) << status.out << status.err << diagnostics();
  EXPECT_EQ(stop(&controller), std::optional<int>(0)) << diagnostics();
  EXPECT_GE(number(parseKeyValues(text("controller.out")), "malformed_samples"), 10)
      << text("controller.out");
}

// GIVEN a monitor WHEN malformed controller statuses and plant reports of every kind arrive THEN
// it exits 0 on SIGINT and counts them.
TEST_F(HostileInputTest, MonitorSurvivesMalformedStatusesAndReports) {
  setUpRun(123, "vehicle_id: 1\n");
  ChildProcess monitor;
  start(&monitor, QUAD_MONITOR_BIN, "monitor", {"--log", file("run.qlog")});
  sendEveryKind("quad/controller_status");
  sendEveryKind("quad/plant_report");
  ASSERT_TRUE(monitor.running()) << diagnostics();
  EXPECT_EQ(stop(&monitor), std::optional<int>(0)) << diagnostics();
  EXPECT_GE(number(parseKeyValues(text("monitor.out")), "malformed_samples"), 20)
      << text("monitor.out");
  const std::string err = text("monitor.err");
  EXPECT_NE(err.find("quad/controller_status: malformed sample dropped"), std::string::npos) << err;
  EXPECT_NE(err.find("quad/plant_report: malformed sample dropped"), std::string::npos) << err;
}

// GIVEN a malformed transient-local controller status kept by a writer on the domain WHEN
// quadctl status joins (the sample is replayed to it) THEN quadctl ends with its normal "no
// status" answer (exit 1) and says it dropped a malformed sample; it does not abort.
TEST_F(HostileInputTest, QuadctlSurvivesAReplayedMalformedStatus) {
  setUpRun(124, "vehicle_id: 1\n");
  ChildProcess hostile;
  hostile.start({QUAD_HOSTILE_BIN, "--domain", domain_, "--profiles", QUAD_PROFILES_FILE, "--topic",
                 "quad/controller_status", "--kind", "bad-encapsulation", "--count", "1", "--wait",
                 "0", "--linger", "120"},
                {}, file("hostile.out"), file("hostile.err"));
  std::this_thread::sleep_for(1s);  // the sample is in the writer's history
  const auto r = runToCompletion({QUAD_QUADCTL_BIN, "--domain", domain_, "--profiles",
                                  QUAD_PROFILES_FILE, "--timeout", "4", "status"},
                                 {}, 60s);
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("malformed controller status samples dropped"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("no controller status for vehicle"), std::string::npos) << r.err;
  EXPECT_EQ(stop(&hostile), std::optional<int>(0)) << text("hostile.err");
}

}  // namespace
