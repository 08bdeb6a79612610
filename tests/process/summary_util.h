#pragma once

// gtest helpers shared by the process tests that read what the services write: the numbers of a
// key=value summary (process_util.h parses it) and the plant's trajectory CSV
// (services/plant/trajectory_writer.h has the format). A malformed input is a test failure, not
// an exception: the test goes on and reports what it found.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace quad::testing {

using KeyValues = std::map<std::string, std::string>;

/// The number a summary gives for `key`; a test failure and NaN when the key is missing.
inline double number(const KeyValues& kv, const std::string& key) {
  const auto it = kv.find(key);
  if (it == kv.end()) {
    ADD_FAILURE() << "missing key " << key;
    return std::nan("");
  }
  return std::stod(it->second);
}

/// One row of the plant's trajectory CSV:
/// seq,t,x1..x12,u1..u4,answered_seq,controller,failsafe.
struct TrajectoryCsvRow {
  long seq = 0;
  double t = 0.0;                  ///< [s]
  std::array<double, 12> x{};      ///< state of eq. (75) [m, m/s, rad, rad/s]
  std::array<double, 4> u{};       ///< commanded input [N, N, N, N m]
  long answered_seq = -1;          ///< -1: none / failsafe
  std::string controller;          ///< "classic", "modified" or "none"
  int failsafe = 0;
  /// ||x7..x12||: the attitude norm, a plain sum of squares of the file's digits.
  double attitudeNorm() const {
    double sq = 0.0;
    for (int i = 6; i < 12; ++i) sq += x[i] * x[i];
    return std::sqrt(sq);
  }
};

/// The rows of a trajectory CSV (its header skipped). A row without 21 fields is a test failure
/// and ends the reading.
inline std::vector<TrajectoryCsvRow> readTrajectoryCsv(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<TrajectoryCsvRow> rows;
  if (!std::getline(in, line)) return rows;  // header
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    if (f.size() != 21) {
      ADD_FAILURE() << path << ": trajectory row with " << f.size() << " fields: " << line;
      break;
    }
    TrajectoryCsvRow r;
    r.seq = std::stol(f[0]);
    r.t = std::stod(f[1]);
    for (int i = 0; i < 12; ++i) r.x[i] = std::stod(f[2 + i]);
    for (int i = 0; i < 4; ++i) r.u[i] = std::stod(f[14 + i]);
    r.answered_seq = std::stol(f[18]);
    r.controller = f[19];
    r.failsafe = std::stoi(f[20]);
    rows.push_back(r);
  }
  return rows;
}

}  // namespace quad::testing
