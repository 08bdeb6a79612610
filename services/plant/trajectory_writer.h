#pragma once

// The plant's trajectory CSV (--trajectory FILE.csv): a header row, then one row per published
// state n = 0..N, numbers as %.17g:
//   seq,t,x1,...,x12,u1,u2,u3,u4,answered_seq,controller,failsafe
// t = n dt [s]; x1..x12 the state of eq. (75) [m, m/s, rad, rad/s]; u1..u4 the commanded input
// held over [t_n, t_{n+1}) before the actuator model [N, N, N, N m] (last row: in lockstep the
// control received for the final state, else the held input); answered_seq the state seq that
// input answered (-1: none or failsafe); controller "classic", "modified" or "none"; failsafe 0/1.

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "services/plant/plant_core.h"

namespace quad::plant {

/// The controller column: "classic", "modified" or "none" (kNoController or any code that
/// names no law).
const char* controllerName(uint8_t controller);

/// The header row (without the newline).
std::string trajectoryCsvHeader();

/// Collects the rows of a run. With a known row count (steps + 1, at most kMaxBufferedRows) the
/// rows are kept in memory, allocated up front, and written by close(), so the loop does no I/O;
/// otherwise (unbounded run, or too long to hold) each row is formatted into a large stdio
/// buffer as it comes. append() never allocates.
class TrajectoryWriter : public TrajectorySink {
 public:
  static constexpr uint64_t kMaxBufferedRows = 1'000'000;  // ~150 MB

  /// Creates or truncates `path` and writes the header. expected_rows: 0 = unknown.
  /// @throws std::runtime_error naming the path and the system's reason.
  TrajectoryWriter(const std::string& path, uint64_t expected_rows);
  ~TrajectoryWriter() override;
  TrajectoryWriter(const TrajectoryWriter&) = delete;
  TrajectoryWriter& operator=(const TrajectoryWriter&) = delete;

  void append(const TrajectoryRow& row) override;
  /// Writes the buffered rows and closes the file. @throws std::runtime_error on an I/O error.
  void close();

  bool buffered() const { return buffered_; }
  uint64_t rows() const { return rows_written_ + rows_.size(); }
  const std::string& path() const { return path_; }

 private:
  void writeRow(const TrajectoryRow& row);
  void flushRows();

  std::string path_;
  std::FILE* file_ = nullptr;
  bool buffered_ = false;
  std::vector<TrajectoryRow> rows_;
  std::vector<char> io_buffer_;
  uint64_t rows_written_ = 0;
};

}  // namespace quad::plant
