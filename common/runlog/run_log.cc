#include "common/runlog/run_log.h"

#include <fcntl.h>
#include <google/protobuf/io/coded_stream.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <stdexcept>
#include <system_error>

namespace quad::runlog {
namespace {

using google::protobuf::io::CodedOutputStream;

// A body is read in chunks of at most this size, so that a corrupt length prefix announcing
// gigabytes only allocates what the file actually holds.
constexpr std::size_t kReadChunkBytes = std::size_t{1} << 20;

// A length prefix is a varint32 of at most 5 bytes whose value is <= INT32_MAX (the writer's
// limit, and protobuf's for a message): 4 x 7 bits, then at most 3 bits in the 5th byte.
constexpr int kMaxLengthBytes = 5;
constexpr unsigned kMaxLastLengthByte = 0x07;

std::string seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", s);
  return buf;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// RunLogWriter

RunLogWriter::RunLogWriter(const std::string& path, double flush_period_s)
    : RunLogWriter(path, [flush_period_s] {
        RunLogWriterOptions o;
        o.flush_period_s = flush_period_s;
        return o;
      }()) {}

RunLogWriter::RunLogWriter(const std::string& path, const RunLogWriterOptions& options)
    : path_(path), options_(options) {
  if (std::isnan(options.flush_period_s) || options.flush_period_s < 0.0) {
    throw std::invalid_argument("RunLogWriter: flush_period_s = " +
                                std::to_string(options.flush_period_s) + ": must be >= 0 [s]");
  }
  if (options.max_buffer_bytes == 0) {
    throw std::invalid_argument("RunLogWriter: max_buffer_bytes must be >= 1");
  }
  if (!(options.retry_period_s > 0.0) || !std::isfinite(options.retry_period_s)) {
    throw std::invalid_argument(
        "RunLogWriter: retry_period_s = " + std::to_string(options.retry_period_s) +
        ": must be > 0 and finite [s]");
  }
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    const int err = errno;
    throw std::system_error(err, std::generic_category(),
                            "RunLogWriter: cannot open '" + path + "' for writing");
  }
  // A pipe or FIFO (e.g. --log /dev/stdout | ...) cannot be written at an offset: append there
  // (a torn record cannot be taken back from a pipe; the reader reports it as a torn tail).
  struct stat st {};
  seekable_ = ::fstat(fd_, &st) == 0 && S_ISREG(st.st_mode);
  last_flush_ = Clock::now();
}

RunLogWriter::~RunLogWriter() {
  try {
    flushFinal();
  } catch (...) {
    // A destructor must not throw; what could not be written is counted as dropped.
  }
  ::close(fd_);
}

bool RunLogWriter::write(const pb::Record& record) {
  // Serialized outside the lock into a per-thread buffer that keeps its capacity, so that
  // listener threads only contend for the append (and the occasional flush).
  thread_local std::string scratch;
  const std::size_t size = record.ByteSizeLong();
  if (size > static_cast<std::size_t>(INT_MAX)) {
    throw std::length_error("RunLogWriter: record of " + std::to_string(size) +
                            " bytes exceeds INT32_MAX, not written to '" + path_ + "'");
  }
  const auto size32 = static_cast<std::uint32_t>(size);
  const std::size_t header = CodedOutputStream::VarintSize32(size32);
  scratch.resize(header + size);
  auto* target = reinterpret_cast<std::uint8_t*>(scratch.data());
  target = CodedOutputStream::WriteVarint32ToArray(size32, target);
  record.SerializeWithCachedSizesToArray(target);

  std::lock_guard<std::mutex> lock(mutex_);
  if (scratch.size() >
      options_.max_buffer_bytes - std::min(buffer_.size(), options_.max_buffer_bytes)) {
    ++records_dropped_;
    return false;
  }
  buffer_.append(scratch);
  record_bytes_.push_back(static_cast<std::uint32_t>(scratch.size()));
  const Clock::time_point now = Clock::now();
  if ((buffer_.size() >= kFlushBufferBytes || dueLocked(now)) && mayRetryLocked(now)) {
    flushLocked(now);
  }
  return true;
}

void RunLogWriter::flush() {
  std::lock_guard<std::mutex> lock(mutex_);
  flushLocked(Clock::now());
}

void RunLogWriter::flushIfDue() {
  std::lock_guard<std::mutex> lock(mutex_);
  const Clock::time_point now = Clock::now();
  if (!buffer_.empty() && dueLocked(now) && mayRetryLocked(now)) {
    flushLocked(now);
  }
}

void RunLogWriter::flushFinal() {
  std::lock_guard<std::mutex> lock(mutex_);
  try {
    flushLocked(Clock::now());
  } catch (...) {
    records_dropped_ += record_bytes_.size();
    record_bytes_.clear();
    buffer_.clear();
    throw;
  }
}

std::uint64_t RunLogWriter::recordsWritten() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return records_written_;
}

std::uint64_t RunLogWriter::recordsBuffered() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return record_bytes_.size();
}

std::uint64_t RunLogWriter::recordsDropped() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return records_dropped_;
}

std::uint64_t RunLogWriter::writeFailures() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return write_failures_;
}

bool RunLogWriter::dueLocked(Clock::time_point now) const {
  return std::chrono::duration<double>(now - last_flush_).count() >= options_.flush_period_s;
}

bool RunLogWriter::mayRetryLocked(Clock::time_point now) const {
  return !failing_ || now >= retry_at_;
}

void RunLogWriter::flushLocked(Clock::time_point now) {
  std::size_t done = 0;
  int err = 0;
  while (done < buffer_.size()) {
    const off_t at = file_bytes_ + static_cast<off_t>(done);
    const ssize_t n = options_.write_at
                          ? options_.write_at(fd_, buffer_.data() + done, buffer_.size() - done, at)
                          : seekable_
                              ? ::pwrite(fd_, buffer_.data() + done, buffer_.size() - done, at)
                              : ::write(fd_, buffer_.data() + done, buffer_.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      err = n < 0 ? errno : EIO;  // 0 bytes for a non-empty write: no progress possible
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  // The records the kernel took whole are written; a record cut short is not.
  std::size_t whole = 0;
  std::size_t records = 0;
  while (records < record_bytes_.size() && whole + record_bytes_[records] <= done) {
    whole += record_bytes_[records];
    ++records;
  }
  records_written_ += records;
  file_bytes_ += static_cast<off_t>(whole);
  record_bytes_.erase(record_bytes_.begin(),
                      record_bytes_.begin() + static_cast<std::ptrdiff_t>(records));
  buffer_.erase(0, whole);
  last_flush_ = now;
  if (err == 0) {
    failing_ = false;
    return;
  }
  // Never leave a torn record in the file: cut it off again (the next write starts at
  // file_bytes_ anyway, with the same record, so if even this fails the bytes are rewritten).
  if (seekable_ && done > whole && ::ftruncate(fd_, file_bytes_) != 0) {
    // Shrinking needs no space; should it fail, the rewrite covers the same bytes.
  }
  failing_ = true;
  ++write_failures_;
  retry_at_ = now + std::chrono::duration_cast<Clock::duration>(
                        std::chrono::duration<double>(options_.retry_period_s));
  throw std::system_error(
      err, std::generic_category(),
      "RunLogWriter: write to '" + path_ + "' failed (" + std::to_string(record_bytes_.size()) +
          " records buffered, " + std::to_string(records_dropped_) +
          " dropped so far; next attempt in " + seconds(options_.retry_period_s) + " s)");
}

// ---------------------------------------------------------------------------------------------
// RunLogReader

RunLogReader::RunLogReader(const std::string& path) : path_(path) {
  file_ = std::fopen(path.c_str(), "rbe");  // "e": O_CLOEXEC (glibc)
  if (file_ == nullptr) {
    const int err = errno;
    throw std::system_error(err, std::generic_category(),
                            "RunLogReader: cannot open '" + path + "' for reading");
  }
}

RunLogReader::~RunLogReader() {
  std::fclose(file_);
}

bool RunLogReader::next(pb::Record* out) {
  truncated_tail_ = false;
  bytes_skipped_ = 0;
  for (;;) {
    switch (readOne(out)) {
      case Step::kRecord: ++records_read_; return true;
      case Step::kCorrupt: ++corrupt_records_; break;
      case Step::kEnd:
        // Clear EOF so that a later next() sees data appended in the meantime.
        std::clearerr(file_);
        out->Clear();
        return false;
      case Step::kTruncated:
        truncated_tail_ = true;
        rewindToRecordStart();
        out->Clear();
        return false;
    }
  }
}

RunLogReader::Step RunLogReader::readOne(pb::Record* out) {
  // Length prefix.
  std::uint32_t length = 0;
  int header = 0;
  for (;;) {
    const int c = std::getc(file_);
    if (c == EOF) {
      if (std::ferror(file_) != 0) {
        throwReadError("read");
      }
      if (header == 0) {
        return Step::kEnd;
      }
      bytes_skipped_ = static_cast<std::uint64_t>(header);
      return Step::kTruncated;
    }
    const auto byte = static_cast<unsigned>(c);
    if (header == kMaxLengthBytes - 1 && byte > kMaxLastLengthByte) {
      // Not a length this format can hold: nothing after it can be trusted.
      struct stat st {};
      if (::fstat(::fileno(file_), &st) != 0) {
        throwReadError("fstat");
      }
      const auto size = static_cast<std::uint64_t>(st.st_size);
      bytes_skipped_ = size > offset_ ? size - offset_ : 0;
      return Step::kTruncated;
    }
    length |= static_cast<std::uint32_t>(byte & 0x7Fu) << (7 * header);
    ++header;
    if ((byte & 0x80u) == 0) {
      break;
    }
  }

  // Body, in chunks (see kReadChunkBytes).
  std::size_t have = 0;
  while (have < length) {
    const std::size_t chunk = std::min<std::size_t>(length - have, kReadChunkBytes);
    body_.resize(have + chunk);
    const std::size_t got = std::fread(&body_[have], 1, chunk, file_);
    have += got;
    if (got < chunk) {
      if (std::ferror(file_) != 0) {
        throwReadError("read");
      }
      bytes_skipped_ = static_cast<std::uint64_t>(header) + have;
      return Step::kTruncated;
    }
  }
  offset_ += static_cast<std::uint64_t>(header) + length;
  // length <= INT32_MAX, checked on the prefix.
  return out->ParseFromArray(body_.data(), static_cast<int>(length)) ? Step::kRecord
                                                                     : Step::kCorrupt;
}

void RunLogReader::rewindToRecordStart() {
  if (::fseeko(file_, static_cast<off_t>(offset_), SEEK_SET) != 0) {
    throwReadError("seek");
  }
}

void RunLogReader::throwReadError(const char* what) const {
  const int err = errno;
  throw std::system_error(err, std::generic_category(),
                          std::string("RunLogReader: ") + what + " of '" + path_ + "' failed");
}

}  // namespace quad::runlog
