// Integration tests of the distributed system: quad_plant, quad_controller, quad_monitor and
// quadctl started as separate processes over real Fast DDS (default transports: shared memory
// and UDP on loopback). Each test uses its own DDS domain id so that ctest can run them in
// parallel without one test seeing another's participants. Every wait is bounded.

#include <gtest/gtest.h>
#include <sched.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "common/config/system_config.h"
#include "common/control/sdre.h"
#include "common/model/quadrotor.h"
#include "common/sim/closed_loop.h"
#include "process_util.h"
#include "summary_util.h"

namespace {

using quad::testing::ChildProcess;
using quad::testing::parseKeyValues;
using quad::testing::readFile;
using quad::testing::runToCompletion;
using quad::testing::waitForFileContains;
using namespace std::chrono_literals;

using quad::testing::KeyValues;
using quad::testing::number;

using quad::testing::readTrajectoryCsv;

// What the monitor logs when it first hears a controller's status (monitor_node.cc).
constexpr const char* kControllerHeard = "controller status heard";

quad::model::State stateOf(const quad::testing::TrajectoryCsvRow& r) {
  return Eigen::Map<const quad::model::State>(r.x.data());
}

class SystemTest : public ::testing::Test {
 protected:
  // Each test passes its own domain id.
  void setUpRun(int domain, const std::string& config_text) {
    domain_ = std::to_string(domain);
    dir_ = quad::testing::makeTempDir("quad_system_");
    config_ = dir_ + "/system.pb.txt";
    std::ofstream(config_) << config_text;
  }
  // A passing test leaves nothing behind; a failing one keeps its outputs for a look.
  void TearDown() override {
    if (dir_.empty()) return;
    if (HasFailure()) {
      std::printf("outputs kept in %s\n", dir_.c_str());
      return;
    }
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }

  std::vector<std::string> common() const {
    return {"--config", config_, "--domain", domain_, "--profiles", QUAD_PROFILES_FILE};
  }

  // prefix: a command the service runs under (e.g. ip netns exec NS).
  void startPlant(ChildProcess* p, const std::vector<std::string>& extra = {},
                  const std::vector<std::string>& prefix = {}) {
    std::vector<std::string> argv = prefix;
    argv.push_back(QUAD_PLANT_BIN);
    for (const auto& a : common()) argv.push_back(a);
    argv.push_back("--trajectory");
    argv.push_back(dir_ + "/trajectory.csv");
    for (const auto& a : extra) argv.push_back(a);
    p->start(argv, {}, dir_ + "/plant.out", dir_ + "/plant.err");
  }
  void startController(ChildProcess* p, const std::string& tag = "controller",
                       const std::vector<std::string>& prefix = {}) {
    std::vector<std::string> argv = prefix;
    argv.push_back(QUAD_CONTROLLER_BIN);
    for (const auto& a : common()) argv.push_back(a);
    p->start(argv, {}, dir_ + "/" + tag + ".out", dir_ + "/" + tag + ".err");
  }
  void startMonitor(ChildProcess* p) {
    std::vector<std::string> argv = {QUAD_MONITOR_BIN};
    for (const auto& a : common()) argv.push_back(a);
    argv.push_back("--log");
    argv.push_back(dir_ + "/run.qlog");
    p->start(argv, {}, dir_ + "/monitor.out", dir_ + "/monitor.err");
  }
  /// Starts the monitor and the controller and waits up to 30 s until the monitor has heard the
  /// controller (its status, published from start-up). Before the plant: a flight the test asks
  /// the monitor about is then heard from its first control.
  void startMonitorAndController(ChildProcess* monitor, ChildProcess* controller) {
    startMonitor(monitor);
    startController(controller);
    ASSERT_TRUE(waitForFileContains(dir_ + "/monitor.err", kControllerHeard, 30s))
        << "the monitor has not heard the controller within 30 s: monitor and controller did "
           "not match (their DDS-Security handshake did not complete)"
        << diagnostics();
  }
  /// A whole real-time flight the monitor hears from its first control: monitor and controller,
  /// then the plant until it ends (60 s at most), then both stopped with SIGINT (20 s each),
  /// each ending with exit 0. The summaries are then in plant.out, controller.out, monitor.out.
  void flyMonitored() {
    ChildProcess monitor, controller, plant;
    startMonitorAndController(&monitor, &controller);
    if (HasFatalFailure()) return;
    startPlant(&plant);
    ASSERT_EQ(plant.waitFor(60s), std::optional<int>(0)) << diagnostics();
    std::this_thread::sleep_for(500ms);  // the last plant report reaches the monitor
    controller.signal(SIGINT);
    monitor.signal(SIGINT);
    ASSERT_EQ(controller.waitFor(20s), std::optional<int>(0)) << diagnostics();
    ASSERT_EQ(monitor.waitFor(20s), std::optional<int>(0)) << diagnostics();
  }
  /// quadctl with its own `--timeout` of `quadctl_timeout_s`, killed after `timeout`.
  quad::testing::RunResult quadctl(const std::vector<std::string>& args,
                                   std::chrono::milliseconds timeout = 20s,
                                   const std::string& quadctl_timeout_s = "5") {
    std::vector<std::string> argv = {QUAD_QUADCTL_BIN,   "--domain",  domain_,
                                     "--profiles",       QUAD_PROFILES_FILE,
                                     "--timeout",        quadctl_timeout_s};
    for (const auto& a : args) argv.push_back(a);
    return runToCompletion(argv, {}, timeout);
  }
  // Waits until the controller has answered at least `count` states (polling quadctl status).
  bool waitForStates(long count, std::chrono::seconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      const auto r = quadctl({"status"});
      const auto kv = parseKeyValues(r.out);
      if (r.exit_code == 0 && kv.count("states_received") != 0 &&
          std::stol(kv.at("states_received")) >= count) {
        return true;
      }
      std::this_thread::sleep_for(100ms);
    }
    return false;
  }
  std::string file(const std::string& name) const { return readFile(dir_ + "/" + name); }
  std::string diagnostics() const {
    return "\n--- plant.err\n" + file("plant.err") + "\n--- controller.err\n" +
           file("controller.err") + "\n--- monitor.err\n" + file("monitor.err");
  }

  std::string domain_;
  std::string dir_;
  std::string config_;
};

// Every cycle was solved exactly once: the controller solved `cycles` states (what it answered
// again for a resent state is a repeat, not a solve), and every second answer the plant saw is
// accounted for by a state it resent.
void expectEachCycleSolvedOnce(const std::map<std::string, std::string>& plant_kv,
                               const std::map<std::string, std::string>& controller_kv,
                               long cycles) {
  EXPECT_EQ(number(controller_kv, "controls_published") - number(controller_kv, "states_repeated"),
            static_cast<double>(cycles));
  EXPECT_LE(number(plant_kv, "controls_duplicate"), number(plant_kv, "states_resent"));
  EXPECT_LE(number(controller_kv, "states_repeated"), number(plant_kv, "states_resent"));
}

std::string lockstepConfig(const std::string& controller, double duration_s, bool paced,
                           double resend_ms = 50) {
  std::ostringstream c;
  c << "plant { mode: PLANT_LOCKSTEP duration_s: " << duration_s
    << " lockstep_paced: " << (paced ? "true" : "false") << " lockstep_resend_ms: " << resend_ms
    << " }\n"
    << "controller { initial_controller: " << controller << " }\n";
  return c.str();
}

// GIVEN the paper's scenario in lockstep over DDS WHEN it is flown THEN every state equals the
// offline closed-loop run of the core library to 1e-9.
void expectLockstepMatchesOffline(SystemTest* t, ChildProcess* plant, ChildProcess* controller,
                                  quad::control::ControllerKind kind, const std::string& dir) {
  ASSERT_EQ(plant->waitFor(120s), std::optional<int>(0));
  controller->signal(SIGINT);
  ASSERT_EQ(controller->waitFor(20s), std::optional<int>(0));
  (void)t;

  const auto cfg = quad::config::loadSystemConfig(dir + "/system.pb.txt");
  const quad::model::Quadrotor model(cfg.params, cfg.actuator);
  std::unique_ptr<quad::control::Controller> law;
  if (kind == quad::control::ControllerKind::kClassic) {
    law = std::make_unique<quad::control::ClassicSdre>(cfg.params, cfg.controller.weights,
                                                       cfg.controller.altitude);
  } else {
    law = std::make_unique<quad::control::ModifiedSdre>(cfg.params, cfg.controller.weights,
                                                        cfg.controller.altitude);
  }
  const auto offline =
      quad::sim::simulate(model, *law, cfg.plant.x0, cfg.loop.dt_s, cfg.plant.steps);
  const auto rows = readTrajectoryCsv(dir + "/trajectory.csv");
  ASSERT_EQ(rows.size(), offline.x.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    ASSERT_EQ(rows[k].seq, static_cast<long>(k));
    worst = std::max(worst, (stateOf(rows[k]) - offline.x[k]).cwiseAbs().maxCoeff());
  }
  EXPECT_LE(worst, 1e-9) << "largest state difference DDS vs offline";
  // It converged, as offline.
  EXPECT_LT(stateOf(rows.back()).segment<6>(6).norm(), 0.1);
}

TEST_F(SystemTest, LockstepClassicOverDdsMatchesOfflineRunTo1e9) {
  // Resend after 1 ms (the shortest allowed) so that slow round trips make the plant resend:
  // the classic law's warm start must still see each cycle once, or the run drifts from offline.
  setUpRun(61, lockstepConfig("CONTROLLER_CLASSIC", 5.0, false, 1));
  ChildProcess controller, plant;
  startController(&controller);
  startPlant(&plant);
  expectLockstepMatchesOffline(this, &plant, &controller, quad::control::ControllerKind::kClassic,
                               dir_);
  const auto kv = parseKeyValues(file("plant.out"));
  EXPECT_EQ(number(kv, "controls_missing"), 0) << diagnostics();
  expectEachCycleSolvedOnce(kv, parseKeyValues(file("controller.out")), 5001);
}

TEST_F(SystemTest, LockstepModifiedOverDdsMatchesOfflineRunTo1e9) {
  setUpRun(62, lockstepConfig("CONTROLLER_MODIFIED", 5.0, false));
  ChildProcess controller, plant;
  startController(&controller);
  startPlant(&plant);
  expectLockstepMatchesOffline(this, &plant, &controller, quad::control::ControllerKind::kModified,
                               dir_);
}

// GIVEN the real controller and plant in lockstep with a delay of 30 periods (q1_r1, whose margin
// is 41) WHEN 2 s are flown over DDS THEN the trajectory is the delayed offline run, bit for bit.
TEST_F(SystemTest, DelayedLockstepOverDdsEqualsTheDelayedOfflineRunBitForBit) {
  setUpRun(172,
           "plant { mode: PLANT_LOCKSTEP duration_s: 2 lockstep_delay_periods: 30 }\n"
           "controller { initial_controller: CONTROLLER_CLASSIC }\n");
  ChildProcess controller, plant;
  startController(&controller);
  startPlant(&plant);
  ASSERT_EQ(plant.waitFor(120s), std::optional<int>(0)) << diagnostics();
  controller.signal(SIGINT);
  ASSERT_EQ(controller.waitFor(20s), std::optional<int>(0));
  const auto cfg = quad::config::loadSystemConfig(dir_ + "/system.pb.txt");
  ASSERT_EQ(cfg.plant.lockstep_delay_periods, 30);
  const quad::model::Quadrotor model(cfg.params, cfg.actuator);
  quad::control::ClassicSdre law(cfg.params, cfg.controller.weights, cfg.controller.altitude);
  quad::sim::SimulateOptions options;
  options.delay_periods = 30;
  const auto offline =
      quad::sim::simulate(model, law, cfg.plant.x0, cfg.loop.dt_s, cfg.plant.steps, options);
  const auto rows = readTrajectoryCsv(dir_ + "/trajectory.csv");
  ASSERT_EQ(rows.size(), offline.x.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    ASSERT_EQ(rows[k].seq, static_cast<long>(k));
    ASSERT_EQ(stateOf(rows[k]), offline.x[k]) << "row " << k;
    ASSERT_EQ(rows[k].answered_seq, offline.answered[k]) << "row " << k;
  }
  const auto kv = parseKeyValues(file("plant.out"));
  EXPECT_EQ(number(kv, "lockstep_delay_periods"), 30);
  EXPECT_EQ(number(kv, "controls_missing"), 0) << diagnostics();
}

// GIVEN the three services in real time at 1 kHz WHEN the vehicle flies 10 s THEN the loop runs
// under control: the controller answers in real time, the attitude converges, any failsafe is
// left again, and the monitor sees the sampled loop. The bounds are what a loaded 2-core VM under
// the sanitizers can promise (it stops a virtual CPU for up to ~30 ms now and then, longer than
// the 20-period failsafe threshold); how often the loop misses is measured by
// deploy/bench_latency.sh (docs/benchmarks.md), not here.
TEST_F(SystemTest, RealtimeAt1kHzFor10sFliesUnderControl) {
  setUpRun(63, "loop { rate_hz: 1000 }\nplant { mode: PLANT_REALTIME duration_s: 10 }\n");
  flyMonitored();
  if (HasFatalFailure()) return;

  const auto plant_kv = parseKeyValues(file("plant.out"));
  const double cycles = number(plant_kv, "cycles");
  EXPECT_GE(cycles, 10000);
  // At least 90 % of the cycles flew their own answer: a controller that does not keep up in
  // real time fails (host stalls cost tens of cycles each; the sanitizers a few per cent).
  // Under AddressSanitizer with DDS-Security the instrumented services' per-message decryption
  // path misses 12-14 % (three runs, 2026-12-18): 75 % there.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  constexpr double kMinAnswered = 0.75;
#else
  constexpr double kMinAnswered = 0.9;
#endif
  EXPECT_LE(number(plant_kv, "controls_missing"), (1.0 - kMinAnswered) * cycles) << diagnostics();
  // A host stall may trip the failsafe; the plant must leave it at the next answer (a stall at
  // the very end may leave the last entry open) and fly nearly all of the run under control.
  EXPECT_LE(number(plant_kv, "failsafe_entries") - number(plant_kv, "failsafe_exits"), 1)
      << diagnostics();
  EXPECT_LE(number(plant_kv, "failsafe_cycles"), 0.1 * cycles) << diagnostics();
  EXPECT_LE(number(plant_kv, "controls_duplicate"), number(plant_kv, "states_resent"));
  EXPECT_LT(number(plant_kv, "final_attitude_norm"), 0.1);
  const auto mon_kv = parseKeyValues(file("monitor.out"));
  EXPECT_GT(number(mon_kv, "loop_latency_p50_us_classic"), 0.0) << file("monitor.out");
  // The monitor (default every_nth_cycle 10) logged the state and control of one cycle in ten,
  // not every one: about 2 * cycles / 10 records, plus ~10 reports and ~1 status per second.
  const double sampled = 2.0 * number(plant_kv, "cycles") / 10.0;
  // Best-effort samples lost in host stalls are counted, not retried: most must arrive.
  EXPECT_GT(number(mon_kv, "records_written"), 0.8 * sampled) << file("monitor.out");
  EXPECT_LT(number(mon_kv, "records_written"), sampled + 1000.0) << file("monitor.out");
  EXPECT_LE(number(mon_kv, "lost_samples"), 0.1 * sampled) << file("monitor.out");
  // The writers' own deadline counts reach the monitor's table through the plant's reports and
  // the controller's status, either of which may lag the final count (a report lost at the
  // end, a status heartbeat not yet sent): never more than the writer counted.
  const auto ctl_kv = parseKeyValues(file("controller.out"));
  const std::string table = file("monitor.out");
  for (const auto& [needle, kv] : {std::pair{std::string("(plant state writer "), &plant_kv},
                                   std::pair{std::string("controller control writer "), &ctl_kv}}) {
    const auto pos = table.find(needle);
    ASSERT_NE(pos, std::string::npos) << table;
    EXPECT_LE(std::stod(table.substr(pos + needle.size())), number(*kv, "deadline_misses"))
        << table;
  }
  EXPECT_GE(number(ctl_kv, "control_gap_max_ms"), 0.5);  // 1 kHz: gaps of about 1 ms
  EXPECT_GE(number(plant_kv, "state_gap_max_ms"), 0.5);
}

// GIVEN two real-time flights, the second with the controller's control-path clock shifted by
// 37 ms (controller.test_clock_shift_ms) WHEN each is flown THEN the plant's clock-offset
// estimate finds the shift within its bound, and the one-way latencies per direction of the
// plant and of the monitor do not move by anything like it (uncorrected, one direction would
// read 37 ms and the other a negative time).
TEST_F(SystemTest, OneWayLatencyPerDirectionDoesNotDependOnTheControllersClock) {
  std::map<std::string, std::string> plant_kv[2], mon_kv[2];
  const double shift_us[2] = {0.0, 37000.0};
  for (int run = 0; run < 2; ++run) {
    setUpRun(117,
             "loop { rate_hz: 1000 }\nplant { mode: PLANT_REALTIME duration_s: 3 }\n"
             "controller { test_clock_shift_ms: " +
                 std::to_string(shift_us[run] / 1000.0) + " }\n");
    flyMonitored();
    if (HasFatalFailure()) return;
    plant_kv[run] = parseKeyValues(file("plant.out"));
    mon_kv[run] = parseKeyValues(file("monitor.out"));
    const auto& p = plant_kv[run];
    SCOPED_TRACE("shift " + std::to_string(shift_us[run]) + " us\n" + file("plant.out"));
    // One host, one clock: the true offset is the shift, and it lies within the bound (the two
    // one-way delays of the best exchange are >= 0). +1 us: the summary's rounding.
    EXPECT_LE(std::abs(number(p, "clock_offset_us") - shift_us[run]),
              number(p, "clock_offset_bound_us") + 1.0);
    EXPECT_EQ(number(p, "clock_exchanges_refused"), 0.0);
    EXPECT_GE(number(p, "one_way_samples"), 0.9 * number(p, "controls_on_time"));
    for (const char* direction : {"to_controller", "to_plant"}) {
      const std::string key = std::string("one_way_") + direction + "_p50_us";
      EXPECT_GT(number(p, key), 0.0) << key;
      EXPECT_LT(number(p, key), 5000.0) << key;  // far from 37 ms
      EXPECT_GT(number(mon_kv[run], key), 0.0) << key << "\n" << file("monitor.out");
      EXPECT_LT(number(mon_kv[run], key), 5000.0) << key << "\n" << file("monitor.out");
    }
    EXPECT_LE(std::abs(number(mon_kv[run], "clock_offset_us") - shift_us[run]),
              number(mon_kv[run], "clock_offset_bound_us") + 1.0)
        << file("monitor.out");
    if (HasFailure()) return;  // TearDown keeps this run's folder
    if (run == 0) {
      std::error_code ec;
      std::filesystem::remove_all(dir_, ec);
    }
  }
  // The same loop with and without the shift: the per-direction medians agree to well under the
  // shift (run-to-run variation on a loaded 2-core machine is tens of us, the bounds similar).
  for (const char* key : {"one_way_to_controller_p50_us", "one_way_to_plant_p50_us"}) {
    EXPECT_LT(std::abs(number(plant_kv[1], key) - number(plant_kv[0], key)), 2000.0) << key;
  }
}

// GIVEN a paced lockstep flight WHEN the controller is swapped classic -> modified -> classic
// mid-flight THEN every cycle is answered exactly once and the law changes exactly at the
// sequence numbers the controller's status reports.
TEST_F(SystemTest, SwapMidFlightBothDirectionsMissesAndDuplicatesNoCycle) {
  setUpRun(64, lockstepConfig("CONTROLLER_CLASSIC", 6.0, true));
  ChildProcess monitor, controller, plant;
  startMonitorAndController(&monitor, &controller);
  if (HasFatalFailure()) return;
  startPlant(&plant);
  ASSERT_TRUE(waitForStates(500, 30s)) << diagnostics();
  auto to_modified = quadctl({"swap", "modified"});
  ASSERT_EQ(to_modified.exit_code, 0) << to_modified.out << to_modified.err << diagnostics();
  std::this_thread::sleep_for(1s);
  auto to_classic = quadctl({"swap", "classic"});
  ASSERT_EQ(to_classic.exit_code, 0) << to_classic.out << to_classic.err << diagnostics();
  ASSERT_EQ(plant.waitFor(60s), std::optional<int>(0)) << diagnostics();
  std::this_thread::sleep_for(300ms);
  controller.signal(SIGINT);
  monitor.signal(SIGINT);
  ASSERT_EQ(controller.waitFor(20s), std::optional<int>(0));
  ASSERT_EQ(monitor.waitFor(20s), std::optional<int>(0));

  const long modified_from = std::stol(parseKeyValues(to_modified.out).at("active_since_seq"));
  const long classic_from = std::stol(parseKeyValues(to_classic.out).at("active_since_seq"));
  ASSERT_LT(modified_from, classic_from);

  const auto rows = readTrajectoryCsv(dir_ + "/trajectory.csv");
  ASSERT_EQ(rows.size(), 6001u);
  for (const auto& r : rows) {
    ASSERT_EQ(r.answered_seq, r.seq) << "cycle not answered by its own control";
    const std::string expected =
        (r.seq >= modified_from && r.seq < classic_from) ? "modified" : "classic";
    ASSERT_EQ(r.controller, expected) << "at seq " << r.seq;
  }
  const auto kv = parseKeyValues(file("plant.out"));
  EXPECT_EQ(number(kv, "controls_missing"), 0);
  EXPECT_EQ(number(kv, "controls_late"), 0);
  const auto ctl = parseKeyValues(file("controller.out"));
  expectEachCycleSolvedOnce(kv, ctl, 6001);
  EXPECT_EQ(number(ctl, "swaps_applied"), 2);
  const auto mon = parseKeyValues(file("monitor.out"));
  EXPECT_EQ(number(mon, "swap_events"), 2) << file("monitor.out");
}

// GIVEN a flying vehicle WHEN four quadctl swaps are sent at once, three times over THEN every
// requester gets a final answer (the status topic keeps only the newest sample, so a status
// about a later request may replace the one about yours: the recent-request list carries it):
// applied (exit 0) or superseded by a newer request before it took effect (exit 4), never a
// timeout; and the controller applied exactly the requests reported applied.
TEST_F(SystemTest, ConcurrentSwapsEachGetAFinalAnswer) {
  // Paced lockstep for longer than the test takes (the plant is stopped at the end).
  setUpRun(69, lockstepConfig("CONTROLLER_CLASSIC", 120.0, true));
  ChildProcess controller, plant;
  startController(&controller);
  startPlant(&plant);
  ASSERT_TRUE(waitForStates(200, 30s)) << diagnostics();
  int applied = 0, superseded = 0;
  for (int round = 0; round < 3; ++round) {
    std::vector<quad::testing::RunResult> results(4);
    std::vector<std::thread> requesters;
    // Four new participants at once, each authenticating with every other one: a pair's
    // DDS-Security handshake can take several seconds then (docs/security.md, Known limits),
    // so each quadctl waits up to 20 s.
    for (std::size_t i = 0; i < results.size(); ++i) {
      requesters.emplace_back([this, &results, i] {
        results[i] = quadctl({"swap", i % 2 == 0 ? "modified" : "classic"}, 40s, "20");
      });
    }
    for (auto& t : requesters) t.join();
    int applied_this_round = 0;
    for (const auto& r : results) {
      ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 4) << "exit " << r.exit_code << "\n"
                                                        << r.out << r.err << diagnostics();
      if (r.exit_code == 0) ++applied_this_round;
      if (r.exit_code == 4) {
        EXPECT_NE(r.err.find("superseded: request"), std::string::npos) << r.err;
      }
    }
    EXPECT_GE(applied_this_round, 1) << "the newest request of a round takes effect";
    applied += applied_this_round;
    superseded += 4 - applied_this_round;
  }
  controller.signal(SIGINT);
  ASSERT_EQ(controller.waitFor(20s), std::optional<int>(0)) << diagnostics();
  plant.signal(SIGINT);
  (void)plant.waitFor(20s);
  const auto ctl = parseKeyValues(file("controller.out"));
  EXPECT_EQ(number(ctl, "swaps_applied"), applied) << "superseded: " << superseded;
  EXPECT_EQ(number(ctl, "swaps_rejected"), 0);
}

// GIVEN a flying vehicle WHEN a swap names an unknown law or invalid weights THEN the request is
// rejected with the reason and the running law keeps answering every cycle.
TEST_F(SystemTest, InvalidSwapIsRejectedAndRunningLawUntouched) {
  setUpRun(65, lockstepConfig("CONTROLLER_CLASSIC", 3.0, true));
  ChildProcess controller, plant;
  startController(&controller);
  startPlant(&plant);
  ASSERT_TRUE(waitForStates(200, 30s)) << diagnostics();
  const auto unknown = quadctl({"swap", "pid"});
  EXPECT_EQ(unknown.exit_code, 3) << unknown.out << unknown.err;
  EXPECT_NE(unknown.err.find("pid"), std::string::npos) << unknown.err;
  EXPECT_NE(unknown.err.find("classic, modified"), std::string::npos) << unknown.err;
  const auto bad_q = quadctl({"swap", "modified", "--q", "1,1,0,1,1,1"});
  EXPECT_EQ(bad_q.exit_code, 3) << bad_q.out << bad_q.err;
  EXPECT_NE(bad_q.err.find("q"), std::string::npos) << bad_q.err;
  const auto status = parseKeyValues(quadctl({"status"}).out);
  EXPECT_EQ(status.at("active_controller"), "classic");
  EXPECT_EQ(status.at("last_request_result"), "rejected");
  ASSERT_EQ(plant.waitFor(60s), std::optional<int>(0)) << diagnostics();
  controller.signal(SIGINT);
  ASSERT_EQ(controller.waitFor(20s), std::optional<int>(0));
  for (const auto& r : readTrajectoryCsv(dir_ + "/trajectory.csv")) {
    ASSERT_EQ(r.controller, "classic") << "at seq " << r.seq;
    ASSERT_EQ(r.answered_seq, r.seq);
  }
  EXPECT_EQ(number(parseKeyValues(file("controller.out")), "swaps_rejected"), 2);
}

// "Cpus_allowed_list" of every thread of process `pid` (/proc/<pid>/task/<tid>/status), by
// thread id; empty if the process is gone.
std::map<std::string, std::string> cpusOfEveryThread(pid_t pid) {
  std::map<std::string, std::string> out;
  std::error_code ec;
  const std::string task = "/proc/" + std::to_string(pid) + "/task";
  for (const auto& entry : std::filesystem::directory_iterator(task, ec)) {
    std::istringstream status(readFile(entry.path().string() + "/status"));
    for (std::string line; std::getline(status, line);) {
      const std::string key = "Cpus_allowed_list:";
      if (line.rfind(key, 0) == 0) {
        out[entry.path().filename().string()] =
            line.substr(line.find_first_not_of(" \t", key.size()));
      }
    }
  }
  return out;
}

// GIVEN plant.cpu_affinity and controller.cpu_affinity naming one CPU WHEN both fly THEN every
// thread of each process, Fast DDS's receive, event and security threads included, runs on that
// CPU only, and the flight is under control.
TEST_F(SystemTest, CpuAffinityPlacesEveryThreadOfPlantAndController) {
  cpu_set_t mine;
  CPU_ZERO(&mine);
  ASSERT_EQ(sched_getaffinity(0, sizeof mine, &mine), 0);
  int cpu = -1;
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &mine)) cpu = c;  // the last CPU offered to the test
  }
  ASSERT_GE(cpu, 0);
  const std::string id = std::to_string(cpu);
  setUpRun(116, "plant { mode: PLANT_REALTIME duration_s: 4 cpu_affinity: " + id +
                    " }\ncontroller { cpu_affinity: " + id + " }\n");
  ChildProcess controller, plant;
  startController(&controller);
  startPlant(&plant);
  // The controller answers states: both participants, their DDS-Security handshake and every
  // thread they start for it exist.
  ASSERT_TRUE(waitForStates(500, 30s)) << diagnostics();
  for (const auto& [name, process] : {std::pair{"plant", &plant}, {"controller", &controller}}) {
    const auto threads = cpusOfEveryThread(process->pid());
    EXPECT_GE(threads.size(), 5u) << name << ": the loop, logging and Fast DDS's threads";
    for (const auto& [tid, cpus] : threads) {
      EXPECT_EQ(cpus, id) << name << " thread " << tid << " runs on CPUs " << cpus;
    }
  }
  ASSERT_EQ(plant.waitFor(60s), std::optional<int>(0)) << diagnostics();
  controller.signal(SIGINT);
  ASSERT_EQ(controller.waitFor(20s), std::optional<int>(0)) << diagnostics();
  for (const char* name : {"plant", "controller"}) {
    const std::string line = "every thread runs on CPU " + id + " (" + name + ".cpu_affinity)";
    EXPECT_NE(file(std::string(name) + ".err").find(line), std::string::npos) << diagnostics();
  }
  const auto kv = parseKeyValues(file("plant.out"));
  EXPECT_GE(number(kv, "cycles"), 4000);
  EXPECT_LT(number(kv, "final_attitude_norm"), 0.1);
}

// GIVEN a real-time flight WHEN the controller is killed THEN the plant enters the failsafe, and
// WHEN a new controller starts THEN the plant leaves it and flies on.
TEST_F(SystemTest, PlantEntersFailsafeWhenControllerDiesAndLeavesWhenOneReturns) {
  setUpRun(66, "plant { mode: PLANT_REALTIME duration_s: 8 failsafe_after_periods: 20 }\n");
  ChildProcess controller, plant;
  startController(&controller);
  startPlant(&plant);
  ASSERT_TRUE(waitForStates(1000, 30s)) << diagnostics();
  controller.signal(SIGKILL);
  ASSERT_TRUE(controller.waitFor(10s).has_value());
  ASSERT_TRUE(waitForFileContains(dir_ + "/plant.err", "failsafe entered", 10s)) << diagnostics();
  ChildProcess second;
  startController(&second, "controller2");
  ASSERT_TRUE(waitForFileContains(dir_ + "/plant.err", "failsafe left", 20s))
      << diagnostics() << file("controller2.err");
  ASSERT_EQ(plant.waitFor(60s), std::optional<int>(0)) << diagnostics();
  second.signal(SIGINT);
  ASSERT_EQ(second.waitFor(20s), std::optional<int>(0));
  const auto kv = parseKeyValues(file("plant.out"));
  // While the new controller is being discovered its first controls can be interrupted again
  // (seen once: a 0.3 s gap right after the first answer), so the plant may enter the failsafe
  // more than once; it must leave it every time and fly the end of the run under control.
  // A host stall longer than the failsafe threshold (see RealtimeAt1kHzFor10sFliesUnderControl)
  // can trip it once more near the end, so the last entry may still be open.
  EXPECT_GE(number(kv, "failsafe_entries"), 1);
  EXPECT_GE(number(kv, "failsafe_exits"), 1) << file("plant.err");
  EXPECT_LE(number(kv, "failsafe_entries") - number(kv, "failsafe_exits"), 1) << file("plant.err");
  EXPECT_GT(number(kv, "failsafe_cycles"), 0);
  // Failsafe rows in the trajectory hold hover thrust with no controller.
  bool saw_failsafe = false;
  const auto rows = readTrajectoryCsv(dir_ + "/trajectory.csv");
  for (const auto& r : rows) {
    if (r.failsafe == 1) {
      saw_failsafe = true;
      EXPECT_EQ(r.controller, "none");
    }
  }
  EXPECT_TRUE(saw_failsafe);
  // The last 0.5 s flew under the new controller: every row not in the failsafe by the classic
  // law, and at most 100 of 500 rows (0.1 s of host stalls) in the failsafe.
  ASSERT_GT(rows.size(), 500u);
  std::size_t failsafe_rows = 0;
  for (std::size_t k = rows.size() - 500; k < rows.size(); ++k) {
    if (rows[k].failsafe == 1) {
      ++failsafe_rows;
      continue;
    }
    ASSERT_EQ(rows[k].controller, "classic") << "at seq " << rows[k].seq;
  }
  EXPECT_LE(failsafe_rows, 100u) << "still in the failsafe at the end";
}

// Two "hosts" on this machine: network namespaces joined by a veth pair, each with its own
// loopback and no shared memory transport between them (the profile is UDPv4 only).
class TwoHosts {
 public:
  TwoHosts() {
    const std::string id = std::to_string(::getpid() % 100000);
    a_ = "quad_a" + id;
    b_ = "quad_b" + id;
    const std::string va = "vqa" + id, vb = "vqb" + id;
    const std::vector<std::vector<std::string>> setup = {
        {"ip", "netns", "add", a_},
        {"ip", "netns", "add", b_},
        {"ip", "link", "add", va, "type", "veth", "peer", "name", vb},
        {"ip", "link", "set", va, "netns", a_},
        {"ip", "link", "set", vb, "netns", b_},
        {"ip", "-n", a_, "addr", "add", "10.97.0.1/24", "dev", va},
        {"ip", "-n", b_, "addr", "add", "10.97.0.2/24", "dev", vb},
        {"ip", "-n", a_, "link", "set", va, "up"},
        {"ip", "-n", b_, "link", "set", vb, "up"},
        {"ip", "-n", a_, "link", "set", "lo", "up"},
        {"ip", "-n", b_, "link", "set", "lo", "up"},
        // Discovery is multicast: route it through the veth.
        {"ip", "-n", a_, "route", "add", "224.0.0.0/4", "dev", va},
        {"ip", "-n", b_, "route", "add", "224.0.0.0/4", "dev", vb},
    };
    for (const auto& argv : setup) {
      const auto r = runToCompletion(argv, {}, 10s);
      if (r.exit_code != 0) {
        error_ = argv[0];
        for (std::size_t k = 1; k < argv.size(); ++k) error_ += " " + argv[k];
        error_ += ": exit " + std::to_string(r.exit_code) + ": " + r.err;
        return;
      }
    }
  }
  ~TwoHosts() {
    // Deleting a namespace also removes its end of the veth pair (and so the pair).
    runToCompletion({"ip", "netns", "del", a_}, {}, 10s);
    runToCompletion({"ip", "netns", "del", b_}, {}, 10s);
  }
  /// Empty when both hosts are up, else the failed command and its stderr.
  const std::string& error() const { return error_; }
  std::vector<std::string> onA() const { return {"ip", "netns", "exec", a_}; }
  std::vector<std::string> onB() const { return {"ip", "netns", "exec", b_}; }

 private:
  std::string a_, b_;
  std::string error_;
};

// GIVEN the plant on one "host" and the controller on another (network namespaces over a veth
// pair: no shared loopback, no shared memory) WHEN the paper's scenario is flown in lockstep THEN
// it equals the offline run to 1e-9, as on one host.
TEST_F(SystemTest, LockstepAcrossTwoHostsOverVethMatchesOffline) {
  if (::geteuid() != 0) GTEST_SKIP() << "ip netns needs root";
  TwoHosts hosts;
  ASSERT_EQ(hosts.error(), "") << "could not set up the network namespaces (ip netns, veth)";
  setUpRun(68, lockstepConfig("CONTROLLER_MODIFIED", 5.0, false));
  ChildProcess controller, plant;
  startController(&controller, "controller", hosts.onB());
  startPlant(&plant, {}, hosts.onA());
  expectLockstepMatchesOffline(this, &plant, &controller, quad::control::ControllerKind::kModified,
                               dir_);
  const auto kv = parseKeyValues(file("plant.out"));
  EXPECT_EQ(number(kv, "controls_missing"), 0) << diagnostics();
}

// GIVEN the plant on one "host" and the controller on another (as above) and 1 ms injected on
// each direction, each in its receiving process (the controller delays the states it receives,
// the plant the controls) WHEN a real-time flight at 1 kHz takes controls up to 20 periods late
// THEN both stages report what they injected, the plant's loop latency holds both delays (2 ms
// plus the loop's own latency), its controls are applied late rather than discarded, and the
// vehicle converges: the injection works unchanged across hosts.
TEST_F(SystemTest, InjectionAcrossTwoHostsDelaysEachDirectionInItsReceiver) {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "real-time latency bounds at 1 kHz are for the optimised build";
#endif
  if (::geteuid() != 0) GTEST_SKIP() << "ip netns needs root";
  TwoHosts hosts;
  ASSERT_EQ(hosts.error(), "") << "could not set up the network namespaces (ip netns, veth)";
  setUpRun(173,
           "plant { mode: PLANT_REALTIME duration_s: 3 max_control_age_periods: 20 "
           "failsafe_after_periods: 50 }\n"
           "injection { state_to_controller { delay_ms: 1 } control_to_plant { delay_ms: 1 } }\n");
  ChildProcess controller, plant;
  startController(&controller, "controller", hosts.onB());
  startPlant(&plant, {}, hosts.onA());
  ASSERT_EQ(plant.waitFor(90s), std::optional<int>(0)) << diagnostics();
  controller.signal(SIGINT);
  ASSERT_EQ(controller.waitFor(30s), std::optional<int>(0)) << diagnostics();
  const auto pkv = parseKeyValues(file("plant.out"));
  const auto ckv = parseKeyValues(file("controller.out"));
  EXPECT_EQ(pkv.count("injected_direction") ? pkv.at("injected_direction") : "", "control_to_plant");
  EXPECT_EQ(ckv.count("injected_direction") ? ckv.at("injected_direction") : "",
            "state_to_controller");
  // Measured delay of each stage: the configured 1 ms plus its release thread's wake-up
  // lateness (bounded loosely: a loaded 2-core machine).
  for (const auto* kv : {&pkv, &ckv}) {
    EXPECT_GE(number(*kv, "injected_delay_p50_ms"), 1.0) << diagnostics();
    EXPECT_LE(number(*kv, "injected_delay_p50_ms"), 3.0) << diagnostics();
    EXPECT_GE(number(*kv, "injected_samples"), 2500) << diagnostics();
  }
  EXPECT_GE(number(pkv, "loop_latency_p50_us"), 2000.0) << diagnostics();
  EXPECT_LE(number(pkv, "loop_latency_p50_us"), 6000.0) << diagnostics();
  EXPECT_GE(number(pkv, "controls_applied_late"), 1500) << diagnostics();
  EXPECT_LE(number(pkv, "failsafe_entries"), 2) << diagnostics();
  // Q = I, R = I from eq. (82): ||x_I|| falls from 2.9 to about 0.2 in 3 s.
  EXPECT_LT(number(pkv, "final_attitude_norm"), 0.5) << diagnostics();
}

// GIVEN a monitor logging a real-time flight WHEN it is killed with SIGKILL THEN its run log is
// still readable, into the summary and into CSV.
TEST_F(SystemTest, MonitorRunLogReadableAfterSigkill) {
  // Every sample logged (every_nth_cycle 1): the log must hold all but the last flush period.
  // The loop's threads also ask for SCHED_FIFO here (granted or refused, said so).
  setUpRun(67,
           "plant { mode: PLANT_REALTIME duration_s: 4 loop_thread_priority: 1 }\n"
           "controller { control_thread_priority: 1 }\n"
           "monitor { flush_period_ms: 100 every_nth_cycle: 1 }\n");
  ChildProcess monitor, controller, plant;
  startMonitorAndController(&monitor, &controller);
  if (HasFatalFailure()) return;
  startPlant(&plant);
  // The monitor logs states from its match with the plant's state writer on, which can come a
  // second or more after the plant's first state (a DDS-Security handshake resent after 500 ms;
  // slower under the sanitizers): wait for its first window that has states.
  ASSERT_TRUE(waitForFileContains(dir_ + "/monitor.err", "state_ow_mon*", 30s)) << diagnostics();
  ASSERT_TRUE(waitForStates(2000, 30s)) << diagnostics();
  monitor.signal(SIGKILL);
  ASSERT_TRUE(monitor.waitFor(10s).has_value());
  ASSERT_EQ(plant.waitFor(60s), std::optional<int>(0)) << diagnostics();
  controller.signal(SIGINT);
  ASSERT_EQ(controller.waitFor(20s), std::optional<int>(0));

  const auto summary = runToCompletion({QUAD_RUNLOG_BIN, "summary", dir_ + "/run.qlog"}, {}, 60s);
  ASSERT_EQ(summary.exit_code, 0) << summary.err;
  const auto kv = parseKeyValues(summary.out);
  EXPECT_GT(number(kv, "loop_latency_p50_us_classic"), 0.0) << summary.out;
  const auto csv =
      runToCompletion({QUAD_RUNLOG_BIN, "csv", dir_ + "/run.qlog", dir_ + "/csv"}, {}, 60s);
  ASSERT_EQ(csv.exit_code, 0) << csv.err;
  // Killed after >= 2000 answered states: the log holds the states from its first one up to
  // about the last flush period (100 ms, 100 states) before the kill, and nearly every state in
  // between (best effort: a few may be lost on the way, each counted by the monitor).
  std::ifstream states(dir_ + "/csv/states.csv");
  std::string line;
  std::getline(states, line);  // the header
  long rows = 0, first_seq = -1, last_seq = -1;
  while (std::getline(states, line)) {
    const auto a = line.find(',');
    const auto b = line.find(',', a + 1);
    const long seq = std::stol(line.substr(b + 1, line.find(',', b + 1) - b - 1));  // 3rd column
    first_seq = first_seq < 0 ? seq : std::min(first_seq, seq);
    last_seq = std::max(last_seq, seq);
    ++rows;
  }
  ASSERT_GT(rows, 0);
  EXPECT_GE(last_seq, 2000 - 300) << "states logged up to seq " << last_seq;
  EXPECT_GE(rows, 0.9 * static_cast<double>(last_seq - first_seq + 1))
      << rows << " states logged of seqs " << first_seq << ".." << last_seq;
  // Each thread of the loop's path says how it runs: the plant's loop thread and the thread
  // that hands it the controls, the controller's control path.
  const auto fifo = [](const std::string& thread) {
    return std::regex("(" + thread + " runs SCHED_FIFO at priority 1|cannot run the " + thread +
                      " SCHED_FIFO)");
  };
  EXPECT_TRUE(std::regex_search(file("plant.err"), fifo("loop thread"))) << file("plant.err");
  EXPECT_TRUE(std::regex_search(file("plant.err"), fifo("control receive thread")))
      << file("plant.err");
  EXPECT_TRUE(std::regex_search(file("controller.err"), fifo("control path thread")))
      << file("controller.err");
}

}  // namespace
