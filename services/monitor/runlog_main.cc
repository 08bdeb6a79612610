// quad_runlog: reads a monitor run log (common/runlog/runlog.proto) offline.
//   quad_runlog summary LOG      replays the log into MonitorStats: the monitor's own summary
//   quad_runlog csv LOG OUTDIR   one CSV file per record kind

#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/config/system_config.h"
#include "common/runlog/run_log.h"
#include "services/monitor/monitor_stats.h"
#include "services/runtime/cli.h"
#include "services/runtime/files.h"
#include "services/runtime/startup.h"
#include "services/runtime/summary.h"

namespace {

namespace pb = quad::runlog::pb;
using quad::runlog::RunLogReader;

constexpr const char* kUsage = R"(usage: quad_runlog summary LOG
       quad_runlog csv LOG OUTDIR

Reads a run log written by quad_monitor (length-delimited quad.runlog.pb.Record messages, see
common/runlog/runlog.proto).

  summary LOG       replays the log through the monitor's aggregator and prints the same final
                    summary table and key=value lines as quad_monitor (records_written = records
                    read). The monitor settings (every_nth_cycle, transient_s) come from the config
                    text in the log's RunInfo. Swaps and transients are recomputed from the
                    recorded samples; a transient still open at the end is reported as partial.
  csv LOG OUTDIR    writes OUTDIR/states.csv, controls.csv, loop_samples.csv, status.csv,
                    plant_reports.csv and events.csv (swap events, transients and monitor
                    events), each with a header row; OUTDIR is created if missing. Prints
                    key=value row counts.
  -h, --help        this text

Times are integers [ns] (monitor_time_ns, source_time_ns, reception_time_ns: system clocks,
ns since the Unix epoch; stamp_ns: plant steady clock); other numbers use %.17g.

A log whose last record is cut short (monitor killed during a write) is read up to that record;
a warning on stderr says how many bytes were skipped, and the exit status stays 0. An empty
LOG is a warning (exit 0). A LOG that does not start with a RunInfo record of format 1 (random
bytes, another file) is not a run log: exit 2, naming the file and why.

Exit status: 0 on success, 1 if LOG cannot be read or OUTDIR cannot be written, 2 on bad usage
or a LOG that is not a run log.
)";

/// Options of the run from the log's RunInfo config text (defaults if unparsable).
quad::monitor::MonitorStatsOptions optionsFrom(const pb::Record& first) {
  quad::monitor::MonitorStatsOptions options;
  try {
    const auto config =
        quad::config::parseSystemConfig(first.run_info().config_text(), "RunInfo.config_text");
    options.every_nth_cycle = config.monitor.every_nth_cycle;
    options.transient_s = config.monitor.transient_s;
    options.max_vehicles = config.monitor.max_vehicles;
    options.own_vehicle_id = config.vehicle_id;
  } catch (const quad::config::ConfigError& e) {
    std::cerr << "quad_runlog: warning: the RunInfo config does not parse, using the default "
                 "monitor settings:\n"
              << e.what() << "\n";
  }
  return options;
}

/// Opens the log and reads its first record into *first. A run log starts with a RunInfo
/// record of kFormatVersion (quad_monitor writes and flushes it before anything else).
/// Returns false for an empty file (warned). Throws UsageError "'<path>' is not a run log:
/// <why>" for any other file whose start is not such a record.
bool readFirstRecord(RunLogReader& reader, pb::Record* first) {
  const std::string& path = reader.path();
  const std::string not_a_log = "'" + path + "' is not a run log: ";
  const bool any = reader.next(first);
  if (reader.corruptRecords() > 0) {
    throw quad::services::UsageError(not_a_log + "its first record does not parse");
  }
  if (!any) {
    if (reader.truncatedTail()) {
      throw quad::services::UsageError(
          not_a_log + "its " + std::to_string(reader.bytesSkipped()) +
          " bytes hold no whole record (no valid length prefix and body)");
    }
    std::cerr << "quad_runlog: warning: '" << path << "' is empty: it holds no record\n";
    return false;
  }
  if (!first->has_run_info()) {
    throw quad::services::UsageError(not_a_log +
                                     "its first record is not a RunInfo (a monitor's log starts "
                                     "with one)");
  }
  if (first->run_info().format_version() != quad::runlog::kFormatVersion) {
    throw quad::services::UsageError(
        not_a_log +
        "RunInfo.format_version = " + std::to_string(first->run_info().format_version()) +
        ", this reader reads version " + std::to_string(quad::runlog::kFormatVersion));
  }
  return true;
}

void warnTail(const RunLogReader& reader) {
  if (reader.truncatedTail()) {
    std::cerr << "quad_runlog: warning: log ends in a truncated record: " << reader.bytesSkipped()
              << " bytes skipped (monitor killed?)\n";
  }
  if (reader.corruptRecords() > 0) {
    std::cerr << "quad_runlog: warning: " << reader.corruptRecords()
              << " corrupt records skipped\n";
  }
}

int summary(const std::string& path) {
  RunLogReader reader(path);
  pb::Record record;
  const bool any = readFirstRecord(reader, &record);
  quad::monitor::MonitorStats stats(any ? optionsFrom(record)
                                        : quad::monitor::MonitorStatsOptions{});
  if (any) {
    do {
      stats.add(record);
    } while (reader.next(&record));
  }
  stats.finish();
  warnTail(reader);
  std::cout << stats.finalSummary() << "\n" << stats.keyValues(reader.recordsRead());
  return 0;
}

// ---------------------------------------------------------------------------------------------
// CSV

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

/// RFC 4180 field: quoted when it holds a comma, quote or line break.
std::string text(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

const char* controllerName(pb::ControllerType c) {
  return quad::monitor::controllerName(static_cast<int>(c));
}

class CsvFile {
 public:
  CsvFile(const std::string& dir, const std::string& name, const std::string& header)
      : path_(dir + "/" + name), f_(path_) {
    if (!f_) throw std::runtime_error("cannot write '" + path_ + "': " + std::strerror(errno));
    f_ << header << "\n";
  }
  /// Writes one row from comma-joined fields.
  void row(const std::vector<std::string>& fields) {
    for (std::size_t i = 0; i < fields.size(); ++i) {
      if (i > 0) f_ << ',';
      f_ << fields[i];
    }
    f_ << '\n';
    ++rows_;
  }
  void close() {
    f_.flush();
    if (!f_) throw std::runtime_error("error writing '" + path_ + "'");
    f_.close();
  }
  uint64_t rows() const { return rows_; }

 private:
  std::string path_;
  std::ofstream f_;
  uint64_t rows_ = 0;
};

template <typename Repeated>
void appendAll(std::vector<std::string>* fields, const Repeated& values, int n) {
  for (int i = 0; i < n; ++i) fields->push_back(i < values.size() ? num(values.Get(i)) : "");
}

std::string header(const std::string& prefix, const char* name, int n, const std::string& rest) {
  std::string h = prefix;
  for (int i = 1; i <= n; ++i) h += "," + std::string(name) + std::to_string(i);
  return h + rest;
}

int csv(const std::string& path, const std::string& outdir) {
  RunLogReader reader(path);  // first: a missing log is reported before anything is created
  pb::Record r;
  bool have = readFirstRecord(reader, &r);  // and a file that is not a run log
  quad::services::createDirectories(outdir);
  CsvFile states(outdir, "states.csv",
                 header("monitor_time_ns,vehicle_id,seq,sim_time_s,stamp_ns", "x", 12, "") +
                     header("", "u", 4, ",answered_seq,flags,source_time_ns,reception_time_ns"));
  CsvFile controls(outdir, "controls.csv",
                   header("monitor_time_ns,vehicle_id,state_seq,state_stamp_ns,"
                          "state_source_time_ns,state_reception_time_ns",
                          "u", 4,
                          ",solve_time_ns,controller,law_generation,cycle,source_time_ns,"
                          "reception_time_ns"));
  CsvFile loops(outdir, "loop_samples.csv",
                "monitor_time_ns,vehicle_id,report_index,seq,loop_latency_ns,control_one_way_ns,"
                "solve_time_ns,controller,late,one_way_to_controller_ns,one_way_to_plant_ns");
  CsvFile status(outdir, "status.csv",
                 header(header("monitor_time_ns,vehicle_id,active_controller,law_generation,"
                               "active_since_seq,active_since_valid",
                               "q", 6, ""),
                        "r", 3,
                        ",last_request_id,last_request_result,last_request_message,"
                        "states_received,controls_published,states_rejected,solve_failures,"
                        "seq_gaps,swaps_applied,swaps_rejected,stamp_ns,source_time_ns,"
                        "reception_time_ns,deadline_misses,dds_deadline_misses"));
  CsvFile reports(outdir, "plant_reports.csv",
                  "monitor_time_ns,vehicle_id,report_index,samples,cycles,controls_on_time,"
                  "controls_late,controls_missing,controls_duplicate,controls_rejected,"
                  "samples_dropped,failsafe_entries,failsafe_cycles,failsafe_active,overruns,"
                  "deadline_misses,sim_time_s,source_time_ns,reception_time_ns,"
                  "dds_deadline_misses");
  // type: swap | transient | event. Columns that do not apply to a type are empty.
  CsvFile events(outdir, "events.csv",
                 "monitor_time_ns,type,vehicle_id,kind,from_controller,to_controller,since_seq,"
                 "law_generation,request_id,duration_s,cost,peak_attitude_deviation_rad,samples,"
                 "count,detail");
  uint64_t run_infos = 0;

  std::vector<std::string> f;
  auto s = [](auto v) { return std::to_string(v); };
  for (; have; have = reader.next(&r)) {
    f.clear();
    const std::string t = s(r.monitor_time_ns());
    switch (r.body_case()) {
      case pb::Record::kRunInfo: ++run_infos; break;
      case pb::Record::kState: {
        const auto& m = r.state();
        f = {t, s(m.vehicle_id()), s(m.seq()), num(m.sim_time_s()), s(m.stamp_ns())};
        appendAll(&f, m.x(), 12);
        appendAll(&f, m.u_applied(), 4);
        f.insert(f.end(), {s(m.answered_seq()), s(m.flags()), s(m.source_time_ns()),
                           s(m.reception_time_ns())});
        states.row(f);
        break;
      }
      case pb::Record::kControl: {
        const auto& m = r.control();
        f = {t,
             s(m.vehicle_id()),
             s(m.state_seq()),
             s(m.state_stamp_ns()),
             s(m.state_source_time_ns()),
             s(m.state_reception_time_ns())};
        appendAll(&f, m.u(), 4);
        f.insert(f.end(),
                 {s(m.solve_time_ns()), controllerName(m.controller()), s(m.law_generation()),
                  s(m.cycle()), s(m.source_time_ns()), s(m.reception_time_ns())});
        controls.row(f);
        break;
      }
      case pb::Record::kStatus: {
        const auto& m = r.status();
        f = {t,
             s(m.vehicle_id()),
             text(m.active_controller()),
             s(m.law_generation()),
             s(m.active_since_seq()),
             m.active_since_valid() ? "1" : "0"};
        appendAll(&f, m.q_diag(), 6);
        appendAll(&f, m.r_diag(), 3);
        f.insert(f.end(), {s(m.last_request_id()), s(m.last_request_result()),
                           text(m.last_request_message()), s(m.states_received()),
                           s(m.controls_published()), s(m.states_rejected()), s(m.solve_failures()),
                           s(m.seq_gaps()), s(m.swaps_applied()), s(m.swaps_rejected()),
                           s(m.stamp_ns()), s(m.source_time_ns()), s(m.reception_time_ns()),
                           s(m.deadline_misses()), s(m.dds_deadline_misses())});
        status.row(f);
        break;
      }
      case pb::Record::kPlantReport: {
        const auto& m = r.plant_report();
        for (const auto& ls : m.samples()) {
          loops.row({t, s(m.vehicle_id()), s(m.report_index()), s(ls.seq()),
                     s(ls.loop_latency_ns()), s(ls.control_one_way_ns()), s(ls.solve_time_ns()),
                     controllerName(ls.controller()), ls.late() ? "1" : "0",
                     ls.has_one_way_to_controller_ns() ? s(ls.one_way_to_controller_ns()) : "",
                     ls.has_one_way_to_plant_ns() ? s(ls.one_way_to_plant_ns()) : ""});
        }
        reports.row({t,
                     s(m.vehicle_id()),
                     s(m.report_index()),
                     s(m.samples_size()),
                     s(m.cycles()),
                     s(m.controls_on_time()),
                     s(m.controls_late()),
                     s(m.controls_missing()),
                     s(m.controls_duplicate()),
                     s(m.controls_rejected()),
                     s(m.samples_dropped()),
                     s(m.failsafe_entries()),
                     s(m.failsafe_cycles()),
                     m.failsafe_active() ? "1" : "0",
                     s(m.overruns()),
                     s(m.deadline_misses()),
                     num(m.sim_time_s()),
                     s(m.source_time_ns()),
                     s(m.reception_time_ns()),
                     s(m.dds_deadline_misses())});
        break;
      }
      case pb::Record::kSwap: {
        const auto& m = r.swap();
        events.row({t, "swap", s(m.vehicle_id()), "", text(m.from_controller()),
                    text(m.to_controller()), s(m.since_seq()), s(m.law_generation()),
                    s(m.request_id()), "", "", "", "", "", ""});
        break;
      }
      case pb::Record::kTransient: {
        const auto& m = r.transient();
        events.row({t, "transient", s(m.vehicle_id()), "", "", text(m.controller()),
                    s(m.since_seq()), "", "", num(m.duration_s()), num(m.cost()),
                    num(m.peak_attitude_deviation_rad()), s(m.samples()), "", ""});
        break;
      }
      case pb::Record::kEvent: {
        const auto& m = r.event();
        events.row({t, "event", s(m.vehicle_id()), text(m.kind()), "", "", "", "", "", "", "", "",
                    "", s(m.count()), text(m.detail())});
        break;
      }
      case pb::Record::BODY_NOT_SET: break;
    }
  }
  for (CsvFile* file : {&states, &controls, &loops, &status, &reports, &events}) file->close();
  warnTail(reader);
  if (run_infos == 0) std::cerr << "quad_runlog: warning: the log holds no RunInfo record\n";
  quad::services::KeyValueSummary kv;
  kv.count("records_read", reader.recordsRead())
      .count("run_info", run_infos)
      .count("states_rows", states.rows())
      .count("controls_rows", controls.rows())
      .count("loop_samples_rows", loops.rows())
      .count("status_rows", status.rows())
      .count("plant_reports_rows", reports.rows())
      .count("events_rows", events.rows());
  kv.print(stdout);
  return 0;
}

}  // namespace

static int run(int argc, char** argv) {
  quad::services::ArgParser args("quad_runlog", kUsage);
  std::vector<std::string> words;
  args.positional(&words);
  args.parse(argc, argv);
  if (words.empty()) args.fail("missing command: summary or csv");
  const std::string& command = words[0];
  if (command == "summary") {
    if (words.size() != 2) args.fail("usage: quad_runlog summary LOG");
  } else if (command == "csv") {
    if (words.size() != 3) args.fail("usage: quad_runlog csv LOG OUTDIR");
  } else {
    args.fail("unknown command '" + command + "': use summary or csv");
  }
  return command == "summary" ? summary(words[1]) : csv(words[1], words[2]);
}

int main(int argc, char** argv) {
  return quad::services::runMain(
      "quad_runlog", [&] { return run(argc, argv); }, quad::services::Signals::kDefault);
}
