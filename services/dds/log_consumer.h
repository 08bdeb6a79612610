#pragma once

// Fast DDS's log, bounded: a LogConsumer that passes at most `burst` messages a second of each
// category and kind to the consumer it wraps, and counts the rest. Fast DDS logs once per
// received message in places a remote participant controls (a discovery announcement when the
// participant table is full, a submessage for an unknown writer), so a flood on the network
// would otherwise be a flood in every service's stderr. The next message of that category and
// kind that passes is preceded by "(N more <category> messages of this kind not logged)", and
// the counts not yet told are told when the consumer is destroyed (Fast DDS's log shutting
// down): nothing is dropped without being counted and told.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include <fastdds/dds/log/Log.hpp>

namespace quad::services {

class RateLimitedLogConsumer final : public eprosima::fastdds::dds::LogConsumer {
 public:
  using Clock = std::function<int64_t()>;  ///< steady time [ns]

  /// Passes to `inner` (not null) at most `burst` (>= 1) entries per category and kind in
  /// each window of `window_ns` (> 0). At most kMaxKeys categories are told apart; the others
  /// share one budget. Throws std::invalid_argument for a bad argument.
  RateLimitedLogConsumer(std::unique_ptr<eprosima::fastdds::dds::LogConsumer> inner,
                         uint32_t burst = 5, int64_t window_ns = 1'000'000'000,
                         Clock clock = nullptr);

  static constexpr std::size_t kMaxKeys = 64;

  /// Tells the wrapped consumer the counts not yet told, then destroys it.
  ~RateLimitedLogConsumer() override;

  void Consume(const eprosima::fastdds::dds::Log::Entry& entry) override;

  /// Entries not passed on, over all categories.
  uint64_t suppressed() const;

 private:
  struct Budget {
    std::string category;  // of the entries counted here ("several" for the shared budget)
    eprosima::fastdds::dds::Log::Kind kind = eprosima::fastdds::dds::Log::Kind::Info;
    int64_t window_start_ns = 0;
    uint32_t passed = 0;       // in the current window
    uint64_t suppressed = 0;   // since the last entry passed
  };

  const std::unique_ptr<eprosima::fastdds::dds::LogConsumer> inner_;
  const uint32_t burst_;
  const int64_t window_ns_;
  const Clock clock_;
  /// The entry that tells b->suppressed (then zeroed), based on `like`; its category points
  /// into *b, so it is consumed at once.
  static eprosima::fastdds::dds::Log::Entry note(Budget* b,
                                                 eprosima::fastdds::dds::Log::Entry like);

  mutable std::mutex mutex_;
  std::map<std::string, Budget> budgets_;  // at most kMaxKeys + 1 (the shared one)
  uint64_t suppressed_total_ = 0;
};

}  // namespace quad::services
