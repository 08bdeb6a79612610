#include "services/dds/participant_admission.h"

#include <cmath>
#include <stdexcept>

namespace quad::services {

namespace {

const ParticipantAdmission& checked(const ParticipantAdmission& a) {
  if (!(a.new_participants_per_s > 0.0 && a.new_participants_per_s <= 10000.0) ||
      a.new_participant_burst < 1 || a.new_participant_burst > 1000 ||
      !(a.rate_limited_hold_s >= 0.5 && a.rate_limited_hold_s <= 3600.0)) {
    throw std::invalid_argument(
        "participant admission: new_participants_per_s must be in (0, 10000], "
        "new_participant_burst in [1, 1000], rate_limited_hold_s in [0.5, 3600]");
  }
  return a;
}

}  // namespace

AdmissionLimit::AdmissionLimit(const ParticipantAdmission& admission, std::size_t capacity)
    : capacity_(capacity),
      newcomers_(checked(admission).new_participants_per_s, admission.new_participant_burst),
      returning_(admission.new_participants_per_s, admission.new_participant_burst) {
  if (capacity < 1) throw std::invalid_argument("AdmissionLimit: capacity must be >= 1");
}

AdmissionLimit::Decision AdmissionLimit::discovered(const Prefix& participant, int64_t now_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = refused_.find(participant);
  if (it != refused_.end()) {
    if (returning_.take(now_ns)) {
      refused_.erase(it);
      return Decision::kAdmittedReturning;
    }
    it->second = now_ns;
    return Decision::kRefused;
  }
  if (newcomers_.take(now_ns)) return Decision::kAdmitted;
  if (refused_.size() >= capacity_) {
    auto oldest = refused_.begin();
    for (auto e = refused_.begin(); e != refused_.end(); ++e) {
      if (e->second < oldest->second) oldest = e;
    }
    refused_.erase(oldest);
  }
  refused_.emplace(participant, now_ns);
  return Decision::kRefused;
}

std::size_t AdmissionLimit::remembered() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return refused_.size();
}

}  // namespace quad::services
