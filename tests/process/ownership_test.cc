// Exactly one controller in command (exclusive ownership of quad/control_command) and a hot
// standby that takes over, over real processes and real Fast DDS (docs/architecture.md,
// Exclusive ownership). Domains 213-218; every wait is bounded.
//
// Real time at 1 kHz, so the tests are for the optimised build: under the sanitizers the
// services run several times slower and the bounds would measure the instrumentation.
//
// On the loaded 2-core VM a process can be kept off the CPU for tens of milliseconds
// (docs/benchmarks.md): both controllers silent that long would enter the failsafe, and a
// primary silent for more than the deadline hands the vehicle to the standby until its next
// command (the mechanism working, and counted as two takeovers). So every test here sets
// plant.failsafe_after_periods to 50, as late_control_test does, and the two tests with two
// live controllers set loop.deadline_periods to 10. The SIGKILL tests keep the default deadline
// (5 periods) and check the takeover against the default failsafe threshold (20 periods) as the
// plant measures it: the cycles without a control across the takeover.

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "common/config/system_config.h"
#include "common/control/sdre.h"
#include "common/model/quadrotor.h"
#include "common/sim/closed_loop.h"
#include "process_util.h"
#include "summary_util.h"

namespace {

using quad::testing::ChildProcess;
using quad::testing::KeyValues;
using quad::testing::number;
using quad::testing::parseKeyValues;
using quad::testing::readFile;
using quad::testing::waitForFileContains;
using namespace std::chrono_literals;

using Row = quad::testing::TrajectoryCsvRow;

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define QUAD_SKIP_UNDER_SANITIZERS() \
  GTEST_SKIP() << "real-time bounds at 1 kHz are for the optimised build"
#else
#define QUAD_SKIP_UNDER_SANITIZERS() (void)0
#endif

// Two controllers alive at once.
constexpr const char* kTwoControllerConfig = R"(
loop { deadline_periods: 10 }
plant { duration_s: 2 failsafe_after_periods: 50 }
)";
// A primary and a standby joining it: unbounded flight (stopped by the test once the standby
// has been hot for 1.5 s).
constexpr const char* kStrongestConfig = R"(
loop { deadline_periods: 10 }
plant { duration_s: 0 failsafe_after_periods: 50 }
)";
// Default deadline; unbounded flight (stopped by the test 1.5 s after the takeover).
constexpr const char* kTakeoverConfig = R"(
plant { duration_s: 0 failsafe_after_periods: 50 }
)";
// The default failsafe threshold, which a takeover must beat.
constexpr double kDefaultFailsafePeriods = 20;

class OwnershipTest : public ::testing::Test {
 protected:
  void setUp(const std::string& config_text) {
    dir_ = quad::testing::makeTempDir("quad_ownership_");
    config_ = dir_ + "/system.pb.txt";
    std::ofstream(config_) << config_text;
  }
  void TearDown() override {
    if (dir_.empty()) return;
    if (HasFailure()) {
      std::printf("outputs kept in %s\n", dir_.c_str());
      return;
    }
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  void start(ChildProcess* p, const char* bin, int domain, const std::string& tag,
             const std::vector<std::string>& extra) {
    std::vector<std::string> argv = {bin,          "--config",        config_,
                                     "--domain",   std::to_string(domain), "--profiles",
                                     QUAD_PROFILES_FILE};
    argv.insert(argv.end(), extra.begin(), extra.end());
    p->start(argv, {}, dir_ + "/" + tag + ".out", dir_ + "/" + tag + ".err");
  }
  void startController(ChildProcess* p, int domain, const std::string& name,
                       const std::string& law, int strength) {
    start(p, QUAD_CONTROLLER_BIN, domain, name,
          {"--name", name, "--controller", law, "--ownership-strength", std::to_string(strength)});
  }
  void startPlant(ChildProcess* p, int domain, const std::string& tag = "plant") {
    start(p, QUAD_PLANT_BIN, domain, tag, {"--trajectory", dir_ + "/" + tag + ".csv"});
  }
  void startMonitor(ChildProcess* p, int domain) {
    start(p, QUAD_MONITOR_BIN, domain, "monitor", {"--log", dir_ + "/run.qlog"});
  }
  /// Waits up to 30 s until `tag`.err contains `needle`, which `tag` logs once its DDS-Security
  /// handshake with `peer` has completed and their endpoints matched. @return a failure naming
  /// the pair when it has not.
  ::testing::AssertionResult waitForMatch(const std::string& tag, const std::string& peer,
                                          const std::string& needle) {
    if (waitForFileContains(dir_ + "/" + tag + ".err", needle, 30s)) {
      return ::testing::AssertionSuccess();
    }
    return ::testing::AssertionFailure()
           << tag << " has not logged '" << needle << "' within 30 s: " << tag << " and " << peer
           << " did not match (their DDS-Security handshake did not complete)" << diagnostics();
  }
  /// Stops a service with SIGINT and returns its summary.
  KeyValues stop(ChildProcess* p, const std::string& tag) {
    p->signal(SIGINT);
    EXPECT_EQ(p->waitFor(30s), std::optional<int>(0)) << tag << diagnostics();
    return parseKeyValues(file(tag + ".out"));
  }
  quad::testing::RunResult quadctl(int domain, const std::vector<std::string>& args) {
    std::vector<std::string> argv = {QUAD_QUADCTL_BIN,   "--domain",  std::to_string(domain),
                                     "--profiles",       QUAD_PROFILES_FILE, "--timeout", "5"};
    argv.insert(argv.end(), args.begin(), args.end());
    return quad::testing::runToCompletion(argv, {}, 20s);
  }
  std::string file(const std::string& name) const { return readFile(dir_ + "/" + name); }
  std::string diagnostics() const {
    std::string out;
    for (const auto& entry : std::filesystem::directory_iterator(dir_)) {
      const std::string name = entry.path().filename().string();
      if (name.size() > 4 && name.substr(name.size() - 4) == ".err") {
        out += "\n--- " + name + "\n" + file(name);
      }
    }
    return out;
  }

  std::string dir_;
  std::string config_;
};

/// Changes of the law column between consecutive rows that carry a law.
int lawChanges(const std::vector<Row>& rows) {
  int changes = 0;
  std::string last;
  for (const Row& r : rows) {
    if (r.controller == "none") continue;
    if (!last.empty() && r.controller != last) ++changes;
    last = r.controller;
  }
  return changes;
}

/// Rows whose law is `law`.
long rowsOf(const std::vector<Row>& rows, const std::string& law) {
  return std::count_if(rows.begin(), rows.end(), [&](const Row& r) { return r.controller == law; });
}

/// Largest |roll|, |pitch|, |yaw| difference [rad] of a flight's rows from states x[k] of the
/// same law's offline run (x[k] is the state after k periods, as row k; rows out of sequence
/// end the comparison).
double maxAttitudeDeviation(const std::vector<Row>& rows,
                            const std::vector<quad::model::State>& x) {
  double max_dev = 0.0;
  const std::size_t n = std::min(rows.size(), x.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (rows[i].seq != static_cast<long>(i)) break;
    for (int k : {6, 8, 10}) max_dev = std::max(max_dev, std::abs(rows[i].x[k] - x[i](k)));
  }
  return max_dev;
}

/// An upper bound of the longest time [ms] the plant went without a control of the controller
/// in command, from its summary: the largest gap between states plus the largest loop latency.
double ownerSilentMaxMs(const KeyValues& plant) {
  return number(plant, "state_gap_max_ms") + number(plant, "loop_latency_max_us") / 1000.0;
}

/// The controller named in the last "controller 'NAME' (strength S) in command" line of a
/// monitor's log (its first in-command line or a takeover); "" without one.
std::string lastInCommand(const std::string& log) {
  const auto end = log.rfind(") in command");
  if (end == std::string::npos) return "";
  const std::string head = "controller '";
  const auto start = log.rfind(head, end);
  if (start == std::string::npos) return "";
  const auto name = start + head.size();
  const auto name_end = log.find('\'', name);
  if (name_end == std::string::npos || name_end > end) return "";
  return log.substr(name, name_end - name);
}

/// The number after the first `key` in `log` at or after byte `from`; -1 without one.
long numberAfter(const std::string& log, const std::string& key, std::size_t from = 0) {
  const auto at = log.find(key, from);
  if (at == std::string::npos) return -1;
  return std::strtol(log.c_str() + at + key.size(), nullptr, 10);
}

/// The seq N of the last "applied: LAW (...) from seq N" line of a controller's log; -1 without.
long lastAppliedFromSeq(const std::string& log, const std::string& law) {
  const auto at = log.rfind("applied: " + law + " (");
  return at == std::string::npos ? -1 : numberAfter(log, " from seq ", at);
}

/// The state seq of a controller's "first state seq N answered by" log line; -1 without one.
long firstAnsweredSeq(const std::string& log) { return numberAfter(log, "first state seq "); }

/// Longest run of consecutive rows without an on-time control (answered_seq != seq) among the
/// rows with seq in [from_seq, to_seq].
long longestRunWithoutControl(const std::vector<Row>& rows, long from_seq, long to_seq) {
  long longest = 0, run = 0;
  for (const Row& r : rows) {
    if (r.seq < from_seq || r.seq > to_seq) continue;
    run = r.answered_seq == r.seq ? 0 : run + 1;
    longest = std::max(longest, run);
  }
  return longest;
}

// GIVEN a primary (strength 100, classic) flying a vehicle WHEN a standby (strength 50,
// modified) joins THEN the primary's law flies on: the standby's commands are applied only
// while the primary has missed its deadline (never on an idle machine), the plant names the
// primary in command at the end, and the standby answers every state all the same (its law
// stays warm). Without exclusive ownership about half the cycles fly the standby's law. (Both
// started at once, whichever the plant matches first flies until the other's commands arrive:
// docs/architecture.md, Exclusive ownership; the SIGKILL tests start that way.)
TEST_F(OwnershipTest, OnlyTheStrongestControllerFlies) {
  QUAD_SKIP_UNDER_SANITIZERS();
  setUp(kStrongestConfig);
  ChildProcess primary, standby, plant;
  startController(&primary, 213, "primary", "classic", 100);
  startPlant(&plant, 213);
  ASSERT_TRUE(waitForFileContains(dir_ + "/plant.err", "controller 'primary' in command", 30s))
      << diagnostics();
  const auto flying_since = std::chrono::steady_clock::now();
  startController(&standby, 213, "standby", "modified", 50);
  // The standby joins after its DDS-Security handshake with the plant: 0.1 s, about 1.1 s when
  // the plant's first handshake message arrived before its announcement and is resent, and
  // more on a loaded machine. The flight goes on 1.5 s after the standby's first answer, and
  // 2.5 s at least.
  ASSERT_TRUE(waitForMatch("standby", "plant", "answered by the modified law"));
  std::this_thread::sleep_until(
      std::max(std::chrono::steady_clock::now() + 1500ms, flying_since + 2500ms));
  const KeyValues p = stop(&plant, "plant");
  const KeyValues s = stop(&standby, "standby");
  const KeyValues c = stop(&primary, "primary");
  const auto rows = quad::testing::readTrajectoryCsv(dir_ + "/plant.csv");
  // (Fewer rows than milliseconds flown on a loaded machine: after an overrun the plant holds
  // its rate from then on, it does not catch up.)
  ASSERT_GT(rows.size(), 1000u);
  const double n = static_cast<double>(rows.size());

  const long standby_rows = rowsOf(rows, "modified");
  std::printf("standby law in %ld of %zu cycles, %.0f takeovers\n", standby_rows, rows.size(),
              number(p, "takeovers"));
  EXPECT_LT(standby_rows, 0.02 * n) << "the standby's law flew";
  EXPECT_GT(rowsOf(rows, "classic"), 0.95 * n);
  EXPECT_EQ(p.at("controller_in_command"), "primary");
  EXPECT_EQ(number(p, "in_command_strength"), 100);
  // Each hand-over to the standby is followed by one back.
  EXPECT_LE(number(p, "takeovers"), 2 * standby_rows);
  if (standby_rows == 0) {
    EXPECT_EQ(number(p, "takeovers"), 0);
  }
  // While the primary is never silent for the deadline (10 ms), the exclusive reader delivers
  // none of the standby's commands: no duplicates beyond the primary's answers to the first
  // state, resent every 10 ms until the loop starts. (A host stall that silences the primary
  // for the deadline hands the reader to the standby, whose answers to states the primary had
  // answered are then duplicates: seen under load, loop latency max 10.4 ms.)
  const double primary_silent_max_ms = ownerSilentMaxMs(p);
  if (standby_rows == 0 && primary_silent_max_ms < 10.0) {
    EXPECT_LE(number(p, "controls_duplicate"), number(p, "states_resent"))
        << "primary silent at most " << primary_silent_max_ms << " ms";
  }
  // (A standby started again is a new writer; the plant never matched the first one.)
  EXPECT_EQ(number(p, "control_writers_seen"), 2);
  EXPECT_EQ(number(p, "ownership_conflicts"), 0);
  EXPECT_EQ(number(p, "failsafe_entries"), 0);
  // The standby is hot: it answered every state from the first it received on (less a few
  // states lost on a loaded machine: a best-effort topic).
  const long standby_first = firstAnsweredSeq(file("standby.err"));
  ASSERT_GE(standby_first, 0) << file("standby.err");
  EXPECT_GE(number(s, "controls_published"), 0.98 * (n - static_cast<double>(standby_first)) - 10);
  EXPECT_GT(number(c, "controls_published"), 0.99 * n - 10);
  EXPECT_EQ(s.at("instance_name"), "standby");
  EXPECT_EQ(number(s, "ownership_strength"), 50);
  EXPECT_EQ(number(s, "ownership_conflicts"), 0);
  EXPECT_EQ(number(c, "control_writers_seen"), 2);
}

// GIVEN two controllers of one vehicle with the same strength (classic and modified)
// WHEN the plant flies THEN the conflict is reported by the plant, both controllers and the
// monitor, naming both and the strength; exactly one controller's commands are applied in
// every cycle: the law never alternates (at most one change, at the start, when the controller
// of the lower writer GUID's first command arrives after the other's), and from then on the
// winner is the one Fast DDS's tie rule picks.
TEST_F(OwnershipTest, EqualStrengthsAreReportedAndResolvedDeterministically) {
  QUAD_SKIP_UNDER_SANITIZERS();
  setUp(kTwoControllerConfig);
  ChildProcess a, b, monitor, plant;
  startController(&a, 214, "ctl-a", "classic", 100);
  startController(&b, 214, "ctl-b", "modified", 100);
  startMonitor(&monitor, 214);
  ASSERT_TRUE(waitForFileContains(dir_ + "/ctl-a.err", "ownership conflict", 20s))
      << diagnostics();
  ASSERT_TRUE(waitForFileContains(dir_ + "/ctl-b.err", "ownership conflict", 20s))
      << diagnostics();
  // The monitor has discovered both writers too (each pair of participants authenticates on
  // its own; one can take a second or more) before the 2 s flight.
  ASSERT_TRUE(waitForMatch("monitor", "both controllers", "ownership conflict"));
  startPlant(&plant, 214);
  ASSERT_EQ(plant.waitFor(60s), std::optional<int>(0)) << diagnostics();
  const KeyValues p = parseKeyValues(file("plant.out"));
  std::this_thread::sleep_for(500ms);  // the last reports reach the monitor
  const KeyValues m = stop(&monitor, "monitor");
  const KeyValues kb = stop(&b, "ctl-b");
  const KeyValues ka = stop(&a, "ctl-a");
  const auto rows = quad::testing::readTrajectoryCsv(dir_ + "/plant.csv");
  ASSERT_EQ(rows.size(), 2001u);

  // Reported everywhere, naming both controllers and the strength.
  const std::string plant_err = file("plant.err");
  EXPECT_NE(plant_err.find("ownership conflict"), std::string::npos) << plant_err;
  EXPECT_NE(plant_err.find("'ctl-a'"), std::string::npos);
  EXPECT_NE(plant_err.find("'ctl-b'"), std::string::npos);
  EXPECT_NE(plant_err.find("strength 100"), std::string::npos);
  EXPECT_EQ(number(p, "ownership_conflicts"), 1);
  EXPECT_EQ(number(ka, "ownership_conflicts"), 1);
  EXPECT_EQ(number(kb, "ownership_conflicts"), 1);
  EXPECT_EQ(number(m, "ownership_conflicts"), 1) << file("monitor.out");
  EXPECT_EQ(number(m, "ownership_conflicts_plant"), 1) << file("monitor.out");

  // One controller per cycle, no interleaving: the law changes only at a hand-over of the
  // exclusive reader, and (unless a host stall silenced the owner for the deadline, when the
  // other takes over and the lower GUID takes back) at most once.
  const int changes = lawChanges(rows);
  EXPECT_EQ(static_cast<double>(changes), number(p, "takeovers"));
  const double silent_max_ms = ownerSilentMaxMs(p);
  const bool stalled = silent_max_ms >= 10.0;
  if (stalled) {
    std::printf("a host stall silenced the owner for up to %.1f ms (deadline 10 ms): %d changes\n",
                silent_max_ms, changes);
  } else {
    EXPECT_LE(changes, 1);
  }
  // A change is the lower-GUID writer's first applied command after the other's: with
  // DDS-Security the plant's match with the second controller can complete a second or more
  // after the first (its handshake), so it may come late; never more than one.
  const auto since = static_cast<long>(number(p, "in_command_since_seq"));
  EXPECT_LT(since, static_cast<long>(rows.size()));
  EXPECT_EQ(number(p, "failsafe_entries"), 0);
  const std::string winner = p.at("controller_in_command");
  ASSERT_TRUE(winner == "ctl-a" || winner == "ctl-b") << winner;
  // Every cycle from `since` on flies the winner's law, every one before it the other's.
  const std::string winner_law = winner == "ctl-a" ? "classic" : "modified";
  const std::string loser_law = winner == "ctl-a" ? "modified" : "classic";
  long wrong = 0;
  for (const Row& r : rows) {
    if (r.controller == "none") continue;
    if (r.controller != (r.seq < since ? loser_law : winner_law)) ++wrong;
  }
  if (!stalled) {
    EXPECT_EQ(wrong, 0) << "the two controllers' commands interleaved";
  }
  // The tie rule: the lower writer GUID wins. Without DDS-Security the GUID prefix after the
  // host id is the process id, low byte first (Fast DDS 2.9, GuidUtils), so the PIDs predict it
  // unless their low 16 bits are equal (then a random part decides). With DDS-Security the
  // prefix is derived from the identity's subject and a hash of that prefix (PKIDH
  // adjust_participant_key): fixed for the pair's lifetime, but not predictable from the PIDs.
  const char* insecure = std::getenv("QUAD_DDS_INSECURE");
  const char* keystore = std::getenv("QUAD_DDS_KEYSTORE");
  const bool secure = !(insecure != nullptr && std::string(insecure) == "1") &&
                      keystore != nullptr && *keystore != '\0';
  const auto pid_a = static_cast<unsigned>(a.pid()), pid_b = static_cast<unsigned>(b.pid());
  const unsigned key_a = ((pid_a & 0xffu) << 8) | ((pid_a >> 8) & 0xffu);
  const unsigned key_b = ((pid_b & 0xffu) << 8) | ((pid_b >> 8) & 0xffu);
  if (!secure && key_a != key_b) {
    EXPECT_EQ(winner, key_a < key_b ? "ctl-a" : "ctl-b")
        << "pids " << pid_a << " and " << pid_b;
  }
}

// GIVEN a primary and a hot standby flying the same law at 1 kHz WHEN the primary is SIGKILLed
// mid-flight THEN the standby takes over before the failsafe threshold (no failsafe entry), the
// plant and the monitor name it in command and log the takeover, and the attitude stays close to
// an uninterrupted flight of the same law (the offline run of the classic law from the same
// state: what the flight would be without a single missed cycle).
TEST_F(OwnershipTest, PrimarySigkillWithStandbyNeverReachesTheFailsafe) {
  QUAD_SKIP_UNDER_SANITIZERS();
  setUp(kTakeoverConfig);
  ChildProcess primary, standby, monitor, plant;
  // The watchers first, the plant last: fewer handshakes at once (each pair of participants
  // authenticates), and the flight, unbounded, waits for whichever is slow.
  startMonitor(&monitor, 215);
  startController(&primary, 215, "primary", "classic", 100);
  startController(&standby, 215, "standby", "classic", 50);
  startPlant(&plant, 215);
  // The primary in command, as the plant's reports have told the monitor (the monitor logs each
  // change of the controller in command; its line is its first or a takeover to the primary,
  // when the standby's first answer came first), and the standby hot: answering states (so
  // matched with the plant; a standby the plant has not yet matched cannot take over).
  ASSERT_TRUE(
      waitForMatch("monitor", "plant", "controller 'primary' (strength 100) in command"));
  ASSERT_TRUE(waitForMatch("standby", "plant", "answered by the classic law"));
  std::this_thread::sleep_for(500ms);
  primary.killAndWait();
  // The monitor logs each change of the controller in command; its last such line names the
  // standby once the takeover has reached it (a host stall may have handed the vehicle to the
  // standby and back before the kill).
  ASSERT_TRUE(quad::testing::eventually(
      [&] { return lastInCommand(file("monitor.err")) == "standby"; }, 20s))
      << diagnostics();
  std::this_thread::sleep_for(1500ms);
  const KeyValues p = stop(&plant, "plant");
  std::this_thread::sleep_for(500ms);
  const KeyValues m = stop(&monitor, "monitor");
  stop(&standby, "standby");
  const auto rows = quad::testing::readTrajectoryCsv(dir_ + "/plant.csv");
  // (Fewer rows than milliseconds flown on a loaded machine: after an overrun the plant holds
  // its rate from then on, it does not catch up.)
  ASSERT_GT(rows.size(), 1000u);

  EXPECT_EQ(number(p, "failsafe_entries"), 0) << file("plant.err");
  EXPECT_GE(number(p, "takeovers"), 1);
  EXPECT_EQ(p.at("controller_in_command"), "standby");
  EXPECT_EQ(number(p, "in_command_strength"), 50);
  // The plant's figure is the largest over every takeover, including hand-overs after host
  // stalls; the kill's takeover is the last one, measured from the trajectory below.
  const double gap = number(p, "takeover_max_cycles_without_control");
  const long since = static_cast<long>(number(p, "in_command_since_seq"));
  EXPECT_GT(static_cast<long>(rows.size()) - since, 500) << "flown by the standby after the kill";
  // The takeover's own gap: the rows up to the state the standby took command at. A host stall
  // later in the standby's flight (28 cycles seen under ctest -j2) is not the takeover's.
  const long longest = longestRunWithoutControl(rows, since - 50, since);
  const auto cfg = quad::config::loadSystemConfig(config_);
  const quad::model::Quadrotor model(cfg.params, cfg.actuator);
  quad::control::ClassicSdre law(cfg.params, cfg.controller.weights, cfg.controller.altitude);
  const auto offline = quad::sim::simulate(model, law, cfg.plant.x0, cfg.loop.dt_s,
                                           static_cast<long>(rows.size()) - 1);
  const double deviation = maxAttitudeDeviation(rows, offline.x);
  std::printf(
      "takeover at state %ld: %.0f cycles without a control (plant, max over takeovers), longest run without an "
      "on-time control around it %ld cycles, max attitude deviation from the uninterrupted "
      "flight %.3g rad\n",
      since, gap, longest, deviation);
  EXPECT_LT(longest, kDefaultFailsafePeriods) << "the takeover took as long as the failsafe";
  // Both start at eq. (82) and fly the same law; the flight differs by the cycles the
  // controllers missed. 0.05 rad (~3 deg) is far above a few held cycles' effect and far below
  // what a failsafe hover from mid-flight would give.
  EXPECT_LT(deviation, 0.05);
  EXPECT_EQ(m.at("controller_in_command"), "standby") << file("monitor.out");
  EXPECT_GE(number(m, "takeovers"), 1) << file("monitor.out");
  const std::string monitor_out = file("monitor.out");
  EXPECT_NE(monitor_out.find("takeover: vehicle 1 'primary' -> 'standby'"), std::string::npos)
      << monitor_out;
}

// GIVEN a primary and a standby flying classic WHEN the operator swaps to modified and then the
// primary is SIGKILLed THEN the standby, which followed the swap, flies modified: the takeover
// keeps the operator's law.
TEST_F(OwnershipTest, StandbyFollowsSwapsSoATakeoverKeepsTheLaw) {
  QUAD_SKIP_UNDER_SANITIZERS();
  // Deadline 10 periods: a hand-over under host load between the two controllers' switches
  // (they apply the request at their own next state) would fly one cycle of each law.
  // Unbounded flight (quadctl takes a second or more per command), stopped 1.5 s after the kill.
  setUp("loop { deadline_periods: 10 }\nplant { duration_s: 0 failsafe_after_periods: 50 }\n");
  ChildProcess primary, standby, plant;
  startController(&primary, 217, "primary", "classic", 100);
  startPlant(&plant, 217);
  ASSERT_TRUE(waitForFileContains(dir_ + "/plant.err", "controller 'primary' in command", 30s))
      << diagnostics();
  startController(&standby, 217, "standby", "classic", 50);
  ASSERT_TRUE(waitForMatch("standby", "plant", "answered by the classic law"));
  // quadctl status: every controller, and the one in command (asked again while quadctl's own
  // discovery has not yet found both).
  quad::testing::RunResult status;
  KeyValues st;
  for (int attempt = 0; attempt < 10; ++attempt) {
    status = quadctl(217, {"status"});
    ASSERT_EQ(status.exit_code, 0) << status.out << status.err;
    st = parseKeyValues(status.out);
    // (controller_in_command is "unknown" while quadctl has not matched the plant's reports.)
    if (st.count("controllers") != 0 && st.at("controllers") == "2" &&
        st.count("controller_in_command") != 0 && st.at("controller_in_command") != "unknown") {
      break;
    }
  }
  EXPECT_EQ(number(st, "controllers"), 2) << status.out;
  // The primary, unless a host stall had just handed the vehicle to the standby when the plant
  // sent the report quadctl read.
  const std::string in_command = st.at("controller_in_command");
  ASSERT_TRUE(in_command == "primary" || in_command == "standby") << status.out;
  EXPECT_EQ(st.at("instance_name"), in_command) << status.out;  // its status comes first
  const bool primary_in_command = in_command == "primary";
  EXPECT_NE(status.out.find(std::string("name:primary,strength:100,law:classic,role:") +
                            (primary_in_command ? "in_command" : "standby")),
            std::string::npos)
      << status.out;
  EXPECT_NE(status.out.find(std::string("name:standby,strength:50,law:classic,role:") +
                            (primary_in_command ? "standby" : "in_command")),
            std::string::npos)
      << status.out;
  // The swap reaches both; quadctl reports the answer of the controller in command (the
  // primary, unless a host stall handed the vehicle to the standby when the plant's report was
  // sent) and says what the other answered.
  // A controller quadctl's own discovery has not found within its settle time misses the
  // request (docs/services.md, quadctl); the operator sees it and repeats (same law: applied
  // again as a no-op where it already runs).
  quad::testing::RunResult swap;
  int swaps_sent = 0;
  for (int attempt = 0; attempt < 3; ++attempt) {
    ++swaps_sent;
    swap = quadctl(217, {"swap", "modified"});
    ASSERT_EQ(swap.exit_code, 0) << swap.out << swap.err << diagnostics();
    if (swap.out.find("other_answer_") != std::string::npos &&
        swap.out.find("=none") == std::string::npos) {
      break;
    }
  }
  EXPECT_NE(swap.out.find("applied: modified"), std::string::npos) << swap.out;
  const bool by_primary = swap.out.find("answer_of=primary") != std::string::npos;
  const bool by_standby = swap.out.find("answer_of=standby") != std::string::npos;
  EXPECT_TRUE(by_primary || by_standby) << swap.out;
  EXPECT_NE(swap.out.find(by_primary ? "other_answer_standby=applied"
                                     : "other_answer_primary=applied"),
            std::string::npos)
      << swap.out;
  ASSERT_TRUE(waitForFileContains(dir_ + "/primary.err", "applied: modified", 10s))
      << diagnostics();
  ASSERT_TRUE(waitForFileContains(dir_ + "/standby.err", "applied: modified", 10s))
      << diagnostics();
  std::this_thread::sleep_for(300ms);
  primary.killAndWait();
  std::this_thread::sleep_for(1500ms);
  const KeyValues p = stop(&plant, "plant");
  const KeyValues s = stop(&standby, "standby");
  const auto rows = quad::testing::readTrajectoryCsv(dir_ + "/plant.csv");
  ASSERT_GT(rows.size(), 1500u);

  EXPECT_EQ(p.at("controller_in_command"), "standby");
  EXPECT_EQ(s.at("active_controller"), "modified");
  // Once, or once per repeat that reached it (a repeat is applied again, as a no-op).
  EXPECT_GE(number(s, "swaps_applied"), 1);
  EXPECT_LE(number(s, "swaps_applied"), swaps_sent);
  const long since = static_cast<long>(number(p, "in_command_since_seq"));
  // The takeover enters no failsafe: no failsafe cycle from 100 periods before the standby took
  // command (the failsafe threshold here is 50) to the end. Earlier in the flight a host stall
  // of both controllers for the 50 periods can enter it (seen once in CI: a 50 ms silence of the
  // plant's control receive thread and of the standby's state receive thread, with the plant's
  // loop on time); that entry must have been left.
  long failsafe_near_takeover = 0;
  for (const Row& r : rows) {
    if (r.seq >= since - 100 && r.failsafe != 0) ++failsafe_near_takeover;
  }
  EXPECT_EQ(failsafe_near_takeover, 0) << "from state " << since - 100 << "\n" << file("plant.err");
  EXPECT_EQ(number(p, "failsafe_entries"), number(p, "failsafe_exits")) << file("plant.err");
  long after = 0, classic_after = 0;
  for (const Row& r : rows) {
    if (r.seq < since) continue;
    ++after;
    if (r.controller == "classic") ++classic_after;
  }
  EXPECT_GT(after, 500);
  EXPECT_EQ(classic_after, 0) << "the standby flew the law from before the swap";
  // Classic, then modified (the swap), and no change back at the takeover: every control that
  // answers a state from the one at which both controllers run modified is modified (a cycle
  // without a control holds the previous input, and its law). Before it, a host stall can hand
  // the vehicle to a standby whose swap request was still to come, for a cycle.
  const long primary_from = lastAppliedFromSeq(file("primary.err"), "modified");
  const long standby_from = lastAppliedFromSeq(file("standby.err"), "modified");
  ASSERT_GE(primary_from, 0);
  ASSERT_GE(standby_from, 0);
  const long both_from = std::max(primary_from, standby_from);
  long classic_after_both = 0;
  for (const Row& r : rows) {
    if (r.answered_seq >= both_from && r.controller == "classic") ++classic_after_both;
  }
  EXPECT_EQ(classic_after_both, 0) << "from state " << both_from;
  EXPECT_EQ(rows.front().controller, "classic");
}

}  // namespace
