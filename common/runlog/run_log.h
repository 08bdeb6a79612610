#pragma once

// The monitor's durable run log: a file of length-delimited quad.runlog.pb.Record messages
// (common/runlog/runlog.proto), each a varint32 byte count followed by the serialized record,
// the format of google::protobuf::util::SerializeDelimitedToOstream and
// ParseDelimitedFromCodedStream (protobuf 3.21 delimited_message_util.h).
//
// Durability: RunLogWriter keeps records in a user-space buffer and hands them to the kernel
// with write(2) when it flushes. Flushed data survives a crash or SIGKILL of the writer process
// (it is in the kernel page cache); it does not survive a power loss or kernel crash (no fsync).
// Unflushed data is lost with the process. A crash during a flush leaves at most a partial last
// record, which RunLogReader reports through truncatedTail() and otherwise ignores.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>

#include "common/runlog/runlog.pb.h"

namespace quad::runlog {

/// RunInfo.format_version written by this code.
inline constexpr std::uint32_t kFormatVersion = 1;

/// RunLogWriter flushes whenever at least this many bytes are buffered, whatever its period.
inline constexpr std::size_t kFlushBufferBytes = std::size_t{1} << 20;

/// Appends records to a run log file. Thread-safe: the monitor writes from several DDS listener
/// threads. Each write() serializes outside the lock and appends under it; a flush calls
/// write(2) under the lock (microseconds into the page cache).
///
/// Flush policy: write() flushes when at least flush_period_s has passed since the last flush,
/// so a record is handed to the kernel at the latest by the first write() after the period has
/// run out. There is no timer thread: a monitor that may fall idle calls flushIfDue() from its
/// periodic loop so that the last records do not stay buffered. flush_period_s = 0 flushes
/// every record; +infinity flushes only on flush() and destruction. Independently of the
/// period, write() also flushes once kFlushBufferBytes are buffered, which bounds the memory
/// and the data a crash can lose.
class RunLogWriter {
 public:
  /// Creates or truncates the file at path.
  /// @throws std::invalid_argument if flush_period_s is NaN or negative.
  /// @throws std::system_error (a std::runtime_error) if the file cannot be opened; what()
  ///   names the path and the strerror text.
  explicit RunLogWriter(const std::string& path, double flush_period_s);
  /// Flushes (errors are swallowed) and closes the file.
  ~RunLogWriter();

  RunLogWriter(const RunLogWriter&) = delete;
  RunLogWriter& operator=(const RunLogWriter&) = delete;

  /// Appends one record (varint32 length + bytes), then flushes if the period has run out.
  /// @throws std::length_error if the record serializes to more than INT32_MAX bytes (nothing
  ///   is written).
  /// @throws std::system_error if the flush fails (e.g. ENOSPC); the record was buffered and the
  ///   bytes the kernel did not take stay buffered for the next flush.
  void write(const pb::Record& record);

  /// Hands every buffered byte to the kernel. @throws std::system_error as write().
  void flush();

  /// Flushes if there is buffered data and at least flush_period_s has passed since the last
  /// flush. @throws std::system_error as write().
  void flushIfDue();

  /// Records accepted by write() so far (flushed or still buffered).
  std::uint64_t recordsWritten() const;

  const std::string& path() const { return path_; }

 private:
  using Clock = std::chrono::steady_clock;

  bool dueLocked(Clock::time_point now) const;
  void flushLocked(Clock::time_point now);

  const std::string path_;
  const double flush_period_s_;
  int fd_ = -1;

  mutable std::mutex mutex_;
  std::string buffer_;  // serialized records not yet handed to the kernel
  Clock::time_point last_flush_;
  std::uint64_t records_written_ = 0;
};

/// Reads a run log sequentially. Never throws on the content of the file: a truncated last
/// record ends the read cleanly, a record whose body does not parse is skipped and counted.
/// Not thread-safe (one reader per thread).
///
/// Reading a file that is still being written is supported: after next() has returned false
/// (at the end of the data or before a partial last record), a later next() resumes from the
/// first unread record and returns the records appended since.
class RunLogReader {
 public:
  /// @throws std::system_error (a std::runtime_error) if the file cannot be opened; what()
  ///   names the path and the strerror text.
  explicit RunLogReader(const std::string& path);
  ~RunLogReader();

  RunLogReader(const RunLogReader&) = delete;
  RunLogReader& operator=(const RunLogReader&) = delete;

  /// Reads the next record that parses into *out (out must not be null) and returns true;
  /// returns false, with *out cleared, when no complete record is left.
  /// @throws std::system_error only on an I/O error of the file (EIO), never on its content.
  bool next(pb::Record* out);

  /// True when the most recent next() returned false because of a partial record: a length
  /// prefix cut short, a body shorter than its length, or a malformed length prefix (more than
  /// 5 varint bytes or a length above INT32_MAX), after which nothing can be resynchronized.
  bool truncatedTail() const { return truncated_tail_; }
  /// Bytes from the start of that partial record to the end of the file (0 if none).
  std::uint64_t bytesSkipped() const { return bytes_skipped_; }
  /// Records whose length prefix was valid but whose body failed to parse (skipped).
  std::uint64_t corruptRecords() const { return corrupt_records_; }
  /// Records returned by next() so far.
  std::uint64_t recordsRead() const { return records_read_; }

  const std::string& path() const { return path_; }

 private:
  enum class Step { kRecord, kCorrupt, kEnd, kTruncated };

  Step readOne(pb::Record* out);
  void rewindToRecordStart();
  [[noreturn]] void throwReadError(const char* what) const;

  const std::string path_;
  std::FILE* file_ = nullptr;
  std::uint64_t offset_ = 0;  // file offset of the first byte after the last complete record
  std::string body_;          // reused body buffer

  bool truncated_tail_ = false;
  std::uint64_t bytes_skipped_ = 0;
  std::uint64_t corrupt_records_ = 0;
  std::uint64_t records_read_ = 0;
};

}  // namespace quad::runlog
