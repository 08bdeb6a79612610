#pragma once

// Serializes the monitor's DDS callbacks: each record is appended to the run log and fed to the
// aggregator under one mutex, so that `quad_runlog summary LOG` replays exactly what the live
// monitor aggregated. A write error is counted and logged at most once a second; the monitor
// keeps running.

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
  /// Closes the open transients; returns the summary table and the key=value lines.
  std::string finish();
  uint64_t writeErrors() const;

 private:
  void writeLocked(const runlog::pb::Record& record);
  void drainLocked();
  void reportWriteError(const std::exception& e);

  mutable std::mutex mutex_;
  runlog::RunLogWriter* writer_;
  MonitorStats* stats_;
  uint64_t write_errors_ = 0;
  services::RateLimiter error_log_;
};

}  // namespace quad::monitor
