#pragma once

// The admission limit on the participants a DdsNode discovers. Announcements are not
// authenticated, and with DDS-Security every newcomer costs a handshake on the cores of the
// 1 kHz loop, so a flood of newcomers would cost every service CPU without bound. A newcomer
// takes a token of one bucket; one that finds it empty is refused: the node ignores it for the
// hold (Fast DDS patches 0009 and 0014: no endpoint matched, no handshake begun) and hears it
// again at its first announcement after that. A refused participant that comes back takes a
// token of a second bucket of the same size, which the newcomers cannot drain: an honest
// participant refused during a flood of short-lived participants is admitted when it comes
// back. A flood whose participants also come back competes with it there; nothing that is
// unauthenticated can tell the two apart. Pure logic, no Fast DDS types; thread-safe.

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <mutex>

#include "services/runtime/rate_limit.h"

namespace quad::services {

/// How a node admits the participants it discovers (system.proto DiscoverySection; these are
/// its defaults).
struct ParticipantAdmission {
  double new_participants_per_s = 5.0;  ///< tokens gained a second by each bucket, (0, 10000]
  uint32_t new_participant_burst = 20;  ///< tokens at most and at start of each bucket, [1, 1000]
  double rate_limited_hold_s = 2.0;     ///< [s], [0.5, 3600]; also the hold of a contract mismatch
};

class AdmissionLimit {
 public:
  /// A participant's GUID prefix (12 bytes).
  using Prefix = std::array<uint8_t, 12>;
  enum class Decision {
    kAdmitted,           ///< a newcomer, with a token of the newcomers' bucket
    kAdmittedReturning,  ///< refused before, back after the hold, with a token of the second
    kRefused,            ///< no token: to be ignored for the hold
  };

  /// `admission` must be valid (its ranges above; the config's validation checks them); throws
  /// std::invalid_argument otherwise. At most `capacity` (>= 1) refused participants are
  /// remembered; beyond it the one refused longest ago is forgotten (it then counts as a
  /// newcomer when it comes back).
  explicit AdmissionLimit(const ParticipantAdmission& admission,
                          std::size_t capacity = kDefaultCapacity);

  static constexpr std::size_t kDefaultCapacity = 1024;

  /// A participant was discovered at `now_ns` (steady clock [ns]).
  Decision discovered(const Prefix& participant, int64_t now_ns);

  /// Refused participants remembered now.
  std::size_t remembered() const;

 private:
  const std::size_t capacity_;
  TokenBucket newcomers_;
  TokenBucket returning_;
  mutable std::mutex mutex_;
  std::map<Prefix, int64_t> refused_;  // prefix -> when it was last refused [ns]
};

}  // namespace quad::services
