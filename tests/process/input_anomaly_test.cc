// The flying system (plant, controller, monitor as processes over real Fast DDS) against a
// careless or hostile participant played by this test process: states of the same vehicle from
// a foreign writer with seqs that jump forward and back (at 1 kHz, and flooded as fast as this
// process can write), and a flood of swap requests. Each test uses its own DDS domain id
// (140-149) and every wait is bounded; the bounds are in docs/testing.md.

#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/model/quadrotor.h"
#include "idl/controller_swap.h"
#include "idl/vehicle_state.h"
#include "process_util.h"
#include "summary_util.h"
#include "services/dds/dds_node.h"

namespace {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;
using quad::testing::ChildProcess;
using quad::testing::parseKeyValues;
using quad::testing::readFile;
using namespace std::chrono_literals;
using quad::testing::KeyValues;
using quad::testing::number;

class InputAnomalyTest : public ::testing::Test {
 protected:
  void setUpRun(int domain, const std::string& config_text) {
    domain_ = domain;
    dir_ = quad::testing::makeTempDir("quad_anomaly_");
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
  void start(ChildProcess* p, const char* bin, const std::string& tag,
             const std::vector<std::string>& extra = {}) {
    std::vector<std::string> argv = {bin,      "--config",   config_, "--domain",
                                     std::to_string(domain_), "--profiles", QUAD_PROFILES_FILE};
    for (const auto& a : extra) argv.push_back(a);
    quad::testing::EnvVars env;
    if (insecure_) env["QUAD_DDS_INSECURE"] = "1";
    p->start(argv, env, dir_ + "/" + tag + ".out", dir_ + "/" + tag + ".err");
  }
  void startAll() {
    start(&monitor_, QUAD_MONITOR_BIN, "monitor", {"--log", dir_ + "/run.qlog"});
    start(&controller_, QUAD_CONTROLLER_BIN, "controller");
    start(&plant_, QUAD_PLANT_BIN, "plant");
  }
  // Ends the flight: waits for the plant, then stops controller and monitor; all exit 0.
  /// What flood() measured: states written, their rate [1/s] and the three summaries.
  struct FloodRun {
    uint64_t written = 0;
    double rate = 0.0;
    KeyValues plant, ctl, mon;
  };
  /// The flights' configuration: 8 s in real time.
  static constexpr const char* kFlightConfig = "plant { mode: PLANT_REALTIME duration_s: 8 }\n";
  /// A flight of `config` on `domain` with a foreign writer publishing states of the vehicle
  /// (publishForeignStates, every `period`, 0: as fast as it can) for `duration`, 1 s after the
  /// loop started; prints what it wrote and the counters that matter.
  FloodRun flood(int domain, std::chrono::microseconds period, std::chrono::milliseconds duration,
                 const std::string& config = kFlightConfig);

  void finish() {
    ASSERT_EQ(plant_.waitFor(120s), std::optional<int>(0)) << diagnostics();
    std::this_thread::sleep_for(500ms);  // the last plant report reaches the monitor
    controller_.signal(SIGINT);
    monitor_.signal(SIGINT);
    ASSERT_EQ(controller_.waitFor(30s), std::optional<int>(0)) << diagnostics();
    ASSERT_EQ(monitor_.waitFor(30s), std::optional<int>(0)) << diagnostics();
  }
  std::string file(const std::string& name) const { return readFile(dir_ + "/" + name); }
  std::string diagnostics() const {
    return "\n--- plant.err\n" + file("plant.err") + "\n--- controller.err\n" +
           file("controller.err") + "\n--- monitor.err\n" + file("monitor.err");
  }
  /// A participant of this test process with the identity of `role`, on vehicle 1.
  std::unique_ptr<quad::services::DdsNode> node(quad::services::DdsRole role) const {
    return std::make_unique<quad::services::DdsNode>(
        quad::services::resolveDdsOptions(role, std::to_string(domain_), QUAD_PROFILES_FILE, "",
                                          insecure_),
        "foreign_participant", quad::services::VehicleScope::of(1));
  }
  /// Services and this process's participants without DDS-Security (set before setUpRun).
  bool insecure_ = false;

  int domain_ = 0;
  std::string dir_, config_;
  ChildProcess monitor_, controller_, plant_;
};

// The two 1 kHz state-anomaly tests measure a loop that keeps its period under a foreign writer
// at 1 kHz and a flood: under AddressSanitizer the services run several times slower and the
// bounds measure the instrumentation, not the loop (the everything-at-once test runs at 200 Hz
// and stays in the sanitizer build).
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define QUAD_SKIP_UNDER_SANITIZERS() \
  GTEST_SKIP() << "real-time bounds at 1 kHz are for the optimised build"
#else
#define QUAD_SKIP_UNDER_SANITIZERS() (void)0
#endif

// Waits until the plant's log says its loop runs (the first control arrived).
bool waitForLoop(const std::string& plant_err) {
  return quad::testing::waitForFileContains(plant_err, "first control received", 30s);
}

/// The failsafe episodes in a plant's log from state `from_seq` on: entries ("failsafe entered
/// at seq N") with N >= from_seq, and the failsafe periods of the episodes left there ("failsafe
/// left at seq N (... after P failsafe periods)"). Every entry and exit is logged.
struct FailsafeSince {
  long entries = 0;
  long cycles = 0;
};
FailsafeSince failsafeSince(const std::string& plant_err, uint64_t from_seq) {
  FailsafeSince f;
  std::istringstream in(plant_err);
  std::string line;
  const std::regex entered("failsafe entered at seq ([0-9]+)");
  const std::regex left("failsafe left at seq ([0-9]+) .* after ([0-9]+) failsafe periods");
  std::smatch m;
  while (std::getline(in, line)) {
    if (std::regex_search(line, m, entered) && std::stoull(m[1]) >= from_seq) ++f.entries;
    if (std::regex_search(line, m, left) && std::stoull(m[1]) >= from_seq) {
      f.cycles += std::stol(m[2]);
    }
  }
  return f;
}

// Publishes states of vehicle 1 from a foreign writer for `duration`: seqs alternately jump a
// million ahead and fall back to small values (a hostile or restarted writer). period 0: as fast
// as write() returns. Returns the number of states written.
uint64_t publishForeignStates(dds::DataWriter* writer, std::chrono::microseconds period,
                              std::chrono::milliseconds duration) {
  quad::msg::VehicleState s;
  s.vehicle_id(1);
  const quad::model::State x = quad::model::paperInitialState();
  for (int i = 0; i < 12; ++i) s.x()[static_cast<std::size_t>(i)] = x(i);
  const auto start = std::chrono::steady_clock::now();
  auto next = start;
  uint64_t written = 0;
  for (uint64_t i = 0; std::chrono::steady_clock::now() - start < duration; ++i) {
    s.seq(i % 2 == 0 ? 1'000'000 + 1'000'000 * (i % 7) + i : i % 50);
    if (writer->write(&s)) ++written;
    if (period.count() > 0) {
      next += period;
      std::this_thread::sleep_until(next);
    }
  }
  return written;
}

// Checks common to both state tests: the real loop kept flying and no counter reports the seq
// anomalies as billions of lost samples.
// `lost_fraction`: of the plant's states (controller) and the monitor's sampled records that
// may really be lost (best-effort samples dropped while the machine is saturated).
// `foreign_written`: states the foreign writer published; its own small seqs skip some values
// when its excess is dropped, which are gaps of that writer (at most 2 per state).
void expectLoopSurvivedAnomalies(const KeyValues& plant, const KeyValues& ctl,
                                 const KeyValues& mon, double lost_fraction,
                                 uint64_t foreign_written, const std::string& diag) {
  const double cycles = number(plant, "cycles");
  EXPECT_GE(cycles, 6000);
  EXPECT_LT(number(plant, "final_attitude_norm"), 0.1) << diag;
  // Sequence anomalies are counted as such, per writer, not as missed states.
  EXPECT_GE(number(ctl, "seq_jumps"), 1) << diag;
  EXPECT_GE(number(ctl, "seq_regressions"), 1) << diag;
  EXPECT_GE(number(ctl, "state_writers_seen"), 2) << diag;
  EXPECT_LE(number(ctl, "seq_gaps"),
            lost_fraction * cycles + 2.0 * static_cast<double>(foreign_written))
      << diag;
  EXPECT_GE(number(mon, "seq_jumps") + number(mon, "seq_regressions"), 1) << diag;
  // The monitor tells the writers apart (the run log's writer_guid): the plant's and the
  // foreign state writers and the controller's control writer at least.
  EXPECT_GE(number(mon, "writers_heard"), 3) << diag;
  EXPECT_LE(number(mon, "lost_samples"), lost_fraction * 2.0 * cycles / 10.0) << diag;
}

// GIVEN plant, controller and monitor flying at 1 kHz WHEN a foreign writer publishes states of
// the same vehicle at 1 kHz for 3 s, its seq jumping a million ahead and back to small values
// THEN the plant never enters the failsafe because of them (host stalls of this shared VM, up to
// ~30 ms, may still trip it: at most twice in the 8 s flight, and never for long),
// the controller counts jumps and regressions per writer, and no counter reports them as lost
// samples.
TEST_F(InputAnomalyTest, ForeignStatesWithSeqJumpsAt1kHzKeepTheLoopFlying) {
  QUAD_SKIP_UNDER_SANITIZERS();
  setUpRun(140, kFlightConfig);
  auto foreign = node(quad::services::DdsRole::kPlant);
  dds::DataWriter* writer =
      foreign->createWriter(quad::services::kVehicleStateTopic, quad::services::Deadline{0.001});
  startAll();
  ASSERT_TRUE(waitForLoop(dir_ + "/plant.err")) << diagnostics();
  std::this_thread::sleep_for(1s);
  const uint64_t written = publishForeignStates(writer, 1000us, 3000ms);
  std::printf("foreign states written at 1 kHz: %llu\n",
              static_cast<unsigned long long>(written));
  finish();
  foreign->shutdown();
  const auto plant = parseKeyValues(file("plant.out"));
  const auto ctl = parseKeyValues(file("controller.out"));
  const auto mon = parseKeyValues(file("monitor.out"));
  std::printf("plant failsafe_entries=%s failsafe_cycles=%s controls_missing=%s; controller "
              "seq_gaps=%s seq_jumps=%s seq_regressions=%s; monitor lost_samples=%s\n",
              plant.count("failsafe_entries") ? plant.at("failsafe_entries").c_str() : "?",
              plant.count("failsafe_cycles") ? plant.at("failsafe_cycles").c_str() : "?",
              plant.count("controls_missing") ? plant.at("controls_missing").c_str() : "?",
              ctl.count("seq_gaps") ? ctl.at("seq_gaps").c_str() : "?",
              ctl.count("seq_jumps") ? ctl.at("seq_jumps").c_str() : "?",
              ctl.count("seq_regressions") ? ctl.at("seq_regressions").c_str() : "?",
              mon.count("lost_samples") ? mon.at("lost_samples").c_str() : "?");
  EXPECT_GE(written, 2500u);
  EXPECT_LE(number(plant, "failsafe_entries"), 2) << diagnostics();
  EXPECT_LE(number(plant, "failsafe_cycles"), 0.02 * number(plant, "cycles")) << diagnostics();
  expectLoopSurvivedAnomalies(plant, ctl, mon, 0.1, 0, diagnostics());
}

InputAnomalyTest::FloodRun InputAnomalyTest::flood(int domain, std::chrono::microseconds period,
                                                  std::chrono::milliseconds duration,
                                                  const std::string& config) {
  FloodRun r;
  setUpRun(domain, config);
  auto foreign = node(quad::services::DdsRole::kPlant);
  dds::DataWriter* writer =
      foreign->createWriter(quad::services::kVehicleStateTopic, quad::services::Deadline{0.001});
  startAll();
  EXPECT_TRUE(waitForLoop(dir_ + "/plant.err")) << diagnostics();
  if (HasFailure()) return r;
  std::this_thread::sleep_for(1s);
  const auto t0 = std::chrono::steady_clock::now();
  r.written = publishForeignStates(writer, period, duration);
  r.rate = static_cast<double>(r.written) /
           std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  finish();
  foreign->shutdown();
  r.plant = parseKeyValues(file("plant.out"));
  r.ctl = parseKeyValues(file("controller.out"));
  r.mon = parseKeyValues(file("monitor.out"));
  auto key = [](const KeyValues& kv, const char* k) {
    return kv.count(k) ? kv.at(k).c_str() : "?";
  };
  std::printf("foreign states: %llu (%.0f per s); plant failsafe_entries=%s failsafe_cycles=%s "
              "controls_missing=%s; controller states_received=%s seq_gaps=%s "
              "states_flood_dropped=%s state_writers_demoted=%s; monitor lost_samples=%s\n",
              static_cast<unsigned long long>(r.written), r.rate,
              key(r.plant, "failsafe_entries"), key(r.plant, "failsafe_cycles"),
              key(r.plant, "controls_missing"), key(r.ctl, "states_received"),
              key(r.ctl, "seq_gaps"), key(r.ctl, "states_flood_dropped"),
              key(r.ctl, "state_writers_demoted"), key(r.mon, "lost_samples"));
  return r;
}

// GIVEN the same flight WHEN the foreign writer floods states as fast as it can for 1.5 s THEN
// the loop keeps flying: the foreign writer's states beyond its admitted rate are dropped and
// counted before any solve, the failsafe is left again, and the counters stay sane.
TEST_F(InputAnomalyTest, ForeignStateFloodKeepsTheLoopFlying) {
  QUAD_SKIP_UNDER_SANITIZERS();
  const FloodRun f = flood(141, 0us, 1500ms);
  if (HasFatalFailure()) return;
  const KeyValues &plant = f.plant, &ctl = f.ctl, &mon = f.mon;
  const double rate = f.rate;
  const uint64_t written = f.written;
  EXPECT_GE(rate, 3000.0) << "the flood must be well above the loop rate";
  // The bound of docs/testing.md: the flood saturates this 2-core machine (the flooding
  // process takes one core, receiving the flood most of the other), so the plant's own states
  // and controls are delayed and lost too and it may hover in the failsafe while the flood
  // lasts; it must leave it when the flood ends, fly at most the flood's 1.5 s plus 10 % of the
  // flight in it, and converge.
  EXPECT_LE(number(plant, "failsafe_entries") - number(plant, "failsafe_exits"), 1)
      << diagnostics();
  EXPECT_LE(number(plant, "failsafe_cycles"), 1500 + 0.1 * number(plant, "cycles"))
      << diagnostics();
  EXPECT_GE(number(ctl, "states_flood_dropped"), 1) << diagnostics();
  // The plant's own states lost in the flood are real gaps; never more than it published.
  expectLoopSurvivedAnomalies(plant, ctl, mon, 1.0, written, diagnostics());
}

// GIVEN plant, controller and monitor flying at 1 kHz, the plant's loop and the controller's
// control path at the SCHED_FIFO priority of deploy/config/system.pb.txt, WHEN a foreign writer
// floods states of the same vehicle at a paced 20 kHz (50 us period; what the sleeps of this
// VM achieve is printed) for 3 s, its seq jumping ahead and back THEN the controller drops the
// excess before any solve and the loop keeps flying: the failsafe is left again, at most 10 %
// of the flight is flown in it, the plant's states are answered, and the vehicle converges.
//
// Why 10 %: the flood's writer and receivers keep both cores of this VM busy, and a VM whose
// two virtual CPUs are both busy is not run by its host for up to 100 ms now and then
// (bench/spin_gaps: 2-4 gaps of 50-100 ms in 10 s with two spinning threads, none with one;
// docs/benchmarks.md, Where the deadline misses come from). Each such stall is one failsafe
// episode of about 100 cycles, whatever the services do; 3 of 14 runs had more than the 2
// entries or 100 cycles a stall-free flight would have.
//
// Without DDS-Security: the subject is the controller's admission of a writer's states. With
// it, every flooded sample is decrypted before admission (about 30-40 us of CPU each with Fast
// DDS 2.9 and OpenSSL 3.0, docs/security.md, Cost), so a 20 kHz flood from an insider with a
// valid plant identity saturates the controller's core: a known limit of the secure system.
TEST_F(InputAnomalyTest, ForeignStateFloodAt20kHzKeepsTheLoopFlying) {
  QUAD_SKIP_UNDER_SANITIZERS();
  insecure_ = true;
  const FloodRun f = flood(144, 50us, 3000ms,
                           "plant { mode: PLANT_REALTIME duration_s: 8 loop_thread_priority: 20 }\n"
                           "controller { control_thread_priority: 20 }\n");
  if (HasFatalFailure()) return;
  const KeyValues &plant = f.plant, &ctl = f.ctl, &mon = f.mon;
  const double rate = f.rate;
  const uint64_t written = f.written;
  EXPECT_GE(rate, 8000.0) << "the flood must be well above the admitted 4 kHz";
  EXPECT_LE(number(plant, "failsafe_entries") - number(plant, "failsafe_exits"), 0)
      << diagnostics();
  EXPECT_LE(number(plant, "failsafe_cycles"), 0.1 * number(plant, "cycles")) << diagnostics();
  EXPECT_GE(number(ctl, "states_flood_dropped"), 1) << diagnostics();
  expectLoopSurvivedAnomalies(plant, ctl, mon, 0.05, written, diagnostics());
}

// GIVEN a flying vehicle WHEN 1000 swap requests (every other one with weights) are written as
// fast as the reliable writer takes them THEN every request gets a final outcome (applied,
// rejected or superseded) observed in the status samples, the law switches no faster than the
// configured rate limit (max_swap_requests_per_s x duration + burst), the controller's counters
// account for all 1000, and the plant never enters the failsafe.
TEST_F(InputAnomalyTest, SwapRequestFloodEveryRequestAnsweredAndRateLimited) {
  constexpr int kRequests = 1000;
  constexpr double kRate = 10.0;  // controller.max_swap_requests_per_s
  constexpr int kBurst = 8;       // controller.swap_request_burst
  setUpRun(142,
           "plant { mode: PLANT_REALTIME duration_s: 10 }\n"
           "controller { max_swap_requests_per_s: 10 swap_request_burst: 8 }\n");
  auto requester = node(quad::services::DdsRole::kOperator);
  dds::DataWriter* writer = requester->createWriter(quad::services::kSwapRequestTopic);
  dds::DataReader* status = requester->createReader(quad::services::kControllerStatusTopic);
  startAll();
  ASSERT_TRUE(waitForLoop(dir_ + "/plant.err")) << diagnostics();
  ASSERT_TRUE(quad::services::waitForReaders(writer, 1, 20.0)) << diagnostics();
  std::this_thread::sleep_for(500ms);

  std::map<uint64_t, uint32_t> final_outcome;  // id -> REQUEST_APPLIED/REJECTED/SUPERSEDED
  auto isFinal = [](uint32_t r) {
    return r == quad::msg::REQUEST_APPLIED || r == quad::msg::REQUEST_REJECTED ||
           r == quad::msg::REQUEST_SUPERSEDED;
  };
  uint64_t status_samples = 0;
  // The states the controller had received when it first answered a request of the flood:
  // about the plant's seq when the flood began (it also counts the initial state the plant
  // repeats every 10 ms until the first control: up to about a hundred at a slow start).
  std::optional<uint64_t> flood_from_seq;
  auto drain = [&] {
    quad::msg::ControllerStatus s;
    dds::SampleInfo info;
    while (status->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      ++status_samples;
      if (!flood_from_seq && s.last_request_id() != 0) flood_from_seq = s.states_received();
      if (isFinal(s.last_request_result())) final_outcome[s.last_request_id()] =
          s.last_request_result();
      for (std::size_t i = 0; i < s.recent_request_ids().size(); ++i) {
        if (isFinal(s.recent_request_results()[i])) {
          final_outcome[s.recent_request_ids()[i]] = s.recent_request_results()[i];
        }
      }
    }
  };
  auto request = [](uint64_t id) {
    quad::msg::SwapRequest r;
    r.vehicle_id(1);
    r.request_id(id);
    r.controller(id % 3 == 0 ? "classic" : "modified");
    r.has_weights(id % 2 == 0);
    r.q_diag({1.0 + static_cast<double>(id % 5), 1, 1, 1, 1, 1});
    r.r_diag({1, 1, 1});
    return r;
  };
  const auto t0 = std::chrono::steady_clock::now();
  uint64_t write_failures = 0;
  for (uint64_t id = 1; id <= kRequests; ++id) {
    auto r = request(id);
    // A reliable writer whose reader is full blocks, then times out: write again, as a
    // requester does.
    while (!writer->write(&r)) {
      ++write_failures;
      drain();
      ASSERT_LT(std::chrono::steady_clock::now() - t0, 30s) << "writer blocked" << diagnostics();
    }
    drain();
  }
  const double send_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Requesters resend until they hear back (quadctl: every 250 ms, same id).
  uint64_t resent = 0;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(250ms);
    drain();
    if (final_outcome.size() >= kRequests + 0u) break;
    for (uint64_t id = 1; id <= kRequests; ++id) {
      if (final_outcome.count(id) == 0) {
        auto r = request(id);
        if (writer->write(&r)) ++resent;
      }
    }
  }
  const double flood_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  drain();
  std::printf("requests sent in %.3f s (%llu write timeouts), %llu resent, %zu answered in %llu "
              "status samples\n",
              send_s, static_cast<unsigned long long>(write_failures),
              static_cast<unsigned long long>(resent), final_outcome.size(),
              static_cast<unsigned long long>(status_samples));
  finish();
  requester->shutdown();

  std::size_t unanswered = 0;
  for (uint64_t id = 1; id <= kRequests; ++id) unanswered += final_outcome.count(id) == 0;
  EXPECT_EQ(unanswered, 0u) << "requests without a final outcome";
  const auto ctl = parseKeyValues(file("controller.out"));
  const auto plant = parseKeyValues(file("plant.out"));
  std::printf("controller swaps_applied=%s swaps_rejected=%s swaps_superseded=%s "
              "swaps_rate_limited=%s swap_requests_received=%s\n",
              ctl.count("swaps_applied") ? ctl.at("swaps_applied").c_str() : "?",
              ctl.count("swaps_rejected") ? ctl.at("swaps_rejected").c_str() : "?",
              ctl.count("swaps_superseded") ? ctl.at("swaps_superseded").c_str() : "?",
              ctl.count("swaps_rate_limited") ? ctl.at("swaps_rate_limited").c_str() : "?",
              ctl.count("swap_requests_received") ? ctl.at("swap_requests_received").c_str()
                                                  : "?");
  // The whole time the controller was up bounds the switches: the flood plus the rest of the
  // flight (generously: the plant's 10 s and start-up).
  const double window_s = flood_s + 15.0;
  EXPECT_LE(number(ctl, "swaps_applied"), kRate * window_s + kBurst);
  EXPECT_EQ(number(ctl, "swap_requests_received"), kRequests);
  EXPECT_EQ(number(ctl, "swaps_applied") + number(ctl, "swaps_rejected") +
                number(ctl, "swaps_superseded"),
            kRequests);
  EXPECT_GE(number(ctl, "swaps_rate_limited"), kRequests - kRate * window_s - kBurst);
  // No failsafe from the flood; a host stall longer than the failsafe threshold (see
  // docs/testing.md) may still trip it once. Counted from the flood on: the loop's first
  // second, while the plant still authenticates the other participants, has tripped it up to
  // three times under AddressSanitizer before any request was sent. Under AddressSanitizer the
  // instrumented controller and this process, writing as fast as they can on two cores, also
  // starve the loop during the flood: 0 and 5 entries (12 and 38 cycles) in two runs,
  // 2026-12-18; in the optimised build none.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  constexpr long kMaxEntries = 8;
  constexpr double kMaxCycleFraction = 0.05;
#else
  constexpr long kMaxEntries = 1;
  constexpr double kMaxCycleFraction = 0.02;
#endif
  ASSERT_TRUE(flood_from_seq.has_value()) << "no status answered a request";
  const FailsafeSince during = failsafeSince(file("plant.err"), *flood_from_seq);
  std::printf("from seq %llu on (the flood): %ld failsafe entries, %ld failsafe cycles; in the "
              "whole flight %s, %s\n",
              static_cast<unsigned long long>(*flood_from_seq), during.entries, during.cycles,
              plant.at("failsafe_entries").c_str(), plant.at("failsafe_cycles").c_str());
  EXPECT_LE(during.entries, kMaxEntries) << diagnostics();
  EXPECT_LE(during.cycles, kMaxCycleFraction * number(plant, "cycles")) << diagnostics();
}

// GIVEN plant (200 Hz, until SIGINT), controller and monitor (at most 4 vehicles) flying WHEN
// one hostile participant does everything of the hardening issue at once: every malformed kind
// of tests/tools/quad_hostile on every topic, a vehicle's states from a foreign writer with seq
// jumps and regressions, states of 12 foreign vehicle ids, and a flood of 300 swap requests
// THEN every service ends with exit 0 on SIGINT, the plant never leaves its safe envelope
// (terminal=none, converged attitude, not stuck in the failsafe), and the counters report each
// kind of attack.
TEST_F(InputAnomalyTest, HostileParticipantEverythingAtOnceWhileFlying) {
  setUpRun(143,
           "loop { rate_hz: 200 }\n"
           "plant { mode: PLANT_REALTIME duration_s: 0 }\n"
           "monitor { max_vehicles: 4 }\n");
  // An insider: valid identities (DDS-Security), so each attack reaches the services; one
  // participant per role, as the permissions allow (plant: states; operator: swap requests).
  auto hostile = node(quad::services::DdsRole::kPlant);
  auto hostile_operator = node(quad::services::DdsRole::kOperator);
  // Offers a 1 ms deadline: the monitor's state reader requests one in real time and would not
  // match a writer that offers none.
  dds::DataWriter* states =
      hostile->createWriter(quad::services::kVehicleStateTopic, quad::services::Deadline{0.001});
  dds::DataWriter* swaps = hostile_operator->createWriter(quad::services::kSwapRequestTopic);
  startAll();
  ASSERT_TRUE(waitForLoop(dir_ + "/plant.err")) << diagnostics();
  ASSERT_TRUE(quad::services::waitForReaders(swaps, 1, 20.0)) << diagnostics();

  // The typed attacks run beside the malformed samples.
  std::atomic<uint64_t> foreign_states{0}, other_vehicle_states{0}, swap_requests{0};
  std::thread typed([&] {
    foreign_states = publishForeignStates(states, 1000us, 2000ms);
    quad::msg::VehicleState s;
    for (uint32_t round = 0; round < 10; ++round) {
      for (uint32_t id = 100; id < 112; ++id) {
        s.vehicle_id(id);
        s.seq(1000 * round);  // a multiple of the monitor's every_nth_cycle (10): not filtered
        if (states->write(&s)) ++other_vehicle_states;
      }
      std::this_thread::sleep_for(5ms);
    }
    quad::msg::SwapRequest r;
    r.vehicle_id(1);
    for (uint64_t id = 1; id <= 300; ++id) {
      r.request_id(id);
      r.controller(id % 2 == 0 ? "classic" : "modified");
      r.has_weights(id % 3 == 0);
      r.q_diag({id % 3 == 0 ? 1e6 : 1.0, 1, 1, 1, 1, 1});  // every third cannot fly
      r.r_diag({id % 3 == 0 ? 1e-3 : 1.0, 1, 1});
      // A reliable writer whose reader is full blocks, then times out: write again.
      bool written = false;
      for (int attempt = 0; attempt < 20 && !written; ++attempt) written = swaps->write(&r);
      if (written) ++swap_requests;
    }
  });
  // Every malformed kind (5 samples of each, in turn), the five topics at once: one sender
  // process per topic, each a new participant to authenticate. --settle: a secure reader drops
  // best-effort samples of a writer whose keys it does not hold yet, and those may arrive after
  // the writer saw the match.
  std::vector<ChildProcess> senders(quad::services::kTopics.size());
  for (std::size_t t = 0; t < senders.size(); ++t) {
    // Every reader of the topic matched first (a secure match takes its handshake): the loop
    // topics have two (plant or controller, and the monitor), the others one.
    const auto* spec = quad::services::kTopics[t];
    const bool loop_topic =
        spec == &quad::services::kVehicleStateTopic || spec == &quad::services::kControlCommandTopic;
    senders[t].start({QUAD_HOSTILE_BIN, "--domain", std::to_string(domain_), "--profiles",
                      QUAD_PROFILES_FILE, "--topic", spec->name, "--kind", "every", "--count",
                      "30", "--rate", "100", "--wait", "20", "--readers", loop_topic ? "2" : "1",
                      "--settle", "2", "--seed", "11"},
                     {}, dir_ + "/hostile_" + std::to_string(t) + ".out",
                     dir_ + "/hostile_" + std::to_string(t) + ".err");
  }
  for (std::size_t t = 0; t < senders.size(); ++t) {
    const std::optional<int> status = senders[t].waitFor(60s);
    EXPECT_EQ(status, std::optional<int>(0))
        << "on " << quad::services::kTopics[t]->name << ":\n"
        << file("hostile_" + std::to_string(t) + ".err");
  }
  typed.join();
  // Time to converge after the last attack (the attitude bound below).
  std::this_thread::sleep_for(6s);
  plant_.signal(SIGINT);
  finish();
  hostile->shutdown();
  hostile_operator->shutdown();

  const auto plant = parseKeyValues(file("plant.out"));
  const auto ctl = parseKeyValues(file("controller.out"));
  const auto mon = parseKeyValues(file("monitor.out"));
  std::printf("typed: %llu foreign states, %llu of other vehicles, %llu swap requests\n",
              static_cast<unsigned long long>(foreign_states.load()),
              static_cast<unsigned long long>(other_vehicle_states.load()),
              static_cast<unsigned long long>(swap_requests.load()));
  for (const char* key : {"malformed_samples", "failsafe_entries", "failsafe_exits",
                          "final_attitude_norm", "terminal"}) {
    std::printf("plant %s=%s\n", key, plant.count(key) ? plant.at(key).c_str() : "?");
  }
  for (const char* key : {"malformed_samples", "seq_jumps", "seq_regressions",
                          "states_rejected", "swaps_rate_limited", "swaps_rejected"}) {
    std::printf("controller %s=%s\n", key, ctl.count(key) ? ctl.at(key).c_str() : "?");
  }
  for (const char* key : {"malformed_samples", "vehicles_refused", "lost_samples"}) {
    std::printf("monitor %s=%s\n", key, mon.count(key) ? mon.at(key).c_str() : "?");
  }
  EXPECT_GE(foreign_states.load(), 1000u);
  EXPECT_GE(swap_requests.load(), 250u);  // a write that timed out 20 times is given up
  // Safe: never diverged, converged, not left in the failsafe.
  EXPECT_EQ(plant.count("terminal") ? plant.at("terminal") : "?", "none") << diagnostics();
  EXPECT_LT(number(plant, "final_attitude_norm"), 0.1) << diagnostics();
  EXPECT_LE(number(plant, "failsafe_entries") - number(plant, "failsafe_exits"), 1)
      << diagnostics();
  // Each attack is counted by the services it reached.
  EXPECT_GE(number(plant, "malformed_samples"), 1);
  EXPECT_GE(number(ctl, "malformed_samples"), 1);
  EXPECT_GE(number(mon, "malformed_samples"), 1);
  EXPECT_GE(number(ctl, "seq_jumps"), 1);
  EXPECT_GE(number(ctl, "seq_regressions"), 1);
  EXPECT_GE(number(ctl, "states_rejected"), 1);  // the other vehicles' states
  EXPECT_GE(number(ctl, "swaps_rate_limited"), 1);
  EXPECT_GE(number(mon, "vehicles_refused"), 1);
}

}  // namespace
