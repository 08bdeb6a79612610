#include "services/monitor/recorder.h"

#include <spdlog/spdlog.h>

#include "services/runtime/clock.h"

namespace quad::monitor {

void Recorder::handle(const runlog::pb::Record& record) {
  std::lock_guard<std::mutex> lock(mutex_);
  writeLocked(record);
  stats_->add(record);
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
  return stats_->finalSummary() + "\n" + stats_->keyValues(writer_->recordsWritten());
}

uint64_t Recorder::writeErrors() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return write_errors_;
}

void Recorder::writeLocked(const runlog::pb::Record& record) {
  try {
    writer_->write(record);
  } catch (const std::exception& e) {
    reportWriteError(e);
  }
}

void Recorder::drainLocked() {
  stats_->drainDerived([this](const runlog::pb::Record& r) { writeLocked(r); });
}

void Recorder::reportWriteError(const std::exception& e) {
  ++write_errors_;
  uint64_t suppressed = 0;
  if (error_log_.allow(services::steadyNowNs(), &suppressed)) {
    spdlog::error("run log: {} ({} errors so far)", e.what(), write_errors_);
  }
}

}  // namespace quad::monitor
