#pragma once

// The remote participants a secure DdsNode has discovered and not yet seen authenticate or be
// refused. One that leaves (disposes itself, or its lease runs out) while still pending never
// completed a handshake with this service. With a foreign-CA identity the side that began the
// handshake gets no answer and is told of the refusal only after about 10 s (Fast DDS patch
// 0006), so without this a flood of short-lived participants is invisible to that side
// (docs/security.md, Patched Fast DDS, 0006).
// Pure logic, no Fast DDS types; thread-safe (discovery, receive and event threads call it).

#include <cstddef>
#include <cstdint>
#include <mutex>
#include <set>

#include "services/dds/control_writers.h"  // WriterId: a GUID's 16 bytes

namespace quad::services {

class PendingAuthentications {
 public:
  /// At most `capacity` (>= 1) participants are tracked at once: a discovery beyond it is not
  /// tracked and is counted in untracked(), so the set stays bounded under a flood.
  explicit PendingAuthentications(std::size_t capacity = kDefaultCapacity);

  static constexpr std::size_t kDefaultCapacity = 1024;

  /// A participant was discovered (its handshake starts).
  void discovered(const WriterId& participant);
  /// Its authentication ended, either way (authorized or refused): it is no longer pending.
  void ended(const WriterId& participant);
  /// It left or was dropped. True if it was still pending: it left before it authenticated.
  bool left(const WriterId& participant);

  std::size_t pending() const;
  /// Discoveries not tracked because `capacity` participants were pending.
  uint64_t untracked() const;

 private:
  const std::size_t capacity_;
  mutable std::mutex mutex_;
  std::set<WriterId> pending_;
  uint64_t untracked_ = 0;
};

}  // namespace quad::services
