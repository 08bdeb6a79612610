// Process-level tests of quad_plant: the real executable on private DDS domains (91..96, 130,
// 131), its command line, exit codes, the start timeout, and, against a small in-test controller
// over real DDS, the lockstep reproduction of sim::simulate, the real-time failsafe, the terminal
// safe state after huge controls and SIGINT handling.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include "common/control/sdre.h"
#include "common/sim/closed_loop.h"
#include "idl/control_command.h"
#include "idl/control_commandPubSubTypes.h"
#include "idl/vehicle_state.h"
#include "idl/vehicle_statePubSubTypes.h"
#include "process_util.h"
#include "services/dds/dds_node.h"

namespace {

namespace dds = eprosima::fastdds::dds;
using quad::testing::ChildProcess;
using quad::testing::readFile;
using quad::testing::runToCompletion;
using ::testing::ContainsRegex;
using ::testing::HasSubstr;

const std::string kPlant = QUAD_PLANT_BIN;

std::string writeConfig(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

struct CsvRow {
  std::vector<double> numbers;  // seq, t, x1..x12, u1..u4, answered_seq
  std::string controller;
  int failsafe = -1;
};

std::vector<CsvRow> readTrajectory(const std::string& path, std::string* header) {
  std::ifstream f(path);
  std::getline(f, *header);
  std::vector<CsvRow> rows;
  for (std::string line; std::getline(f, line);) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (cells.size() != 21) break;
    CsvRow r;
    for (int i = 0; i < 19; ++i) r.numbers.push_back(std::strtod(cells[i].c_str(), nullptr));
    r.controller = cells[19];
    r.failsafe = std::stoi(cells[20]);
    rows.push_back(r);
  }
  return rows;
}

/// A minimal controller on a DDS domain: answers each VehicleState with the classic SDRE law
/// (computed once per seq; a resent state gets the cached answer, so that the law runs exactly
/// as in sim::simulate), or with `control(x)` if given, unless `answer(seq)` says not to. Its
/// control writer offers `deadline_s` (0: none), as the controller does. It counts the states
/// received with a non-finite value.
class TestController : public dds::DataReaderListener {
 public:
  using ControlFn = std::function<quad::model::Input(const quad::model::State&)>;
  TestController(int domain, std::function<bool(uint64_t)> answer, double deadline_s = 0.0,
                 ControlFn control = nullptr)
      : answer_(std::move(answer)),
        control_(std::move(control)),
        law_(quad::model::QuadrotorParams{}, quad::control::SdreWeights{},
             quad::control::AltitudeConfig{}) {
    node_ = std::make_unique<quad::services::DdsNode>(
        quad::services::resolveDdsOptions(quad::services::DdsRole::kController, std::to_string(domain), ""),
        "test_controller", quad::services::VehicleScope::of(1));
    writer_ = node_->createWriter(quad::services::kControlCommandTopic, {deadline_s});
    reader_ = node_->createReader(quad::services::kVehicleStateTopic, {}, this,
                                  dds::StatusMask::data_available());
  }
  ~TestController() override { node_->shutdown(); }

  void on_data_available(dds::DataReader* reader) override {
    quad::msg::VehicleState s;
    dds::SampleInfo info;
    while (reader->take_next_sample(&s, &info) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      ++states_;
      quad::model::State x;
      for (int i = 0; i < 12; ++i) x(i) = s.x()[static_cast<std::size_t>(i)];
      if (!x.allFinite()) ++non_finite_states_;
      if (s.flags() & quad::msg::STATE_FLAG_FINAL) {
        final_seen_ = true;
        final_seq_ = s.seq();
      }
      if (!answer_(s.seq())) continue;
      if (!has_last_ || s.seq() != cmd_.state_seq()) {
        const quad::model::Input u = control_ ? control_(x) : law_.compute(x).u;
        cmd_.vehicle_id(s.vehicle_id());
        cmd_.state_seq(s.seq());
        for (int i = 0; i < 4; ++i) cmd_.u()[static_cast<std::size_t>(i)] = u(i);
        cmd_.controller(quad::msg::CONTROLLER_CLASSIC);
        has_last_ = true;
      }
      cmd_.state_stamp_ns(s.stamp_ns());
      writer_->write(&cmd_);
    }
  }

  bool finalSeen() const { return final_seen_; }
  uint64_t finalSeq() const { return final_seq_; }
  uint64_t states() const { return states_; }
  uint64_t nonFiniteStates() const { return non_finite_states_; }

 private:
  std::function<bool(uint64_t)> answer_;
  ControlFn control_;
  quad::control::ClassicSdre law_;
  std::unique_ptr<quad::services::DdsNode> node_;
  dds::DataWriter* writer_ = nullptr;
  dds::DataReader* reader_ = nullptr;
  quad::msg::ControlCommand cmd_;
  bool has_last_ = false;
  std::atomic<bool> final_seen_{false};
  std::atomic<uint64_t> final_seq_{0};
  std::atomic<uint64_t> states_{0};
  std::atomic<uint64_t> non_finite_states_{0};
};

/// True once the state marked final has reached `controller` (within 10 s: the plant has
/// exited by then, but under the sanitizers on a loaded machine the sample can be read late).
bool finalArrives(const TestController& controller) {
  return quad::testing::eventually([&] { return controller.finalSeen(); },
                                   std::chrono::seconds(10));
}

class PlantCli : public ::testing::Test {
 protected:
  quad::testing::ScopedTempDir tmp_{"plant_cli_"};
  const std::string dir_ = tmp_.path();
};

TEST_F(PlantCli, HelpExitsZeroAndMentionsEveryFlag) {
  const auto r = runToCompletion({kPlant, "--help"});
  EXPECT_EQ(r.exit_code, 0);
  for (const char* flag :
       {"--config", "--mode", "--duration", "--trajectory", "--domain", "--profiles", "--log-level",
        "--help", "realtime", "lockstep", "failsafe", "m*g", "Exit status"}) {
    EXPECT_THAT(r.out, HasSubstr(flag));
  }
}

TEST_F(PlantCli, BadArgumentsExitTwoNamingTheOffender) {
  auto r = runToCompletion({kPlant, "--speed", "3"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--speed"));

  r = runToCompletion({kPlant, "--mode", "turbo"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--mode 'turbo'"));
  EXPECT_THAT(r.err, HasSubstr("realtime, lockstep"));

  r = runToCompletion({kPlant, "--duration", "0.0005"});  // half a step at 1 kHz
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--duration"));

  r = runToCompletion({kPlant, "--domain", "400"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--domain"));

  r = runToCompletion({kPlant, "--trajectory", "/nonexistent-dir/t.csv"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("/nonexistent-dir/t.csv"));
}

TEST_F(PlantCli, BadConfigExitsTwoNamingTheField) {
  const std::string bad = writeConfig(dir_, "bad.pb.txt", "plant { failsafe_after_periods: 0 }\n");
  auto r = runToCompletion({kPlant, "--config", bad, "--domain", "91"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("plant.failsafe_after_periods"));

  const std::string unknown = writeConfig(dir_, "unknown.pb.txt", "plant { speed: 3 }\n");
  r = runToCompletion({kPlant, "--config", unknown, "--domain", "91"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("speed"));

  r = runToCompletion({kPlant, "--config", dir_ + "/missing.pb.txt"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("missing.pb.txt"));

  // A CPU this machine does not offer: refused at start-up, before any DDS participant.
  const std::string far =
      writeConfig(dir_, "far_cpu.pb.txt", "plant { cpu_affinity: [0, 1023] }\n");
  r = runToCompletion({kPlant, "--config", far, "--domain", "91"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("plant.cpu_affinity = [0,1023]: CPU 1023 is not available to this "
                               "process; available: "));
}

// stdout is the key=value summary: Fast DDS's own error messages go to stderr with ours.
TEST_F(PlantCli, BrokenProfilesFileExitsTwoWithFastDdsMessagesOnStderrOnly) {
  const std::string xml = writeConfig(dir_, "bad.xml", "<?xml version=\"1.0\"?>\n<profiles><x>\n");
  const auto r = runToCompletion({kPlant, "--profiles", xml, "--domain", "91"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_THAT(r.err, HasSubstr("--profiles = '" + xml + "': not a valid Fast DDS XML"));
  EXPECT_THAT(r.err, HasSubstr("XMLPARSER"));  // Fast DDS's own message
}

TEST_F(PlantCli, RealtimeStartWithoutControllerExitsOneWithinTheTimeout) {
  const std::string cfg = writeConfig(dir_, "t.pb.txt", "plant { start_timeout_s: 0.5 }\n");
  const auto start = std::chrono::steady_clock::now();
  const auto r =
      runToCompletion({kPlant, "--config", cfg, "--domain", "92"}, {}, std::chrono::seconds(20));
  const auto elapsed = std::chrono::steady_clock::now() - start;
  EXPECT_FALSE(r.timed_out);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_LT(elapsed, std::chrono::seconds(10));
  EXPECT_GE(elapsed, std::chrono::milliseconds(500));
  EXPECT_THAT(r.err, HasSubstr("domain 92"));
  EXPECT_THAT(r.err, HasSubstr("start_timeout_s = 0.5 s"));
  // Nobody else on the domain: the message says so and how this plant discovers, so that a
  // network that drops discovery is not taken for a missing controller or a wrong keystore.
  EXPECT_THAT(r.err, HasSubstr("no other DDS participant discovered at all (simple discovery, "
                               "multicast 239.255.0.1:30400 (Fast DDS default)"));
  EXPECT_TRUE(r.out.empty()) << r.out;  // no summary: the loop never ran
}

// GIVEN a plant alone on its domain WHEN it has discovered nobody after 5 s THEN it warns once,
// naming the domain and its discovery settings, while it keeps waiting for a controller.
TEST_F(PlantCli, APlantAloneOnItsDomainSaysSoAndNamesItsDiscovery) {
  const std::string cfg = writeConfig(dir_, "t.pb.txt", "plant { start_timeout_s: 7 }\n");
  const auto r =
      runToCompletion({kPlant, "--config", cfg, "--domain", "98"}, {}, std::chrono::seconds(30));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("no other DDS participant discovered in 5 s on domain 98 "
                               "(simple discovery, multicast 239.255.0.1:31900 (Fast DDS default), "
                               "initial peers: the multicast group (Fast DDS default))"));
  EXPECT_THAT(r.err, HasSubstr("initialPeersList"));  // what to do about it
}

TEST_F(PlantCli, LockstepReproducesTheOfflineRunExactly) {
  // GIVEN a controller answering every state with the classic law
  TestController controller(93, [](uint64_t) { return true; });
  const std::string csv = dir_ + "/lockstep.csv";
  const long steps = 200;
  // WHEN the plant flies 0.2 s in lockstep
  const auto r = runToCompletion(
      {kPlant, "--mode", "lockstep", "--duration", "0.2", "--trajectory", csv, "--domain", "93"},
      {}, std::chrono::seconds(60));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // THEN the trajectory is simulate()'s, bit for bit, the final state's answer included
  const quad::model::Quadrotor plant(quad::model::QuadrotorParams{},
                                     quad::model::ActuatorModel::kIdeal);
  quad::control::ClassicSdre law(quad::model::QuadrotorParams{}, quad::control::SdreWeights{},
                                 quad::control::AltitudeConfig{});
  const quad::sim::Trajectory expected =
      quad::sim::simulate(plant, law, quad::model::paperInitialState(), 1.0 / 1000.0, steps);
  std::string header;
  const auto rows = readTrajectory(csv, &header);
  EXPECT_EQ(header,
            "seq,t,x1,x2,x3,x4,x5,x6,x7,x8,x9,x10,x11,x12,u1,u2,u3,u4,answered_seq,controller,"
            "failsafe");
  ASSERT_EQ(rows.size(), expected.x.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    SCOPED_TRACE("row " + std::to_string(k));
    ASSERT_EQ(rows[k].numbers[0], static_cast<double>(k));
    ASSERT_EQ(rows[k].numbers[1], expected.t[k]);
    for (int i = 0; i < 12; ++i) ASSERT_EQ(rows[k].numbers[2 + i], expected.x[k](i));
    for (int i = 0; i < 4; ++i) ASSERT_EQ(rows[k].numbers[14 + i], expected.u[k](i));
    ASSERT_EQ(rows[k].numbers[18], static_cast<double>(k));
    ASSERT_EQ(rows[k].controller, "classic");
    ASSERT_EQ(rows[k].failsafe, 0);
  }
  const auto kv = quad::testing::parseKeyValues(r.out);
  EXPECT_EQ(kv.at("mode"), "lockstep");
  EXPECT_EQ(kv.at("cycles"), "200");
  EXPECT_EQ(kv.at("controls_on_time"), "201");
  EXPECT_EQ(kv.at("controls_missing"), "0");
  EXPECT_EQ(kv.at("failsafe_entries"), "0");
  EXPECT_EQ(std::stod(kv.at("sim_time_s")), 0.2);
  EXPECT_EQ(std::stod(kv.at("final_attitude_norm")), expected.x.back().segment<6>(6).norm());
  EXPECT_GT(std::stod(kv.at("loop_latency_max_us")), 0.0);
  EXPECT_TRUE(finalArrives(controller));
}

TEST_F(PlantCli, DelayedLockstepReproducesTheDelayedOfflineRunExactly) {
  // GIVEN a controller answering every state with the classic law, and a delay of 7 periods
  TestController controller(170, [](uint64_t) { return true; });
  const long delay = 7, steps = 200;
  const std::string cfg = writeConfig(dir_, "delay.pb.txt",
                                      "plant { mode: PLANT_LOCKSTEP lockstep_delay_periods: 7 }\n");
  const std::string csv = dir_ + "/delayed.csv";
  // WHEN the plant flies 0.2 s in lockstep over DDS
  const auto r = runToCompletion(
      {kPlant, "--config", cfg, "--duration", "0.2", "--trajectory", csv, "--domain", "170"}, {},
      std::chrono::seconds(60));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // THEN the trajectory is the delayed simulate()'s, bit for bit: row n applies the answer to
  // state max(0, n - 7)
  const quad::model::Quadrotor plant(quad::model::QuadrotorParams{},
                                     quad::model::ActuatorModel::kIdeal);
  quad::control::ClassicSdre law(quad::model::QuadrotorParams{}, quad::control::SdreWeights{},
                                 quad::control::AltitudeConfig{});
  quad::sim::SimulateOptions options;
  options.delay_periods = delay;
  const quad::sim::Trajectory expected = quad::sim::simulate(
      plant, law, quad::model::paperInitialState(), 1.0 / 1000.0, steps, options);
  std::string header;
  const auto rows = readTrajectory(csv, &header);
  ASSERT_EQ(rows.size(), expected.x.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    SCOPED_TRACE("row " + std::to_string(k));
    ASSERT_EQ(rows[k].numbers[1], expected.t[k]);
    for (int i = 0; i < 12; ++i) ASSERT_EQ(rows[k].numbers[2 + i], expected.x[k](i));
    for (int i = 0; i < 4; ++i) ASSERT_EQ(rows[k].numbers[14 + i], expected.u[k](i));
    ASSERT_EQ(rows[k].numbers[18],
              static_cast<double>(std::max<long>(0, static_cast<long>(k) - delay)));
    ASSERT_EQ(rows[k].failsafe, 0);
  }
  // The delay changes the flight: the undelayed run differs.
  quad::control::ClassicSdre undelayed_law(quad::model::QuadrotorParams{},
                                           quad::control::SdreWeights{},
                                           quad::control::AltitudeConfig{});
  const quad::sim::Trajectory undelayed = quad::sim::simulate(
      plant, undelayed_law, quad::model::paperInitialState(), 1.0 / 1000.0, steps);
  EXPECT_NE(undelayed.x.back(), expected.x.back());
  const auto kv = quad::testing::parseKeyValues(r.out);
  EXPECT_EQ(kv.at("lockstep_delay_periods"), "7");
  EXPECT_EQ(kv.at("cycles"), "200");
  EXPECT_EQ(kv.at("controls_missing"), "0");
  EXPECT_EQ(std::stod(kv.at("final_attitude_norm")), expected.x.back().segment<6>(6).norm());
  EXPECT_TRUE(finalArrives(controller));
}

TEST_F(PlantCli, ADelayOutsideLockstepOrItsRangeIsAConfigError) {
  const std::string realtime =
      writeConfig(dir_, "rt_delay.pb.txt", "plant { lockstep_delay_periods: 3 }\n");
  auto r = runToCompletion({kPlant, "--config", realtime, "--domain", "171"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("plant.lockstep_delay_periods = 3"));
  EXPECT_THAT(r.err, HasSubstr("PLANT_LOCKSTEP"));
  const std::string huge = writeConfig(
      dir_, "huge_delay.pb.txt", "plant { mode: PLANT_LOCKSTEP lockstep_delay_periods: 10001 }\n");
  r = runToCompletion({kPlant, "--config", huge, "--domain", "171"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("plant.lockstep_delay_periods"));
  EXPECT_THAT(r.err, HasSubstr("10000"));
}

TEST_F(PlantCli, LockstepGivesUpWhenAStateStaysUnanswered) {
  // GIVEN a controller that stops answering at state 50 and a 0.3 s lockstep timeout
  TestController controller(96, [](uint64_t seq) { return seq < 50; });
  const std::string cfg = writeConfig(
      dir_, "ls.pb.txt",
      "plant { mode: PLANT_LOCKSTEP lockstep_timeout_s: 0.3 lockstep_resend_ms: 20 }\n");
  const std::string csv = dir_ + "/ls.csv";
  const auto start = std::chrono::steady_clock::now();
  const auto r = runToCompletion({kPlant, "--config", cfg, "--trajectory", csv, "--domain", "96"},
                                 {}, std::chrono::seconds(60));
  // THEN it exits 1 naming the state, the timeout and the domain, with what it flew written out
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(30));
  EXPECT_THAT(r.err, HasSubstr("no control answering state 50"));
  EXPECT_THAT(r.err, HasSubstr("lockstep_timeout_s = 0.3 s"));
  EXPECT_THAT(r.err, HasSubstr("domain 96"));
  const auto kv = quad::testing::parseKeyValues(r.out);
  EXPECT_EQ(kv.at("cycles"), "50");
  EXPECT_EQ(kv.at("controls_on_time"), "50");
  // The state was resent while waiting; each copy reached the controller.
  EXPECT_GT(controller.states(), 55u);
  std::string header;
  EXPECT_EQ(readTrajectory(csv, &header).size(), 51u);
  EXPECT_TRUE(finalArrives(controller));
}

TEST_F(PlantCli, RealtimeEntersAndLeavesTheFailsafeWhenTheControllerPauses) {
  // GIVEN a 200 Hz loop with the failsafe after 10 periods, and a controller that does not answer
  // states 40..79
  TestController controller(
      94, [](uint64_t seq) { return seq < 40 || seq >= 80; }, /*deadline_s=*/5.0 / 200);
  const std::string cfg =
      writeConfig(dir_, "rt.pb.txt",
                  "loop { rate_hz: 200 }\nplant { duration_s: 0.75 failsafe_after_periods: 10 }\n");
  const std::string csv = dir_ + "/rt.csv";
  const auto r = runToCompletion({kPlant, "--config", cfg, "--trajectory", csv, "--domain", "94"},
                                 {}, std::chrono::seconds(60));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // THEN the failsafe starts at the 10th unanswered state (49, or earlier if an answer before 40
  // came late on a loaded machine) and ends at the first on-time answer (80, or soon after)
  EXPECT_THAT(r.err, ContainsRegex("failsafe entered at seq 4[0-9] \\(no valid control for 10 "
                                   "periods\\)"));
  EXPECT_THAT(r.err, ContainsRegex("failsafe left at seq 8[0-9]"));
  const auto kv = quad::testing::parseKeyValues(r.out);
  EXPECT_EQ(kv.at("mode"), "realtime");
  EXPECT_EQ(kv.at("cycles"), "150");
  EXPECT_GE(std::stoi(kv.at("failsafe_entries")), 1);
  EXPECT_GE(std::stoi(kv.at("failsafe_exits")), 1);
  EXPECT_GE(std::stoi(kv.at("controls_missing")), 40);
  EXPECT_EQ(std::stoi(kv.at("controls_on_time")) + std::stoi(kv.at("controls_missing")), 150);
  std::string header;
  const auto rows = readTrajectory(csv, &header);
  ASSERT_EQ(rows.size(), 151u);
  EXPECT_EQ(rows[49].failsafe, 1);
  EXPECT_EQ(rows[49].numbers[14], 0.5 * 9.81);  // hover thrust m*g
  EXPECT_EQ(rows[49].numbers[15], 0.0);
  EXPECT_EQ(rows[49].controller, "none");
  EXPECT_EQ(rows[49].numbers[18], -1.0);
  EXPECT_EQ(rows[39].failsafe, 0);
  EXPECT_LE(rows[39].numbers[18], 39.0);  // answered, or held from an earlier answer
  EXPECT_EQ(rows[95].failsafe, 0);
  EXPECT_EQ(rows[95].controller, "classic");
  EXPECT_TRUE(finalArrives(controller));
}

TEST_F(PlantCli, HugeControlsEndInTheTerminalSafeStateWithoutANonFiniteState) {
  // GIVEN a controller answering every state on time with torque inputs of 9e5 (below the
  // plant's control limit of 1e6, far beyond what the vehicle can do)
  TestController controller(
      130, [](uint64_t) { return true; }, /*deadline_s=*/5.0 / 1000,
      [](const quad::model::State&) { return quad::model::Input(0.5 * 9.81, 9e5, 9e5, 9e5); });
  const std::string csv = dir_ + "/huge.csv";
  // WHEN the plant flies 2 s in real time
  const auto start = std::chrono::steady_clock::now();
  const auto r = runToCompletion(
      {kPlant, "--duration", "2", "--trajectory", csv, "--domain", "130"}, {},
      std::chrono::seconds(60));
  ASSERT_FALSE(r.timed_out);
  // THEN it stops at the first step that leaves the envelope, with the documented status 3
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(30));
  // (the first component beyond its bound: an angle or an angular rate)
  EXPECT_THAT(r.err, ContainsRegex("terminal safe state: step 0 -> 1 gave x\\[([6-9]|1[01])\\] "
                                   "\\((phi|theta|psi)(dot)?\\) = "));
  EXPECT_THAT(r.err, ContainsRegex("must be finite and \\|(phi|theta|psi)(dot)?\\| <= 20"));
  EXPECT_THAT(r.err, HasSubstr("(plant.state_envelope) with input u = [4.905"));
  // and the summary says why
  const auto kv = quad::testing::parseKeyValues(r.out);
  ASSERT_TRUE(kv.count("terminal")) << r.out;
  EXPECT_EQ(kv.at("terminal"), "state_envelope");
  EXPECT_THAT(kv.at("terminal_reason"), HasSubstr("step 0 -> 1 gave x["));
  EXPECT_THAT(kv.at("terminal_reason"), HasSubstr("plant.state_envelope"));
  EXPECT_EQ(kv.at("cycles"), "0");
  EXPECT_EQ(std::stod(kv.at("final_attitude_norm")),
            quad::model::paperInitialState().segment<6>(6).norm());
  // No state the controller received was ever non-finite; the last valid one came as final.
  EXPECT_TRUE(finalArrives(controller));
  EXPECT_EQ(controller.nonFiniteStates(), 0u);
  EXPECT_EQ(controller.finalSeq(), 0u);
  std::string header;
  const auto rows = readTrajectory(csv, &header);
  ASSERT_EQ(rows.size(), 1u);  // state 0 with the input that would have left the envelope
  EXPECT_EQ(rows[0].numbers[15], 9e5);
}

TEST_F(PlantCli, LockstepHugeControlsNeverPublishANonFiniteState) {
  // GIVEN the widest envelope allowed (1e9 on every bound) and a controller answering every
  // state with torque inputs of 9e5: the rates soon make RK4 diverge towards inf and NaN
  TestController controller(
      131, [](uint64_t) { return true; }, 0.0,
      [](const quad::model::State&) { return quad::model::Input(0.5 * 9.81, 9e5, 9e5, 9e5); });
  const std::string cfg = writeConfig(
      dir_, "ls.pb.txt",
      "plant { mode: PLANT_LOCKSTEP state_envelope { max_abs_position_m: 1e9 "
      "max_abs_velocity_mps: 1e9 max_abs_angle_rad: 1e9 max_abs_angular_rate_radps: 1e9 } }\n");
  const auto r = runToCompletion({kPlant, "--config", cfg, "--duration", "1", "--domain", "131"},
                                 {}, std::chrono::seconds(60));
  ASSERT_FALSE(r.timed_out);
  // THEN a step gives a state beyond 1e9 or a non-finite one, and the plant stops there
  EXPECT_EQ(r.exit_code, 3) << r.err;
  const auto kv = quad::testing::parseKeyValues(r.out);
  ASSERT_TRUE(kv.count("terminal")) << r.out;
  EXPECT_EQ(kv.at("terminal"), "state_envelope");
  EXPECT_GE(std::stol(kv.at("cycles")), 1);
  EXPECT_LT(std::stol(kv.at("cycles")), 1000);
  EXPECT_TRUE(finalArrives(controller));
  EXPECT_EQ(controller.nonFiniteStates(), 0u);
  EXPECT_EQ(controller.finalSeq(), static_cast<uint64_t>(std::stol(kv.at("cycles"))));
}

TEST_F(PlantCli, SigintEndsAnUnboundedRunCleanly) {
  TestController controller(
      95, [](uint64_t) { return true; }, /*deadline_s=*/5.0 / 1000);
  const std::string csv = dir_ + "/sigint.csv";
  ChildProcess plant;
  plant.start({kPlant, "--duration", "0", "--trajectory", csv, "--domain", "95"}, {}, dir_ + "/out",
              dir_ + "/err");
  ASSERT_TRUE(
      quad::testing::waitForFileContains(dir_ + "/err", "loop starts", std::chrono::seconds(20)))
      << readFile(dir_ + "/err");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  plant.signal(SIGINT);
  const auto status = plant.waitFor(std::chrono::seconds(10));
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(*status, 0) << readFile(dir_ + "/err");
  const auto kv = quad::testing::parseKeyValues(readFile(dir_ + "/out"));
  ASSERT_TRUE(kv.count("cycles")) << readFile(dir_ + "/out");
  const long cycles = std::stol(kv.at("cycles"));
  EXPECT_GT(cycles, 50);
  std::string header;
  const auto rows = readTrajectory(csv, &header);
  ASSERT_EQ(rows.size(), static_cast<std::size_t>(cycles) + 1);  // states 0..cycles
  EXPECT_EQ(rows.back().numbers[0], static_cast<double>(cycles));
  EXPECT_THAT(readFile(dir_ + "/err"), HasSubstr("stopped by SIGINT"));
  EXPECT_TRUE(finalArrives(controller));
}

}  // namespace
