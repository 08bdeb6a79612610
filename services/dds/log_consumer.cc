#include "services/dds/log_consumer.h"

#include <stdexcept>
#include <utility>

#include "services/runtime/clock.h"

namespace quad::services {

namespace dds = eprosima::fastdds::dds;

RateLimitedLogConsumer::RateLimitedLogConsumer(std::unique_ptr<dds::LogConsumer> inner,
                                               uint32_t burst, int64_t window_ns, Clock clock)
    : inner_(std::move(inner)),
      burst_(burst),
      window_ns_(window_ns),
      clock_(clock ? std::move(clock) : Clock([] { return steadyNowNs(); })) {
  if (!inner_) throw std::invalid_argument("RateLimitedLogConsumer: no consumer to wrap");
  if (burst_ == 0) throw std::invalid_argument("RateLimitedLogConsumer: burst must be >= 1");
  if (window_ns_ <= 0) throw std::invalid_argument("RateLimitedLogConsumer: window must be > 0");
}

RateLimitedLogConsumer::~RateLimitedLogConsumer() {
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto& [key, b] : budgets_) {
    if (b.suppressed == 0) continue;
    dds::Log::Entry like;
    like.context = {"", 0, "", nullptr};
    like.kind = b.kind;
    inner_->Consume(note(&b, like));
  }
}

dds::Log::Entry RateLimitedLogConsumer::note(Budget* b, dds::Log::Entry like) {
  like.message = "(" + std::to_string(b->suppressed) + " more " +
                 (b->category.empty() ? std::string("Fast DDS") : b->category) +
                 " messages of this kind not logged)";
  like.context.category = b->category.c_str();  // valid while the note is consumed
  b->suppressed = 0;
  return like;
}

void RateLimitedLogConsumer::Consume(const dds::Log::Entry& entry) {
  const std::string category = entry.context.category ? entry.context.category : "";
  std::string key = std::to_string(static_cast<int>(entry.kind)) + ":" + category;
  std::lock_guard<std::mutex> lock(mutex_);
  const bool shared = budgets_.count(key) == 0 && budgets_.size() >= kMaxKeys;
  if (shared) key = "*";
  Budget& b = budgets_[key];
  if (b.category.empty()) b.category = shared ? "several" : category;
  b.kind = entry.kind;
  const int64_t now = clock_();
  if (b.passed == 0 || now - b.window_start_ns >= window_ns_) {
    b.window_start_ns = now;
    b.passed = 0;
  }
  if (b.passed >= burst_) {
    ++b.suppressed;
    ++suppressed_total_;
    return;
  }
  ++b.passed;
  if (b.suppressed > 0) inner_->Consume(note(&b, entry));
  inner_->Consume(entry);
}

uint64_t RateLimitedLogConsumer::suppressed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return suppressed_total_;
}

}  // namespace quad::services
