#pragma once

// Serializes the monitor's DDS callbacks: each record is fed to the aggregator and appended to
// the run log under one mutex, so that `quad_runlog summary LOG` replays exactly what the live
// monitor aggregated. A record of a vehicle the aggregator refuses (monitor.max_vehicles
// reached) is counted there and not logged. A write error or a record dropped by the writer's
// full buffer is logged at most once a second; the monitor keeps running.

#include <cstdint>
#include <exception>
#include <mutex>
#include <string>

#include "common/runlog/run_log.h"
#include "services/monitor/monitor_stats.h"
#include "services/runtime/rate_limit.h"

namespace quad::monitor {

class Recorder {
 public:
  Recorder(runlog::RunLogWriter* writer, MonitorStats* stats) : writer_(writer), stats_(stats) {}

  /// Any thread.
  void handle(const runlog::pb::Record& record);
  /// The statistics line of the window since the previous call.
  std::string windowLine();
  void flushIfDue();
  /// Closes the open transients, makes the last flush (RunLogWriter::flushFinal), and returns
  /// the summary table and the key=value lines, with the run log's counts after that flush:
  /// records_written (records in the file), records_dropped, log_write_failures.
  std::string finish();
  /// Records given to the writer and not in the file (after finish(): lost).
  uint64_t recordsDropped() const;

 private:
  void writeLocked(const runlog::pb::Record& record);
  void drainLocked();
  void reportWriteError(const std::exception& e);

  mutable std::mutex mutex_;
  runlog::RunLogWriter* writer_;
  MonitorStats* stats_;
  services::RateLimiter error_log_;
  services::RateLimiter drop_log_;
  services::RateLimiter vehicle_log_;
};

}  // namespace quad::monitor
