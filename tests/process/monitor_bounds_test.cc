// quad_monitor against what can exhaust it: states of many vehicle ids (its memory stays bounded
// by monitor.max_vehicles, the rest is counted and dropped) and a run log on a full disk (the
// file stays readable, writing resumes when space returns, and the summary's counts agree
// exactly with what quad_runlog reads). States are published by a typed writer of the topic
// table in this process, on this test's own DDS domains (151, 152).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "common/runlog/run_log.h"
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
using quad::testing::readFile;
using quad::testing::runToCompletion;
using ::testing::HasSubstr;
using ::testing::Not;
using Clock = std::chrono::steady_clock;

constexpr const char* kMonitor = QUAD_MONITOR_BIN;
constexpr const char* kRunlog = QUAD_RUNLOG_BIN;

/// Resident set size of a process [kB] from /proc/<pid>/status; 0 if unknown.
uint64_t rssKb(int pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  while (f >> key) {
    if (key == "VmRSS:") {
      uint64_t kb = 0;
      f >> kb;
      return kb;
    }
    f.ignore(1 << 12, '\n');
  }
  return 0;
}

/// A state and a control writer of the topic table on `domain`, as a plant's and a controller's
/// (no deadline: the monitor runs with a lockstep config, whose readers request none), each on
/// a participant with that role's identity, in every vehicle's partition.
class StatePublisher {
 public:
  explicit StatePublisher(int domain) {
    using quad::services::DdsRole;
    const auto make = [domain](DdsRole role, const char* name) {
      return std::make_unique<quad::services::DdsNode>(
          quad::services::resolveDdsOptions(role, std::to_string(domain), ""), name,
          quad::services::VehicleScope::every());
    };
    node_ = make(DdsRole::kPlant, "test_plant");
    control_node_ = make(DdsRole::kController, "test_controller");
    writer_ = node_->createWriter(quad::services::kVehicleStateTopic);
    control_writer_ = control_node_->createWriter(quad::services::kControlCommandTopic);
  }
  ~StatePublisher() {
    node_->shutdown();
    control_node_->shutdown();
  }
  bool waitForReader(std::chrono::milliseconds timeout) {
    const auto end = Clock::now() + timeout;
    dds::PublicationMatchedStatus st;
    dds::PublicationMatchedStatus control;
    while (Clock::now() < end) {
      writer_->get_publication_matched_status(st);
      control_writer_->get_publication_matched_status(control);
      if (st.current_count > 0 && control.current_count > 0) return true;
      std::this_thread::sleep_for(20ms);
    }
    return false;
  }
  void publish(uint32_t vehicle, uint64_t seq) {
    quad::msg::VehicleState s;
    s.vehicle_id(vehicle);
    s.seq(seq);
    s.sim_time_s(0.001 * static_cast<double>(seq));
    s.x()[6] = 0.1;
    writer_->write(&s);
  }
  void publishControl(uint32_t vehicle, uint64_t state_seq) {
    quad::msg::ControlCommand c;
    c.vehicle_id(vehicle);
    c.state_seq(state_seq);
    c.solve_time_ns(20000);
    c.controller(quad::msg::CONTROLLER_CLASSIC);
    control_writer_->write(&c);
  }

 private:
  std::unique_ptr<quad::services::DdsNode> node_, control_node_;
  dds::DataWriter* writer_ = nullptr;
  dds::DataWriter* control_writer_ = nullptr;
};

class MonitorBounds : public ::testing::Test {
 protected:
  std::string file(const std::string& name) { return readFile(dir_ + "/" + name); }
  void startMonitor(ChildProcess* m, int domain, const std::string& config_text,
                    const std::string& log) {
    const std::string config = dir_ + "/monitor.pb.txt";
    std::ofstream(config) << config_text;
    m->start({kMonitor, "--domain", std::to_string(domain), "--config", config, "--log", log}, {},
             dir_ + "/mon.out", dir_ + "/mon.err");
    ASSERT_TRUE(quad::testing::waitForFileContains(dir_ + "/mon.err", "monitoring domain", 20s))
        << file("mon.err");
  }

  quad::testing::ScopedTempDir tmp_{"quad_monitor_bounds_"};
  const std::string dir_ = tmp_.path();
};

// GIVEN a monitor tracking at most 4 vehicles (its own, vehicle 1, among them) WHEN states and
// controls of 40 foreign vehicle ids arrive THEN 3 of them are tracked, the others' samples are
// counted and dropped with a warning naming an id and the bound, its memory grows by far less
// than the ~4.8 MB of histograms per vehicle that the ids reaching it would take, and it exits
// 0. (Each of the monitor's readers takes the samples of at most 10 instances, Fast DDS's
// default max_instances: 20 of the ids reach it through these two topics.)
TEST_F(MonitorBounds, StatesOfManyVehicleIdsAreCountedAndDroppedBeyondTheBound) {
  ChildProcess monitor;
  startMonitor(&monitor, 151,
               "plant { mode: PLANT_LOCKSTEP }\nmonitor { every_nth_cycle: 1 max_vehicles: 4 }\n",
               dir_ + "/m.qlog");
  StatePublisher publisher(151);
  ASSERT_TRUE(publisher.waitForReader(20s)) << file("mon.err");
  std::this_thread::sleep_for(300ms);
  const uint64_t rss_before = rssKb(monitor.pid());

  constexpr uint32_t kVehicles = 40;
  constexpr uint64_t kRounds = 20;
  for (uint64_t seq = 0; seq < kRounds; ++seq) {
    for (uint32_t v = 0; v < kVehicles; ++v) publisher.publish(1000 + v, seq);
    for (uint32_t v = 0; v < kVehicles; ++v) publisher.publishControl(2000 + v, seq);
    std::this_thread::sleep_for(20ms);
  }
  std::this_thread::sleep_for(500ms);
  const uint64_t rss_after = rssKb(monitor.pid());
  monitor.signal(SIGINT);
  ASSERT_EQ(monitor.waitFor(20s), std::optional<int>(0)) << file("mon.err");

  auto kv = quad::testing::parseKeyValues(file("mon.out"));
  EXPECT_EQ(kv["vehicles"], "3");
  EXPECT_EQ(kv["max_vehicles"], "4");
  // 20 ids reach the monitor; best-effort samples may be lost, but hardly all 20 of one id.
  EXPECT_GE(std::stoull(kv["vehicles_refused"]), 15u) << file("mon.out");
  EXPECT_LE(std::stoull(kv["vehicles_refused"]), 2 * kVehicles - 3);
  EXPECT_GE(std::stoull(kv["vehicles_refused_samples"]), std::stoull(kv["vehicles_refused"]));
  EXPECT_THAT(file("mon.out"),
              HasSubstr("further vehicle ids, dropped (monitor.max_vehicles = 4)"));
  EXPECT_THAT(file("mon.err"), HasSubstr("dropped: monitor.max_vehicles = 4 vehicles"));
  ASSERT_GT(rss_before, 0u);
  std::cerr << "monitor RSS: " << rss_before << " kB before, " << rss_after << " kB after "
            << kVehicles << " vehicle ids\n";
  // A margin for the sanitizer builds; 20 unbounded vehicles would take ~96 MB (Release),
  // ThreadSanitizer about doubles what the monitor's allocations cost in RSS (75 MB measured
  // for the 3 tracked vehicles).
#if defined(__SANITIZE_THREAD__)
  constexpr std::uint64_t kMarginKb = 120u * 1024u;
#else
  constexpr std::uint64_t kMarginKb = 60u * 1024u;
#endif
  EXPECT_LT(rss_after, rss_before + kMarginKb);

  // The refused samples are not in the log; the replay sees the tracked vehicles only.
  const auto r = runToCompletion({kRunlog, "summary", dir_ + "/m.qlog"}, {}, 30s);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(quad::testing::parseKeyValues(r.out)["vehicles"], "3");
  EXPECT_EQ(quad::testing::parseKeyValues(r.out)["records_written"], kv["records_written"]);
}

// GIVEN the monitor's log on a 256 KB tmpfs that a 240 KB filler file has nearly filled
// WHEN states keep coming THEN the writes fail (logged), the file keeps only whole records
// WHEN the filler is removed THEN writing resumes; at SIGINT records_written is exactly the
// number of records quad_runlog reads from the file, nothing was dropped, no torn tail.
TEST_F(MonitorBounds, FullDiskKeepsTheLogReadableAndWritingResumesWhenSpaceReturns) {
  const std::string disk = dir_ + "/disk";
  std::filesystem::create_directories(disk);
  const auto mounted = runToCompletion({"mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", disk});
  if (mounted.exit_code != 0) GTEST_SKIP() << "cannot mount a tmpfs (needs root): " << mounted.err;
  struct Unmount {
    std::string path;
    ~Unmount() { runToCompletion({"umount", "-l", path}); }
  } unmount{disk};
  {
    std::ofstream filler(disk + "/filler", std::ios::binary);
    filler << std::string(240 * 1024, 'f');  // 16 KB left: ~90 state records
  }
  ChildProcess monitor;
  startMonitor(&monitor, 152,
               "plant { mode: PLANT_LOCKSTEP }\n"
               "monitor { every_nth_cycle: 1 flush_period_ms: 10 window_s: 0.2 }\n",
               disk + "/m.qlog");
  StatePublisher publisher(152);
  ASSERT_TRUE(publisher.waitForReader(20s)) << file("mon.err");

  uint64_t seq = 0;
  const auto full_by = Clock::now() + 30s;
  while (readFile(dir_ + "/mon.err").find("No space left on device") == std::string::npos &&
         Clock::now() < full_by) {
    // ~200 states/s: what arrives until the error is seen waits in the buffer, and must fit in
    // the 240 KB freed below even if this loop is slow to see it.
    for (int k = 0; k < 2; ++k) publisher.publish(1, seq++);
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_THAT(file("mon.err"), HasSubstr("No space left on device"));
  // A write in progress (the writer retries once a second, and a short write is cut off again
  // at once) can show a partial last record for a moment; a torn record left behind stays.
  bool whole_records_only = false;
  uint64_t torn_bytes = 0;
  for (int attempt = 0; attempt < 5 && !whole_records_only; ++attempt) {
    if (attempt > 0) std::this_thread::sleep_for(30ms);
    quad::runlog::RunLogReader reader(disk + "/m.qlog");
    quad::runlog::pb::Record r;
    while (reader.next(&r)) {
    }
    whole_records_only = !reader.truncatedTail();
    torn_bytes = reader.bytesSkipped();
  }
  EXPECT_TRUE(whole_records_only) << torn_bytes << " bytes of a torn record";
  std::filesystem::remove(disk + "/filler");
  // Beyond the writer's 1 s retry period, with states still coming (at most 250 of them).
  const auto resume_end = Clock::now() + 2500ms;
  for (int k = 0; k < 250 && Clock::now() < resume_end; ++k) {
    publisher.publish(1, seq++);
    std::this_thread::sleep_for(10ms);
  }
  std::this_thread::sleep_for(300ms);
  monitor.signal(SIGINT);
  ASSERT_EQ(monitor.waitFor(20s), std::optional<int>(0)) << file("mon.err");

  auto kv = quad::testing::parseKeyValues(file("mon.out"));
  EXPECT_EQ(kv["records_dropped"], "0") << file("mon.out") << file("mon.err");
  EXPECT_GE(std::stoull(kv["log_write_failures"]), 1u);
  const uint64_t written = std::stoull(kv["records_written"]);
  EXPECT_GT(written, 100u);

  const auto r = runToCompletion({kRunlog, "summary", disk + "/m.qlog"}, {}, 30s);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, Not(HasSubstr("truncated")));
  EXPECT_EQ(quad::testing::parseKeyValues(r.out)["records_written"], kv["records_written"])
      << file("mon.err");
}

}  // namespace
