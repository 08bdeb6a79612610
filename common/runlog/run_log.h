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
// record, which RunLogReader reports through truncatedTail() and otherwise ignores. A failed
// write (disk full) never leaves one: see RunLogWriter.

#include <sys/types.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <functional>
#include <mutex>
#include <string>

#include "common/runlog/runlog.pb.h"

namespace quad::runlog {

/// RunInfo.format_version written by this code.
inline constexpr std::uint32_t kFormatVersion = 1;

/// RunLogWriter flushes whenever at least this many bytes are buffered, whatever its period.
inline constexpr std::size_t kFlushBufferBytes = std::size_t{1} << 20;

/// Default bound of RunLogWriter's buffer while the file cannot be written (e.g. disk full):
/// records that do not fit are dropped and counted.
inline constexpr std::size_t kMaxBufferBytes = std::size_t{4} << 20;

/// pwrite(2)'s contract: writes up to n bytes of buf at file offset `offset` of fd and returns
/// the bytes written (possibly fewer than n), or -1 with errno set. Injectable for tests.
using WriteAtFunction =
    std::function<ssize_t(int fd, const void* buf, std::size_t n, off_t offset)>;

struct RunLogWriterOptions {
  /// See the flush policy of RunLogWriter [s]; >= 0 (+infinity allowed).
  double flush_period_s = 0.2;
  /// Bound of the user-space buffer [bytes], >= 1: a record that does not fit (because the file
  /// cannot be written and the buffer is full) is dropped and counted (recordsDropped()).
  std::size_t max_buffer_bytes = kMaxBufferBytes;
  /// After a failed write(2), write() and flushIfDue() do not try again for this long [s], > 0
  /// (flush() and flushFinal() always try).
  double retry_period_s = 1.0;
  /// Empty: ::pwrite.
  WriteAtFunction write_at;
};

/// Appends records to a run log file. Thread-safe: the monitor writes from several DDS listener
/// threads. Each write() serializes outside the lock and appends under it; a flush calls
/// write(2) under the lock (microseconds into the page cache).
///
/// Flush policy: write() flushes when at least flush_period_s has passed since the last flush,
/// so a record is handed to the kernel at the latest by the first write() after the period has
/// run out. There is no timer thread: a monitor that may fall idle calls flushIfDue() from its
/// periodic loop so that the last records do not stay buffered. flush_period_s = 0 flushes
/// every record; +infinity flushes only on flush() and destruction. Independently of the
/// period, write() also flushes once kFlushBufferBytes are buffered, which bounds the data a
/// crash can lose.
///
/// Write failures (ENOSPC, EIO, ...): the file only ever holds whole records. The records the
/// kernel took whole count as written; a record cut short by a short write is truncated off
/// the file again (ftruncate) and stays buffered with the ones after it. No further write(2)
/// is tried for retry_period_s; then writing resumes where the file ends, so once space
/// returns the log continues without a gap other than the dropped records. The buffer is
/// bounded by max_buffer_bytes; records beyond it are dropped and counted. Every record given
/// to write() is exactly one of: written (on disk), buffered, dropped.
class RunLogWriter {
 public:
  /// Creates or truncates the file at path.
  /// @throws std::invalid_argument if flush_period_s is NaN or negative, max_buffer_bytes is 0
  ///   or retry_period_s is not > 0 and finite.
  /// @throws std::system_error (a std::runtime_error) if the file cannot be opened; what()
  ///   names the path and the strerror text.
  RunLogWriter(const std::string& path, const RunLogWriterOptions& options);
  /// The default options with this flush period.
  RunLogWriter(const std::string& path, double flush_period_s);
  /// flushFinal() (errors are swallowed) and closes the file.
  ~RunLogWriter();

  RunLogWriter(const RunLogWriter&) = delete;
  RunLogWriter& operator=(const RunLogWriter&) = delete;

  /// Appends one record (varint32 length + bytes) to the buffer, then flushes if the period
  /// has run out (and no failed write is younger than retry_period_s). Returns false if the
  /// record was dropped because the buffer is full (counted in recordsDropped()).
  /// @throws std::length_error if the record serializes to more than INT32_MAX bytes (nothing
  ///   is written, nothing counted).
  /// @throws std::system_error if the flush fails (e.g. ENOSPC); this record stays buffered.
  bool write(const pb::Record& record);

  /// Hands every buffered byte to the kernel, whatever the retry period.
  /// @throws std::system_error as write().
  void flush();

  /// Flushes if there is buffered data, at least flush_period_s has passed since the last flush
  /// and no failed write is younger than retry_period_s. @throws std::system_error as write().
  void flushIfDue();

  /// The last flush, before the writer is abandoned: flush(), then whatever is still buffered is
  /// dropped and counted in recordsDropped(), so that written + dropped = every record given.
  /// @throws std::system_error if that flush failed (after counting).
  void flushFinal();

  /// Records wholly handed to the kernel: the records of the file.
  std::uint64_t recordsWritten() const;
  /// Records accepted and not yet written.
  std::uint64_t recordsBuffered() const;
  /// Records lost: refused by a full buffer, or still buffered at flushFinal().
  std::uint64_t recordsDropped() const;
  /// write(2) calls that failed.
  std::uint64_t writeFailures() const;

  const std::string& path() const { return path_; }

 private:
  using Clock = std::chrono::steady_clock;

  bool dueLocked(Clock::time_point now) const;
  bool mayRetryLocked(Clock::time_point now) const;
  void flushLocked(Clock::time_point now);

  const std::string path_;
  const RunLogWriterOptions options_;
  int fd_ = -1;
  bool seekable_ = true;  // a regular file: written with pwrite at file_bytes_

  mutable std::mutex mutex_;
  std::string buffer_;                      // whole serialized records not yet written
  std::deque<std::uint32_t> record_bytes_;  // framed size of each record in buffer_, in order
  off_t file_bytes_ = 0;                    // end of the last whole record in the file
  Clock::time_point last_flush_;
  bool failing_ = false;  // the last write(2) failed
  Clock::time_point retry_at_;
  std::uint64_t records_written_ = 0;
  std::uint64_t records_dropped_ = 0;
  std::uint64_t write_failures_ = 0;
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
