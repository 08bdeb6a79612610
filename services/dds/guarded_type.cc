#include "services/dds/guarded_type.h"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "services/runtime/clock.h"

namespace quad::services {

namespace {

// The last failed decode on this thread, to tell a reception decode (followed by getKey on the
// same object) from a take.
struct LastFailure {
  const void* type = nullptr;
  const void* payload = nullptr;
  const void* data = nullptr;
  bool counted = false;
  std::string reason;  // when not counted yet
};
thread_local LastFailure t_last_failure;

}  // namespace

void MalformedSampleCounter::record(const std::string& reason) {
  const uint64_t total = count_.fetch_add(1, std::memory_order_relaxed) + 1;
  uint64_t suppressed = 0;
  if (warning_.allow(steadyNowNs(), &suppressed)) {
    spdlog::warn(
        "{}: malformed sample dropped: {} ({} dropped on this topic so far, {} more not "
        "logged)",
        topic_, reason, total, suppressed);
  }
}

bool MalformedSampleCounter::forget(const void* payload) {
  if (remembered_size_.load(std::memory_order_relaxed) == 0) return false;
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = std::find(remembered_.begin(), remembered_.end(), payload);
  if (it == remembered_.end()) return false;
  remembered_.erase(it);
  remembered_size_.store(remembered_.size(), std::memory_order_relaxed);
  return true;
}

void MalformedSampleCounter::decodeFailed(const void* type, const void* payload, const void* data,
                                          const std::string& reason) {
  // A remembered payload was counted when it was received: this is its take (or the reception
  // of a new sample in the same buffer, which keyComputed() then counts).
  const bool counted_before = forget(payload);
  if (!counted_before) record(reason);
  t_last_failure = {type, payload, data, !counted_before, counted_before ? reason : std::string()};
}

void MalformedSampleCounter::decodeSucceeded(const void* type, const void* payload,
                                             const void* data) {
  LastFailure& last = t_last_failure;
  if (last.type == type && last.data == data) last = {};
  forget(payload);  // its buffer holds a valid sample now
}

void MalformedSampleCounter::keyComputed(const void* type, const void* data) {
  LastFailure& last = t_last_failure;
  if (last.type != type || last.data != data) return;
  // The failed decode was the reception's key computation: Fast DDS keeps the sample and
  // decodes it again on take, where it must not count a second time.
  if (!last.counted) record(last.reason);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (remembered_.size() >= kMaxRemembered) remembered_.erase(remembered_.begin());
    remembered_.push_back(last.payload);
    remembered_size_.store(remembered_.size(), std::memory_order_relaxed);
  }
  last = {};
}

}  // namespace quad::services
