// Process-level tests of quad_controller and quadctl: the real executables on private DDS
// domains (71..73, 106): their --help and argument errors, quadctl's bounded waits, swap requests
// refused or left pending by a running controller, and a swap applied at the next state of a
// minimal in-test plant, with every control before active_since_seq from the old law and every
// one from it on from the new law.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "common/model/quadrotor.h"
#include "idl/control_command.h"
#include "idl/control_commandPubSubTypes.h"
#include "idl/vehicle_state.h"
#include "idl/vehicle_statePubSubTypes.h"
#include "process_util.h"
#include "services/dds/dds_node.h"

namespace {

namespace dds = eprosima::fastdds::dds;
using namespace std::chrono_literals;
using quad::testing::ChildProcess;
using quad::testing::RunResult;
using quad::testing::runToCompletion;
using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

constexpr const char* kController = QUAD_CONTROLLER_BIN;
constexpr const char* kQuadctl = QUAD_QUADCTL_BIN;

class ControllerCli : public ::testing::Test {
 protected:
  void startController(ChildProcess* c, const std::string& domain,
                       std::vector<std::string> extra = {}) {
    std::vector<std::string> argv = {kController, "--domain", domain};
    argv.insert(argv.end(), extra.begin(), extra.end());
    c->start(argv, {}, dir_ + "/controller.out", dir_ + "/controller.err");
  }
  RunResult quadctl(const std::string& domain, std::vector<std::string> args) {
    std::vector<std::string> argv = {kQuadctl, "--domain", domain};
    argv.insert(argv.end(), args.begin(), args.end());
    return runToCompletion(argv, {}, 30s);
  }
  std::string file(const std::string& name) { return quad::testing::readFile(dir_ + "/" + name); }

  quad::testing::ScopedTempDir tmp_{"controller_cli_"};
  const std::string dir_ = tmp_.path();
};

TEST_F(ControllerCli, HelpOfBothBinariesNamesEveryFlag) {
  const RunResult c = runToCompletion({kController, "--help"}, {}, 10s);
  EXPECT_EQ(c.exit_code, 0);
  for (const char* flag : {"--config", "--controller", "--ownership-strength", "--name",
                           "--domain", "--profiles", "--log-level"}) {
    EXPECT_THAT(c.out, HasSubstr(flag));
  }
  EXPECT_THAT(c.out, HasSubstr("states_received"));
  const RunResult q = runToCompletion({kQuadctl, "-h"}, {}, 10s);
  EXPECT_EQ(q.exit_code, 0);
  for (const char* word : {"status", "swap NAME", "--q", "--r", "--vehicle", "--timeout",
                           "--domain", "--profiles", "--log-level"}) {
    EXPECT_THAT(q.out, HasSubstr(word));
  }
}

TEST_F(ControllerCli, BadArgumentsExitTwoNamingTheFlag) {
  const std::string bad_config = dir_ + "/bad.pb.txt";
  { std::ofstream(bad_config) << "controller { status_period_ms: 1 }\n"; }
  const std::string far_cpu = dir_ + "/far_cpu.pb.txt";
  { std::ofstream(far_cpu) << "controller { cpu_affinity: 1023 }\n"; }
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{kController, "--bogus"}, "--bogus"},
      {{kController, "--controller", "pid"}, "--controller"},
      {{kController, "--domain", "400"}, "--domain"},
      {{kController, "--ownership-strength", "0"}, "--ownership-strength '0': must be an integer in [1, 1000000]"},
      {{kController, "--ownership-strength", "1000001"}, "--ownership-strength"},
      {{kController, "--ownership-strength", "50x"}, "--ownership-strength"},
      {{kController, "--name", "a b"}, "--name 'a b': allowed characters are"},
      {{kController, "--name", std::string(49, 'n')}, "must have 1 to 48 characters"},
      {{kController, "--log-level", "loud"}, "--log-level"},
      {{kController, "--config", bad_config}, "status_period_ms"},
      {{kController, "--config", dir_ + "/missing.pb.txt"}, "missing.pb.txt"},
      {{kController, "--config", far_cpu},
       "controller.cpu_affinity = [1023]: CPU 1023 is not available to this process"},
      {{kQuadctl}, "status or swap"},
      {{kQuadctl, "fly"}, "fly"},
      {{kQuadctl, "status", "now"}, "status takes no argument"},
      {{kQuadctl, "swap"}, "NAME"},
      {{kQuadctl, "swap", "modified", "--q", "1,2"}, "--q"},
      {{kQuadctl, "swap", "modified", "--q", "1,x,1,1,1,1"}, "--q"},
      {{kQuadctl, "swap", "modified", "--r", "1,1,1,1"}, "--r"},
      {{kQuadctl, "status", "--q", "1"}, "--q"},
      {{kQuadctl, "--timeout", "0", "status"}, "--timeout"},
      {{kQuadctl, "--vehicle", "-3", "status"}, "--vehicle"},
      {{kQuadctl, "--domain", "x", "status"}, "--domain"},
  };
  for (const auto& [argv, needle] : cases) {
    const RunResult r = runToCompletion(argv, {}, 10s);
    EXPECT_EQ(r.exit_code, 2) << argv.back() << "\n" << r.err;
    EXPECT_THAT(r.err, HasSubstr(needle)) << argv.back();
  }
}

TEST_F(ControllerCli, QuadctlGivesUpWithinItsTimeoutWithoutAController) {
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"--timeout", "1", "status"},
        std::vector<std::string>{"--timeout", "1", "swap", "modified"}}) {
    const auto start = Clock::now();
    const RunResult r = quadctl("71", args);
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_FALSE(r.timed_out);
    EXPECT_THAT(r.err, HasSubstr("quad_controller running"));
    EXPECT_THAT(r.err, HasSubstr("domain 71"));
    EXPECT_GE(elapsed, 0.9);
    EXPECT_LT(elapsed, 8.0);  // 1 s plus participant start-up and teardown
  }
}

// GIVEN a controller with no plant WHEN quadctl asks for its status, sends refused swaps and a
// valid one THEN the status shows the initial law, refusals exit 3 with the reason, the valid
// swap stays pending (it applies at the next state) and the law is still the initial one.
TEST_F(ControllerCli, RefusedAndPendingSwapsLeaveTheRunningLaw) {
  ChildProcess controller;
  startController(&controller, "72");
  const RunResult first = quadctl("72", {"--timeout", "15", "status"});
  ASSERT_EQ(first.exit_code, 0) << first.err << file("controller.err");
  auto kv = quad::testing::parseKeyValues(first.out);
  EXPECT_EQ(kv["active_controller"], "classic");
  EXPECT_EQ(kv["active_since_valid"], "false");
  EXPECT_EQ(kv["last_request_result"], "none");
  EXPECT_EQ(kv["law_generation"], "0");
  EXPECT_EQ(kv["q_diag"], "1,1,1,1,1,1");
  EXPECT_EQ(kv["states_received"], "0");

  const RunResult unknown = quadctl("72", {"--timeout", "10", "swap", "nonsense"});
  EXPECT_EQ(unknown.exit_code, 3) << unknown.err;
  EXPECT_THAT(unknown.err, HasSubstr("rejected: unknown controller 'nonsense'"));
  EXPECT_THAT(unknown.err, HasSubstr("allowed: classic, modified"));

  const RunResult negative = quadctl("72", {"--timeout", "10", "swap", "modified", "--q", "-1"});
  EXPECT_EQ(negative.exit_code, 3) << negative.err;
  EXPECT_THAT(negative.err, HasSubstr("q_diag[0]"));

  // Only R given: Q is taken from the running status; R = 0 is refused.
  const RunResult zero_r = quadctl("72", {"--timeout", "10", "swap", "classic", "--r", "0"});
  EXPECT_EQ(zero_r.exit_code, 3) << zero_r.err;
  EXPECT_THAT(zero_r.err, HasSubstr("r_diag"));

  const auto start = Clock::now();
  const RunResult pending = quadctl("72", {"--timeout", "3", "swap", "modified"});
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  EXPECT_EQ(pending.exit_code, 1) << pending.err;
  EXPECT_THAT(pending.err, HasSubstr("pending"));
  EXPECT_LT(elapsed, 10.0);

  const RunResult after = quadctl("72", {"--timeout", "10", "status"});
  ASSERT_EQ(after.exit_code, 0) << after.err;
  kv = quad::testing::parseKeyValues(after.out);
  EXPECT_EQ(kv["active_controller"], "classic");
  EXPECT_EQ(kv["last_request_result"], "pending");
  EXPECT_EQ(kv["swaps_rejected"], "3");
  EXPECT_EQ(kv["swaps_applied"], "0");

  controller.signal(SIGINT);
  ASSERT_EQ(controller.waitFor(15s), std::optional<int>(0)) << file("controller.err");
  kv = quad::testing::parseKeyValues(file("controller.out"));
  EXPECT_EQ(kv["states_received"], "0");
  EXPECT_EQ(kv["controls_published"], "0");
  EXPECT_EQ(kv["swaps_rejected"], "3");
  EXPECT_EQ(kv["swaps_applied"], "0");
  EXPECT_EQ(kv["active_controller"], "classic");
  for (const char* key : {"states_rejected", "solve_failures", "seq_gaps"}) {
    EXPECT_EQ(kv[key], "0") << key;
  }
}

// GIVEN a controller whose vehicle has no plant on the domain (domain 106) WHEN 5 s pass THEN
// it warns that it answers no state, so is neither controlling nor a hot standby, naming the
// vehicle, the domain and how many state writers it matched.
TEST_F(ControllerCli, WarnsWhenItHasAnsweredNoStateFiveSecondsAfterStart) {
  const std::string cfg = dir_ + "/vehicle3.pb.txt";
  std::ofstream(cfg) << "vehicle_id: 3\n";
  ChildProcess controller;
  startController(&controller, "106", {"--config", cfg});
  EXPECT_TRUE(quad::testing::waitForFileContains(
      dir_ + "/controller.err", "no state of vehicle 3 answered in 5 s since start (0 state writers matched)",
      30s))
      << file("controller.err");
  const std::string log = file("controller.err");
  EXPECT_THAT(log, HasSubstr("not controlling and not a hot standby"));
  EXPECT_THAT(log, HasSubstr("DDS domain 106"));
  controller.signal(SIGINT);
  ASSERT_EQ(controller.waitFor(15s), std::optional<int>(0)) << file("controller.err");
}

// Weights that validate but whose sampled loop is unstable at the configured rate: refused at
// start-up (exit 2 with the reason) and on a swap (rejected, exit 3, the law untouched).
TEST_F(ControllerCli, WeightsThatCannotFlyAtTheLoopRateAreRefused) {
  const std::string cfg = dir_ + "/stiff.pb.txt";
  std::ofstream(cfg) << "controller { weights { q_diag: 1e6 r_diag: 1e-3 } }\n";
  const RunResult start = runToCompletion({kController, "--config", cfg, "--domain", "132"}, {}, 30s);
  EXPECT_EQ(start.exit_code, 2) << start.err;
  EXPECT_THAT(start.err, HasSubstr("controller.weights: cannot build the control laws: "));
  EXPECT_THAT(start.err, HasSubstr("at 1000 Hz"));
  EXPECT_THAT(start.err, HasSubstr("the sampled loop is unstable"));
  EXPECT_TRUE(start.out.empty()) << start.out;

  ChildProcess controller;
  startController(&controller, "133");
  const RunResult swap =
      quadctl("133", {"--timeout", "15", "swap", "modified", "--q", "1e6", "--r", "1e-3"});
  EXPECT_EQ(swap.exit_code, 3) << swap.err << file("controller.err");
  EXPECT_THAT(swap.err, HasSubstr("the weights cannot fly: "));
  EXPECT_THAT(swap.err, HasSubstr("unstable"));
  const RunResult after = quadctl("133", {"--timeout", "10", "status"});
  ASSERT_EQ(after.exit_code, 0) << after.err;
  auto kv = quad::testing::parseKeyValues(after.out);
  EXPECT_EQ(kv["active_controller"], "classic");
  EXPECT_EQ(kv["law_generation"], "0");
  EXPECT_EQ(kv["q_diag"], "1,1,1,1,1,1");
  EXPECT_EQ(kv["last_request_result"], "rejected");
  EXPECT_EQ(kv["swaps_rejected"], "1");
  controller.signal(SIGINT);
  ASSERT_EQ(controller.waitFor(15s), std::optional<int>(0)) << file("controller.err");
}

/// A stand-in plant: publishes a fixed state with increasing seq every 2 ms and records which
/// law answered each seq.
class TestPlant {
 public:
  explicit TestPlant(int domain) {
    node_ = std::make_unique<quad::services::DdsNode>(
        quad::services::resolveDdsOptions(quad::services::DdsRole::kPlant, std::to_string(domain), ""),
        "test_plant", quad::services::VehicleScope::of(1));
    // Offers the default config's 5 ms deadline, as the plant does (the controller requests none).
    writer_ = node_->createWriter(quad::services::kVehicleStateTopic, {0.005});
    reader_ = node_->createReader(quad::services::kControlCommandTopic);
    thread_ = std::thread([this] { run(); });
  }
  ~TestPlant() {
    stop_ = true;
    thread_.join();
    node_->shutdown();
  }
  /// (state seq, controller type) of every control received so far, in arrival order.
  std::vector<std::pair<uint64_t, int>> answers() {
    std::lock_guard<std::mutex> lock(mutex_);
    return answers_;
  }

 private:
  void run() {
    quad::msg::VehicleState s;
    s.vehicle_id(1);
    quad::model::State x = quad::model::paperInitialState();
    x.segment<6>(6) *= 0.1;
    for (int i = 0; i < 12; ++i) s.x()[static_cast<std::size_t>(i)] = x(i);
    uint64_t seq = 0;
    while (!stop_) {
      s.seq(seq++);
      writer_->write(&s);
      std::this_thread::sleep_for(2ms);
      quad::msg::ControlCommand c;
      dds::SampleInfo info;
      while (reader_->take_next_sample(&c, &info) ==
             eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        std::lock_guard<std::mutex> lock(mutex_);
        answers_.emplace_back(c.state_seq(), static_cast<int>(c.controller()));
      }
    }
  }

  std::unique_ptr<quad::services::DdsNode> node_;
  dds::DataWriter* writer_ = nullptr;
  dds::DataReader* reader_ = nullptr;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::vector<std::pair<uint64_t, int>> answers_;
  std::thread thread_;
};

// GIVEN a controller started with --controller modified, answering a plant WHEN quadctl swaps to
// classic with new weights and back to modified THEN each swap is applied from the seq quadctl
// prints, every control before it comes from the old law and every one from it on from the new.
TEST_F(ControllerCli, SwapAppliesFromTheReportedSeqWithAPlantRunning) {
  ChildProcess controller;
  startController(&controller, "73", {"--controller", "modified"});
  TestPlant plant(73);
  const auto wait_end = Clock::now() + 20s;
  while (plant.answers().size() < 50 && Clock::now() < wait_end) std::this_thread::sleep_for(10ms);
  ASSERT_GE(plant.answers().size(), 50u) << file("controller.err");

  const RunResult to_classic =
      quadctl("73", {"--timeout", "15", "swap", "classic", "--q", "100", "--r", "1,2,3"});
  ASSERT_EQ(to_classic.exit_code, 0) << to_classic.err << file("controller.err");
  EXPECT_THAT(to_classic.out, HasSubstr("applied: classic from seq "));
  auto kv = quad::testing::parseKeyValues(to_classic.out);
  EXPECT_EQ(kv["active_controller"], "classic");
  EXPECT_EQ(kv["law_generation"], "1");
  EXPECT_EQ(kv["q_diag"], "100,100,100,100,100,100");
  EXPECT_EQ(kv["r_diag"], "1,2,3");
  EXPECT_EQ(kv["last_request_result"], "applied");
  const uint64_t classic_from = std::stoull(kv["active_since_seq"]);

  std::this_thread::sleep_for(200ms);
  const RunResult to_modified = quadctl("73", {"--timeout", "15", "swap", "modified"});
  ASSERT_EQ(to_modified.exit_code, 0) << to_modified.err << file("controller.err");
  kv = quad::testing::parseKeyValues(to_modified.out);
  EXPECT_EQ(kv["active_controller"], "modified");
  EXPECT_EQ(kv["law_generation"], "1");  // without weights the running weights stay
  const uint64_t modified_from = std::stoull(kv["active_since_seq"]);
  ASSERT_GT(modified_from, classic_from);
  std::this_thread::sleep_for(200ms);

  int classic_seen = 0;
  for (const auto& [seq, kind] : plant.answers()) {
    const int expected = (seq >= classic_from && seq < modified_from)
                             ? quad::msg::CONTROLLER_CLASSIC
                             : quad::msg::CONTROLLER_MODIFIED;
    ASSERT_EQ(kind, expected) << "control for seq " << seq;
    classic_seen += kind == quad::msg::CONTROLLER_CLASSIC;
  }
  EXPECT_GT(classic_seen, 10);

  controller.signal(SIGTERM);
  ASSERT_EQ(controller.waitFor(15s), std::optional<int>(0)) << file("controller.err");
  kv = quad::testing::parseKeyValues(file("controller.out"));
  EXPECT_EQ(kv["swaps_applied"], "2");
  EXPECT_EQ(kv["active_controller"], "modified");
  EXPECT_EQ(kv["solve_failures"], "0");
  EXPECT_GT(std::stoull(kv["controls_published"]), 100u);
}

}  // namespace
