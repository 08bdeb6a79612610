// Participants that come and go while a secure plant and controller fly at 1 kHz: operators'
// quadctl runs, monitors started and stopped, insiders that publish malformed states and leave,
// and participants of a foreign CA that are refused and leave (docs/security.md, Participants
// that come and go). Every one of them starts and stops a DDS-Security handshake, key exchange
// and crypto-handle release in the plant and the controller while their 1 kHz traffic is being
// decoded: the place where Fast DDS 2.9.1's security plugins raced (deploy/fastdds_patches/).
//
// The invariants: the plant and the controller are alive after the churn and end with exit 0;
// every quadctl got the controller's status; every monitor heard the controller and ended with
// exit 0; every insider found its reader and sent all its samples; every foreign participant
// matched no reader and ended with exit 1; none of them crashed (a sanitizer report, an abort
// or a signal is an exit status other than 0 and 1); the flight stays at hover.
//
// Real Fast DDS, DDS-Security (the test keystore), domain 225. The churn lasts a fixed time and
// every wait inside it is bounded for a loaded 2-core machine under the sanitizers.

#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "process_util.h"
#include "summary_util.h"

namespace {

using quad::testing::ChildProcess;
using quad::testing::parseKeyValues;
using quad::testing::readFile;
using quad::testing::runToCompletion;
using quad::testing::ScopedTempDir;
using quad::testing::waitForFileContains;
using namespace std::chrono_literals;

constexpr const char* kDomain = "225";
// How long participants come and go, and the fewest rounds each kind of churn must complete in
// that time on a loaded 2-core machine under ThreadSanitizer (a round is one start and stop).
constexpr auto kChurnTime = 40s;
constexpr int kMinRounds = 4;

/// The last `n` characters of `text` (a log's end is where a failure shows).
std::string tail(const std::string& text, std::size_t n = 1500) {
  return text.size() > n ? text.substr(text.size() - n) : text;
}

class ChurnTest : public ::testing::Test {
 protected:
  void SetUp() override {
    config_ = file("system.pb.txt");
    // Real time at the default 1 kHz, until SIGINT.
    std::ofstream(config_) << "vehicle_id: 1\nplant { mode: PLANT_REALTIME duration_s: 0 }\n";
  }
  void TearDown() override {
    if (HasFailure()) {
      dir_.keep();
      std::printf("outputs kept in %s\n", dir_.path().c_str());
    }
  }
  std::string file(const std::string& name) const { return dir_.path() + "/" + name; }
  std::vector<std::string> common() const {
    return {"--config", config_, "--domain", kDomain, "--profiles", QUAD_PROFILES_FILE};
  }
  void start(ChildProcess* p, const std::string& bin, const std::string& tag,
             const std::vector<std::string>& extra = {}) {
    std::vector<std::string> argv = {bin};
    const std::vector<std::string> flags = common();
    argv.insert(argv.end(), flags.begin(), flags.end());
    argv.insert(argv.end(), extra.begin(), extra.end());
    p->start(argv, {}, file(tag + ".out"), file(tag + ".err"));
  }
  std::string diagnostics() const {
    std::string out;
    for (const char* tag : {"plant", "controller"}) {
      out += std::string("\n--- ") + tag + ".err (tail)\n" +
             tail(readFile(file(std::string(tag) + ".err")), 4000);
    }
    return out;
  }

  // Runs `round` again and again until the churn time is over; `round` returns an empty
  // string when its invariants held, else what broke. The first failures are kept.
  void churn(const std::string& kind, std::function<std::string(int)> round) {
    int n = 0;
    while (std::chrono::steady_clock::now() < churn_end_) {
      const std::string broken = round(n);
      ++n;
      if (!broken.empty()) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (failures_.size() < 8) failures_.push_back(kind + " round " + std::to_string(n) + ": " + broken);
      }
    }
    std::lock_guard<std::mutex> lock(mutex_);
    rounds_.emplace_back(kind, n);
  }

  ScopedTempDir dir_{"quad_churn_"};
  std::string config_;
  std::chrono::steady_clock::time_point churn_end_;
  std::mutex mutex_;
  std::vector<std::string> failures_;
  std::vector<std::pair<std::string, int>> rounds_;
};

// GIVEN a secure plant and controller flying at 1 kHz WHEN, for 40 s, operators run quadctl
// status, monitors start and stop, insiders publish malformed states and leave, and
// participants of a foreign CA try to join and leave, all at once THEN every one of them ends as
// it should, the plant and the controller fly on and end with exit 0, and the vehicle is at
// hover.
TEST_F(ChurnTest, ParticipantsComingAndGoingNeverStopTheFlight) {
  const std::string foreign = file("foreign_keystore");
  {
    const auto r = runToCompletion(
        {"bash", QUAD_SOURCE_DIR "/deploy/make_keystore.sh", foreign}, {}, 120s);
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  }
  ChildProcess controller, plant;
  start(&controller, QUAD_CONTROLLER_BIN, "controller");
  start(&plant, QUAD_PLANT_BIN, "plant");
  ASSERT_TRUE(waitForFileContains(file("plant.err"), "first control received", 60s))
      << diagnostics();

  churn_end_ = std::chrono::steady_clock::now() + kChurnTime;
  std::vector<std::thread> threads;
  // An operator asking for the status.
  threads.emplace_back([&] {
    churn("quadctl", [&](int) -> std::string {
      const auto r = runToCompletion({QUAD_QUADCTL_BIN, "--domain", kDomain, "--profiles",
                                      QUAD_PROFILES_FILE, "--timeout", "20", "status"},
                                     {}, 60s);
      if (r.exit_code != 0) return "exit " + std::to_string(r.exit_code) + ":\n" + tail(r.err);
      if (parseKeyValues(r.out).count("states_received") == 0) return "no status:\n" + r.out;
      return "";
    });
  });
  // A monitor started, hearing the controller, and stopped.
  threads.emplace_back([&] {
    churn("monitor", [&](int i) -> std::string {
      const std::string tag = "monitor" + std::to_string(i % 2);
      ChildProcess monitor;
      start(&monitor, QUAD_MONITOR_BIN, tag, {"--log", file(tag + ".qlog")});
      const bool heard =
          waitForFileContains(file(tag + ".err"), "controller status heard", 20s);
      monitor.signal(SIGINT);
      const auto status = monitor.waitFor(30s);
      const std::string err = tail(readFile(file(tag + ".err")));
      if (!status) return "did not stop within 30 s of SIGINT:\n" + err;
      if (*status != 0) return "exit " + std::to_string(*status) + ":\n" + err;
      if (!heard) return "did not hear the controller within 20 s:\n" + err;
      return "";
    });
  });
  // An insider (the test keystore's plant identity) that publishes malformed states, and a
  // participant of a foreign CA, one after the other.
  threads.emplace_back([&] {
    churn("hostile", [&](int i) -> std::string {
      if (i % 2 == 0) {
        const auto r = runToCompletion(
            {QUAD_HOSTILE_BIN, "--domain", kDomain, "--profiles", QUAD_PROFILES_FILE, "--topic",
             "quad/vehicle_state", "--kind", "truncated", "--count", "20", "--rate", "200",
             "--wait", "20", "--readers", "1", "--seed", std::to_string(i)},
            {}, 60s);
        if (r.exit_code != 0) {
          return "insider exit " + std::to_string(r.exit_code) + ":\n" + tail(r.out + r.err);
        }
        return "";
      }
      const auto r = runToCompletion(
          {QUAD_HOSTILE_BIN, "--domain", kDomain, "--profiles", QUAD_PROFILES_FILE, "--keystore",
           foreign, "--topic", "quad/vehicle_state", "--kind", "random", "--count", "5",
           "--wait", "2", "--readers", "1", "--seed", std::to_string(i)},
          {}, 60s);
      if (r.exit_code != 1 || r.err.find("fewer than 1 readers") == std::string::npos) {
        return "foreign participant: exit " + std::to_string(r.exit_code) +
               " (expected 1, matched no reader):\n" + tail(r.out + r.err);
      }
      return "";
    });
  });
  for (auto& t : threads) t.join();

  for (const auto& f : failures_) ADD_FAILURE() << f;
  for (const auto& [kind, n] : rounds_) {
    std::printf("churn: %d %s rounds in %lld s\n", n, kind.c_str(),
                static_cast<long long>(kChurnTime.count()));
    RecordProperty(kind + "_rounds", n);
    EXPECT_GE(n, kMinRounds) << kind << ": too few rounds for a churn test";
  }
  ASSERT_TRUE(controller.running()) << "the controller ended during the churn" << diagnostics();
  ASSERT_TRUE(plant.running()) << "the plant ended during the churn" << diagnostics();

  plant.signal(SIGINT);
  EXPECT_EQ(plant.waitFor(30s), std::optional<int>(0)) << diagnostics();
  controller.signal(SIGINT);
  EXPECT_EQ(controller.waitFor(30s), std::optional<int>(0)) << diagnostics();

  const auto kv = parseKeyValues(readFile(file("plant.out")));
  const auto ctl = parseKeyValues(readFile(file("controller.out")));
  for (const char* key : {"cycles", "controls_missing", "failsafe_entries", "failsafe_cycles",
                          "loop_latency_p50_us", "loop_latency_p99_us",
                          "unauthorized_participants"}) {
    if (kv.count(key)) RecordProperty(std::string("plant_") + key, kv.at(key));
    std::printf("plant %s=%s\n", key, kv.count(key) ? kv.at(key).c_str() : "?");
  }
  // At 1 kHz for the start-up and the churn: at least half of the cycles on a loaded machine.
  EXPECT_GE(quad::testing::number(kv, "cycles"), 20000) << readFile(file("plant.out"));
  EXPECT_LT(quad::testing::number(kv, "final_attitude_norm"), 0.1) << readFile(file("plant.out"));
  EXPECT_EQ(kv.count("terminal") ? kv.at("terminal") : "", "none") << readFile(file("plant.out"));
  // The insiders' malformed states were dropped and counted, not applied.
  EXPECT_GE(quad::testing::number(ctl, "malformed_samples"), 1) << readFile(file("controller.out"));
}

}  // namespace
