#pragma once

// The key=value summary an executable prints on stdout when it ends (scripts and tests parse it;
// docs/services.md lists every key). One writer for every service, so that the format is the same
// everywhere: one "key=value" per line, in the order added.

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace quad::services {

class KeyValueSummary {
 public:
  /// An unsigned count.
  KeyValueSummary& count(std::string_view key, uint64_t value);
  /// A number with `decimals` digits after the point (printf %.Nf).
  KeyValueSummary& fixed(std::string_view key, double value, int decimals);
  /// A number with every significant digit (printf %.17g): reads back to the same double.
  KeyValueSummary& exact(std::string_view key, double value);
  KeyValueSummary& text(std::string_view key, std::string_view value);
  /// Appends already formatted key=value lines (each ending in a newline).
  KeyValueSummary& lines(std::string_view key_value_lines);

  const std::string& str() const { return out_; }
  /// Writes the lines and flushes `out`.
  void print(std::FILE* out) const;

 private:
  std::string out_;
};

/// CPU use of this process since the object was made: cpu_user_s, cpu_system_s [s of CPU],
/// wall_s [s] and cpu_percent_of_one_core = 100 (user + system) / wall.
class ResourceUsage {
 public:
  ResourceUsage();
  void addTo(KeyValueSummary* summary) const;

 private:
  int64_t start_ns_;
};

}  // namespace quad::services
