#include "services/monitor/recorder.h"

#include <spdlog/spdlog.h>

#include "services/runtime/clock.h"
#include "services/runtime/summary.h"

namespace quad::monitor {

void Recorder::handle(const runlog::pb::Record& record) {
  std::lock_guard<std::mutex> lock(mutex_);
  uint32_t refused_vehicle = 0;
  if (stats_->add(record, &refused_vehicle)) {
    writeLocked(record);
  } else {
    uint64_t suppressed = 0;
    if (vehicle_log_.allow(services::steadyNowNs(), &suppressed)) {
      spdlog::warn(
          "sample of vehicle {} dropped: monitor.max_vehicles = {} vehicles are tracked already "
          "({} samples of {} vehicles refused so far)",
          refused_vehicle, stats_->options().max_vehicles, stats_->vehiclesRefusedSamples(),
          stats_->vehiclesRefused());
    }
  }
  drainLocked();
}

std::string Recorder::windowLine() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::string line = stats_->windowLine();
  drainLocked();
  return line;
}

void Recorder::flushIfDue() {
  std::lock_guard<std::mutex> lock(mutex_);
  try {
    writer_->flushIfDue();
  } catch (const std::exception& e) {
    reportWriteError(e);
  }
}

std::string Recorder::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  stats_->finish();
  drainLocked();
  try {
    writer_->flushFinal();
  } catch (const std::exception& e) {
    spdlog::error("run log: last flush: {}", e.what());
  }
  services::KeyValueSummary log;
  log.count("records_dropped", writer_->recordsDropped())
      .count("log_write_failures", writer_->writeFailures());
  return stats_->finalSummary() + "\n" + stats_->keyValues(writer_->recordsWritten()) + log.str();
}

uint64_t Recorder::recordsDropped() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return writer_->recordsDropped() + writer_->recordsBuffered();
}

void Recorder::writeLocked(const runlog::pb::Record& record) {
  try {
    if (!writer_->write(record)) {
      uint64_t suppressed = 0;
      if (drop_log_.allow(services::steadyNowNs(), &suppressed)) {
        spdlog::error(
            "run log: '{}' is not being written and its buffer is full: {} records "
            "dropped so far",
            writer_->path(), writer_->recordsDropped());
      }
    }
  } catch (const std::exception& e) {
    reportWriteError(e);
  }
}

void Recorder::drainLocked() {
  stats_->drainDerived([this](const runlog::pb::Record& r) { writeLocked(r); });
}

void Recorder::reportWriteError(const std::exception& e) {
  uint64_t suppressed = 0;
  if (error_log_.allow(services::steadyNowNs(), &suppressed)) {
    spdlog::error("run log: {} ({} failed writes so far)", e.what(), writer_->writeFailures());
  }
}

}  // namespace quad::monitor
