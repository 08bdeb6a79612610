#pragma once

// Which control writer is in command of a vehicle, as the plant knows it for certain: the writer
// (SampleInfo::publication_handle) of every control it applied. A change of that writer is a
// takeover (exclusive ownership moved: the owner died, missed its deadline, or a stronger writer
// appeared); the tracker counts them and keeps the newest few for the report. Pure logic;
// thread-safe (the plant's DDS listener writes, its report thread and main read).

#include <array>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>
#include <vector>

#include "services/dds/control_writers.h"

namespace quad::services {

struct Takeover {
  bool had_previous = false;  ///< false: the first writer in command (not a takeover)
  WriterId from{};            ///< valid when had_previous
  WriterId to{};
  uint64_t seq = 0;      ///< state seq of the first control of `to` applied
  int64_t time_ns = 0;   ///< when it was applied [ns, plant system clock, Unix]
  /// Cycles (state seqs) between the previous writer's last applied control and this one's
  /// first, minus one: the cycles flown without a control of either.
  uint64_t cycles_without_control = 0;
};

struct InCommand {
  bool valid = false;  ///< a control has been applied
  WriterId writer{};
  uint64_t since_seq = 0;     ///< state seq of its first applied control
  int64_t since_ns = 0;       ///< when that was applied [ns, Unix]
  uint64_t last_seq = 0;      ///< state seq of its newest applied control
  uint64_t takeovers = 0;     ///< changes of the writer in command since start
  /// Largest Takeover::cycles_without_control of any takeover.
  uint64_t max_cycles_without_control = 0;
};

class InCommandTracker {
 public:
  /// Takeovers kept for recent() (the newest).
  static constexpr std::size_t kRecentTakeovers = 16;

  /// A control of `writer` answering state `seq` was applied at `time_ns`. Returns the takeover
  /// (or, for the first control, the start of command, had_previous false) when the writer in
  /// command changed; nullopt otherwise.
  std::optional<Takeover> onApplied(const WriterId& writer, uint64_t seq, int64_t time_ns);

  InCommand current() const;
  /// The newest takeovers (had_previous true only), oldest first, at most kRecentTakeovers.
  std::vector<Takeover> recent() const;

 private:
  mutable std::mutex mutex_;
  InCommand current_;
  std::array<Takeover, kRecentTakeovers> recent_{};
  std::size_t recent_next_ = 0;
  std::size_t recent_count_ = 0;
};

}  // namespace quad::services
