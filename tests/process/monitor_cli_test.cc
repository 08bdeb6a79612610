// Process-level tests of quad_monitor and quad_runlog: help and usage errors, the offline reader
// on a log written here with RunLogWriter (its last record cut short as by a crash), and a real
// monitor on a private DDS domain killed with SIGKILL whose log is still readable.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "common/runlog/run_log.h"
#include "process_util.h"

namespace {

using namespace std::chrono_literals;
using quad::testing::ChildProcess;
using quad::testing::makeTempDir;
using quad::testing::readFile;
using quad::testing::runToCompletion;
using ::testing::HasSubstr;
namespace pb = quad::runlog::pb;

constexpr const char* kMonitor = QUAD_MONITOR_BIN;
constexpr const char* kRunlog = QUAD_RUNLOG_BIN;
constexpr const char* kDomain = "97";  // private to this test

std::vector<std::string> lines(const std::string& path) {
  std::ifstream f(path);
  std::vector<std::string> out;
  std::string line;
  while (std::getline(f, line)) out.push_back(line);
  return out;
}

class MonitorCli : public ::testing::Test {
 protected:
  // A run of vehicle 1: RunInfo (transient_s 5 ms in its config text), states and controls
  // 0..49 (classic), a plant report with 50 loop samples, a swap to modified from seq 20, and
  // a last record that is cut short by `cut` bytes. Returns the number of complete records.
  int writeLog(const std::string& path, std::size_t cut) {
    quad::runlog::RunLogWriter writer(path, 0.0);
    int n = 0;
    auto put = [&](const pb::Record& r) {
      writer.write(r);
      ++n;
    };
    pb::Record info;
    info.set_monitor_time_ns(1);
    info.mutable_run_info()->set_format_version(quad::runlog::kFormatVersion);
    info.mutable_run_info()->set_domain_id(97);
    info.mutable_run_info()->set_hostname("testhost");
    info.mutable_run_info()->set_config_text("monitor { transient_s: 0.005 }\n");
    put(info);
    pb::Record st;
    auto* s = st.mutable_status();
    s->set_vehicle_id(1);
    s->set_active_controller("classic");
    s->set_active_since_valid(true);
    put(st);
    for (uint64_t seq = 0; seq < 50; ++seq) {
      if (seq == 22) {
        s->set_active_controller("modified");
        s->set_active_since_seq(20);
        s->set_controls_published(22);
        put(st);
      }
      pb::Record r;
      auto* x = r.mutable_state();
      x->set_vehicle_id(1);
      x->set_seq(seq);
      x->set_sim_time_s(0.001 * static_cast<double>(seq));
      for (int i = 0; i < 12; ++i) x->add_x(i == 6 ? 0.1 : 0.0);
      for (int i = 0; i < 4; ++i) x->add_u_applied(0.0);
      put(r);
      pb::Record c;
      c.mutable_control()->set_vehicle_id(1);
      c.mutable_control()->set_state_seq(seq);
      c.mutable_control()->set_solve_time_ns(20000);
      c.mutable_control()->set_controller(seq >= 20 ? pb::MODIFIED : pb::CLASSIC);
      put(c);
    }
    pb::Record rep;
    auto* p = rep.mutable_plant_report();
    p->set_vehicle_id(1);
    p->set_cycles(50);
    for (uint64_t seq = 0; seq < 20; ++seq) {
      auto* ls = p->add_samples();
      ls->set_seq(seq);
      ls->set_loop_latency_ns(100000 + static_cast<int64_t>(seq));
    }
    put(rep);
    pb::Record last;  // to be cut short
    last.mutable_event()->set_kind("deadline_missed_state");
    last.mutable_event()->set_detail(std::string(64, 'x'));
    writer.write(last);
    writer.flush();
    const auto size = std::filesystem::file_size(path);
    std::filesystem::resize_file(path, size - cut);
    return n;
  }

  quad::testing::ScopedTempDir tmp_{"quad_monitor_cli_"};
  const std::string dir_ = tmp_.path();
};

TEST_F(MonitorCli, HelpOfBothToolsExitsZero) {
  const auto mon = runToCompletion({kMonitor, "--help"}, {}, 10s);
  EXPECT_EQ(mon.exit_code, 0);
  EXPECT_THAT(mon.out, HasSubstr("--log FILE"));
  EXPECT_THAT(mon.out, HasSubstr("TIME_BASED_FILTER"));
  EXPECT_THAT(mon.out, HasSubstr("needs synced clocks"));
  EXPECT_THAT(mon.out, HasSubstr("--domain N"));
  const auto log = runToCompletion({kRunlog, "-h"}, {}, 10s);
  EXPECT_EQ(log.exit_code, 0);
  EXPECT_THAT(log.out, HasSubstr("quad_runlog summary LOG"));
  EXPECT_THAT(log.out, HasSubstr("quad_runlog csv LOG OUTDIR"));
}

TEST_F(MonitorCli, BadArgumentsExitTwoNamingTheProblem) {
  const auto unknown = runToCompletion({kMonitor, "--bogus"}, {}, 10s);
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_THAT(unknown.err, HasSubstr("--bogus"));
  const auto domain = runToCompletion({kMonitor, "--domain", "999"}, {}, 10s);
  EXPECT_EQ(domain.exit_code, 2);
  EXPECT_THAT(domain.err, HasSubstr("--domain"));
  const auto config = runToCompletion({kMonitor, "--config", dir_ + "/none.pb.txt"}, {}, 10s);
  EXPECT_EQ(config.exit_code, 2);
  EXPECT_THAT(config.err, HasSubstr("none.pb.txt"));
  const std::string bad_config = dir_ + "/bad.pb.txt";
  std::ofstream(bad_config) << "monitor { window_s: 0 }\n";
  const auto range = runToCompletion({kMonitor, "--config", bad_config}, {}, 10s);
  EXPECT_EQ(range.exit_code, 2);
  EXPECT_THAT(range.err, HasSubstr("monitor.window_s"));

  for (const std::vector<std::string>& argv : {std::vector<std::string>{kRunlog},
                                               {kRunlog, "frobnicate", "x"},
                                               {kRunlog, "summary"},
                                               {kRunlog, "summary", "a", "b"},
                                               {kRunlog, "csv", "a"},
                                               {kRunlog, "--bogus"}}) {
    const auto r = runToCompletion(argv, {}, 10s);
    EXPECT_EQ(r.exit_code, 2) << argv.size() << " args: " << r.err;
    EXPECT_THAT(r.err, HasSubstr("quad_runlog --help"));
  }
}

// stdout is the summary: Fast DDS's own error messages go to stderr with ours.
TEST_F(MonitorCli, BrokenProfilesFileExitsTwoWithFastDdsMessagesOnStderrOnly) {
  const std::string xml = dir_ + "/bad.xml";
  std::ofstream(xml) << "<?xml version=\"1.0\"?>\n<profiles><x>\n";
  const auto r = runToCompletion(
      {kMonitor, "--profiles", xml, "--domain", kDomain, "--log", dir_ + "/m.qlog"}, {}, 20s);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_THAT(r.err, HasSubstr("--profiles = '" + xml + "': not a valid Fast DDS XML"));
  EXPECT_THAT(r.err, HasSubstr("XMLPARSER"));  // Fast DDS's own message
}

TEST_F(MonitorCli, RunlogOnAMissingFileExitsOneNamingThePath) {
  const std::string missing = dir_ + "/missing.qlog";
  const auto summary = runToCompletion({kRunlog, "summary", missing}, {}, 10s);
  EXPECT_EQ(summary.exit_code, 1);
  EXPECT_THAT(summary.err, HasSubstr(missing));
  const auto csv = runToCompletion({kRunlog, "csv", missing, dir_ + "/out"}, {}, 10s);
  EXPECT_EQ(csv.exit_code, 1);
  EXPECT_THAT(csv.err, HasSubstr(missing));
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/out"));
}

TEST_F(MonitorCli, SummaryOfATruncatedLogWarnsAndSucceeds) {
  const std::string log = dir_ + "/run.qlog";
  const int complete = writeLog(log, 10);
  const auto r = runToCompletion({kRunlog, "summary", log}, {}, 30s);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("log ends in a truncated record: "));
  EXPECT_THAT(r.err, HasSubstr("bytes skipped (monitor killed?)"));
  EXPECT_THAT(r.out, HasSubstr("RunInfo: format 1, domain 97, host testhost"));
  EXPECT_THAT(r.out, HasSubstr("classic -> modified"));
  auto kv = quad::testing::parseKeyValues(r.out);
  EXPECT_EQ(kv["run_info"], "1");
  EXPECT_EQ(kv["records_written"], std::to_string(complete));
  EXPECT_EQ(kv["swap_events"], "1");
  EXPECT_EQ(kv["loop_samples_classic"], "20");
  EXPECT_EQ(kv["loop_latency_max_us_classic"], "100.0");
  EXPECT_EQ(kv["solve_samples_modified"], "30");
  EXPECT_EQ(kv["solve_time_p50_us_classic"], "20.0");
  EXPECT_EQ(kv["lost_samples"], "0");
  EXPECT_EQ(kv["deadline_misses"], "0");  // the cut record is not read
  // transient_s = 5 ms from the RunInfo config (the default would be 1 s: partial).
  EXPECT_THAT(r.out, HasSubstr("transient complete: 0.005 s, 6 samples"));
}

TEST_F(MonitorCli, CsvOfATruncatedLogWritesEveryFileWithHeaders) {
  const std::string log = dir_ + "/run.qlog";
  writeLog(log, 3);
  const std::string out = dir_ + "/csv/nested";
  const auto r = runToCompletion({kRunlog, "csv", log, out}, {}, 30s);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("log ends in a truncated record"));
  auto kv = quad::testing::parseKeyValues(r.out);
  EXPECT_EQ(kv["states_rows"], "50");
  EXPECT_EQ(kv["controls_rows"], "50");
  EXPECT_EQ(kv["loop_samples_rows"], "20");
  EXPECT_EQ(kv["status_rows"], "2");
  EXPECT_EQ(kv["run_info"], "1");

  const auto states = lines(out + "/states.csv");
  ASSERT_EQ(states.size(), 51u);
  EXPECT_THAT(states[0], HasSubstr("monitor_time_ns,vehicle_id,seq,sim_time_s,stamp_ns,x1,"));
  EXPECT_THAT(states[0], HasSubstr(",x12,u1,u2,u3,u4,answered_seq,flags,"));
  EXPECT_EQ(lines(out + "/controls.csv").size(), 51u);
  EXPECT_THAT(lines(out + "/controls.csv")[0], HasSubstr(",solve_time_ns,controller,"));
  EXPECT_EQ(lines(out + "/loop_samples.csv").size(), 21u);
  EXPECT_EQ(lines(out + "/status.csv").size(), 3u);
  EXPECT_EQ(lines(out + "/plant_reports.csv").size(), 2u);
  const auto events = lines(out + "/events.csv");
  ASSERT_EQ(events.size(), 1u);  // no derived record in a log written by hand: header only
  EXPECT_THAT(events[0], HasSubstr("monitor_time_ns,type,vehicle_id,kind,"));
}

// GIVEN a real monitor on a private domain with nothing else on it WHEN it is killed with
// SIGKILL THEN its log holds the RunInfo and quad_runlog reads it.
TEST_F(MonitorCli, RunLogOfAKilledMonitorIsReadable) {
  const std::string log = dir_ + "/killed.qlog";
  ChildProcess monitor;
  monitor.start({kMonitor, "--domain", kDomain, "--log", log}, {}, dir_ + "/mon.out",
                dir_ + "/mon.err");
  ASSERT_TRUE(quad::testing::waitForFileContains(dir_ + "/mon.err", "monitoring domain 97", 15s))
      << readFile(dir_ + "/mon.err");
  std::this_thread::sleep_for(1500ms);
  ASSERT_TRUE(monitor.running()) << readFile(dir_ + "/mon.err");
  EXPECT_EQ(monitor.killAndWait(10s), std::optional<int>(128 + SIGKILL));

  const auto r = runToCompletion({kRunlog, "summary", log}, {}, 30s);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("RunInfo: format 1, domain 97"));
  EXPECT_EQ(quad::testing::parseKeyValues(r.out)["run_info"], "1");
}

// GIVEN a real monitor WHEN it gets SIGINT THEN it exits 0 with the summary on stdout.
TEST_F(MonitorCli, SigintPrintsTheFinalSummaryAndExitsZero) {
  const std::string log = dir_ + "/stopped.qlog";
  const std::string config = dir_ + "/mon.pb.txt";
  std::ofstream(config) << "monitor { window_s: 0.2 every_nth_cycle: 20 }\n";
  ChildProcess monitor;
  monitor.start({kMonitor, "--domain", kDomain, "--config", config, "--log", log}, {},
                dir_ + "/mon.out", dir_ + "/mon.err");
  ASSERT_TRUE(quad::testing::waitForFileContains(dir_ + "/mon.err", "window 2:", 15s))
      << readFile(dir_ + "/mon.err");
  monitor.signal(SIGINT);
  ASSERT_EQ(monitor.waitFor(15s), std::optional<int>(0)) << readFile(dir_ + "/mon.err");
  const std::string out = readFile(dir_ + "/mon.out");
  EXPECT_THAT(out, HasSubstr("quad monitor summary"));
  auto kv = quad::testing::parseKeyValues(out);
  for (const char* key :
       {"loop_latency_p50_us_classic", "loop_latency_p99_us_classic", "loop_latency_max_us_classic",
        "solve_time_p50_us_modified", "solve_time_p99_us_modified", "deadline_misses",
        "lost_samples", "stale_controls", "loop_samples_dropped", "swap_events",
        "records_written"}) {
    EXPECT_EQ(kv.count(key), 1u) << key << "\n" << out;
  }
  EXPECT_EQ(kv["records_written"], "1");  // the RunInfo
  EXPECT_THAT(readFile(dir_ + "/mon.err"), HasSubstr("state and control of every 20-th cycle"));
  // The log's RunInfo carries the config text, so the replay uses the same settings.
  const auto r = runToCompletion({kRunlog, "summary", log}, {}, 30s);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
}

}  // namespace
