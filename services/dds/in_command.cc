#include "services/dds/in_command.h"

#include <algorithm>

namespace quad::services {

std::optional<Takeover> InCommandTracker::onApplied(const WriterId& writer, uint64_t seq,
                                                    int64_t time_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (current_.valid && current_.writer == writer) {
    current_.last_seq = std::max(current_.last_seq, seq);
    return std::nullopt;
  }
  Takeover t;
  t.had_previous = current_.valid;
  t.from = current_.writer;
  t.to = writer;
  t.seq = seq;
  t.time_ns = time_ns;
  if (current_.valid) {
    t.cycles_without_control = seq > current_.last_seq + 1 ? seq - current_.last_seq - 1 : 0;
    ++current_.takeovers;
    current_.max_cycles_without_control =
        std::max(current_.max_cycles_without_control, t.cycles_without_control);
    recent_[recent_next_] = t;
    recent_next_ = (recent_next_ + 1) % kRecentTakeovers;
    recent_count_ = std::min(recent_count_ + 1, kRecentTakeovers);
  }
  current_.valid = true;
  current_.writer = writer;
  current_.since_seq = seq;
  current_.since_ns = time_ns;
  current_.last_seq = seq;
  return t;
}

InCommand InCommandTracker::current() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return current_;
}

std::vector<Takeover> InCommandTracker::recent() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<Takeover> out;
  out.reserve(recent_count_);
  const std::size_t first = (recent_next_ + kRecentTakeovers - recent_count_) % kRecentTakeovers;
  for (std::size_t i = 0; i < recent_count_; ++i) {
    out.push_back(recent_[(first + i) % kRecentTakeovers]);
  }
  return out;
}

}  // namespace quad::services
