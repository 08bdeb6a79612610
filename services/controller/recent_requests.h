#pragma once

// The outcome of the most recently handled swap requests, as ControllerStatus carries them
// (recent_request_ids / recent_request_results): most recently updated first. A request already
// listed is updated and moved to the front; a new one takes the front and the least recently
// updated entry drops out. Unused entries have id 0 (request ids are non-zero). Supervisor
// thread only; no allocation.

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>

#include "services/contract/codes.h"

namespace quad::controller {

/// Entries of ControllerStatus.recent_request_* (idl/controller_swap.idl: RECENT_REQUESTS).
inline constexpr std::size_t kRecentRequests = contract::kRecentRequests;

class RecentRequests {
 public:
  struct Entry {
    uint64_t id = 0;
    uint32_t result = 0;  ///< contract::RequestResult
  };

  /// Sets the outcome of request `id` (> 0) and moves it to the front.
  void record(uint64_t id, uint32_t result) {
    auto it =
        std::find_if(entries_.begin(), entries_.end(), [id](const Entry& e) { return e.id == id; });
    if (it == entries_.end()) it = entries_.end() - 1;  // new: the last entry drops out
    std::rotate(entries_.begin(), it, it + 1);          // it goes to the front, the rest back
    entries_.front() = {id, result};
  }
  /// The outcome of `id`, or `none` if it is not listed.
  uint32_t resultOf(uint64_t id, uint32_t none = 0) const {
    for (const Entry& e : entries_) {
      if (e.id == id && id != 0) return e.result;
    }
    return none;
  }
  const std::array<Entry, kRecentRequests>& entries() const { return entries_; }

 private:
  std::array<Entry, kRecentRequests> entries_{};
};

}  // namespace quad::controller
