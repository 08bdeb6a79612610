#include "services/plant/trajectory_writer.h"

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "services/contract/codes.h"

namespace quad::plant {

namespace {
constexpr std::size_t kIoBufferBytes = 1 << 20;
}  // namespace

const char* controllerName(uint8_t controller) {
  const auto law = contract::lawFromCode(controller);
  return law ? control::toString(*law) : "none";
}

std::string trajectoryCsvHeader() {
  std::string h = "seq,t";
  for (int i = 1; i <= 12; ++i) h += ",x" + std::to_string(i);
  for (int i = 1; i <= 4; ++i) h += ",u" + std::to_string(i);
  h += ",answered_seq,controller,failsafe";
  return h;
}

TrajectoryWriter::TrajectoryWriter(const std::string& path, uint64_t expected_rows)
    : path_(path), io_buffer_(kIoBufferBytes) {
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr) {
    throw std::runtime_error("cannot write '" + path + "': " + std::strerror(errno));
  }
  std::setvbuf(file_, io_buffer_.data(), _IOFBF, io_buffer_.size());
  buffered_ = expected_rows > 0 && expected_rows <= kMaxBufferedRows;
  if (buffered_) rows_.reserve(static_cast<std::size_t>(expected_rows));
  std::fprintf(file_, "%s\n", trajectoryCsvHeader().c_str());
}

TrajectoryWriter::~TrajectoryWriter() {
  if (file_ != nullptr) {
    try {
      close();
    } catch (const std::exception&) {
      // Destructors do not throw; close() explicitly to see the error.
    }
  }
}

void TrajectoryWriter::append(const TrajectoryRow& row) {
  if (file_ == nullptr) return;
  if (!buffered_) {
    writeRow(row);
    return;
  }
  // More rows than announced (should not happen): write what is held, then go on streaming.
  if (rows_.size() == rows_.capacity()) {
    flushRows();
    buffered_ = false;
    writeRow(row);
    return;
  }
  rows_.push_back(row);
}

void TrajectoryWriter::writeRow(const TrajectoryRow& row) {
  std::fprintf(file_, "%llu,%.17g", static_cast<unsigned long long>(row.seq), row.t);
  for (int i = 0; i < 12; ++i) std::fprintf(file_, ",%.17g", row.x(i));
  for (int i = 0; i < 4; ++i) std::fprintf(file_, ",%.17g", row.u(i));
  std::fprintf(file_, ",%lld,%s,%d\n", static_cast<long long>(row.answered_seq),
               controllerName(row.controller), row.failsafe ? 1 : 0);
  ++rows_written_;
}

void TrajectoryWriter::flushRows() {
  for (const auto& r : rows_) writeRow(r);
  rows_.clear();
}

void TrajectoryWriter::close() {
  if (file_ == nullptr) return;
  flushRows();
  const bool write_error = std::ferror(file_) != 0;
  const int close_status = std::fclose(file_);
  file_ = nullptr;
  if (write_error || close_status != 0) {
    throw std::runtime_error("error writing '" + path_ + "': " + std::strerror(errno));
  }
}

}  // namespace quad::plant
