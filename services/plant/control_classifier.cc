#include "services/plant/control_classifier.h"

#include <cmath>
#include <cstddef>

#include "services/contract/codes.h"

namespace quad::plant {

ControlResult checkControlValues(const ControlSample& c) {
  ControlResult r;
  r.verdict = Verdict::kOnTime;  // provisional: the values are acceptable
  for (int i = 0; i < 4; ++i) {
    const double v = c.u[static_cast<std::size_t>(i)];
    RejectReason reason = RejectReason::kNone;
    if (!std::isfinite(v)) {
      reason = RejectReason::kNotFinite;
    } else if (std::abs(v) > kMaxAbsInput) {
      reason = RejectReason::kTooLarge;
    } else if (i == 0 && v < 0.0) {
      reason = RejectReason::kNegativeThrust;
    }
    if (reason != RejectReason::kNone) {
      r.verdict = Verdict::kRejectedValue;
      r.reason = reason;
      r.field = i;
      r.value = v;
      return r;
    }
  }
  if (!contract::lawFromCode(c.controller)) {
    r.verdict = Verdict::kRejectedValue;
    r.reason = RejectReason::kUnknownController;
    r.field = -1;
    r.value = c.controller;
  }
  return r;
}

const char* rejectRule(RejectReason reason) {
  switch (reason) {
    case RejectReason::kNotFinite: return "must be finite";
    case RejectReason::kNegativeThrust: return "the collective thrust must be >= 0 [N]";
    case RejectReason::kTooLarge: return "|u| must be <= 1e6";
    case RejectReason::kUnknownController:
      return "must be CONTROLLER_CLASSIC (0) or CONTROLLER_MODIFIED (1)";
    case RejectReason::kNone: break;
  }
  return "";
}

ControlResult ControlClassifier::classify(const ControlSample& c, uint64_t open_seq,
                                          int64_t newest_taken) {
  ControlResult r = checkControlValues(c);
  r.open_seq = open_seq;
  if (c.vehicle_id != vehicle_id_) {
    r.verdict = Verdict::kWrongVehicle;
    ++counts_.wrong_vehicle;
    return r;
  }
  if (r.verdict == Verdict::kRejectedValue) {
    ++counts_.rejected;
    return r;
  }
  const uint64_t s = c.state_seq;
  if (s > open_seq) {
    r.verdict = Verdict::kRejectedFuture;
    ++counts_.rejected;
    return r;
  }
  if (answered(s)) {
    r.verdict = Verdict::kDuplicate;
    ++counts_.duplicate;
    return r;
  }
  markAnswered(s);
  if (s == open_seq) {
    r.verdict = Verdict::kOnTime;
  } else if (max_age_ > 0 && open_seq - s <= max_age_ &&
             (newest_taken < 0 || s > static_cast<uint64_t>(newest_taken))) {
    r.verdict = Verdict::kLateTaken;
    ++counts_.late_taken;
  } else {
    r.verdict = Verdict::kLate;
    ++counts_.late;
  }
  return r;
}

bool ControlClassifier::answered(uint64_t s) const {
  if (!any_answered_ || s > max_answered_) return false;
  const uint64_t back = max_answered_ - s;
  if (back >= kAnsweredWindow) return true;  // beyond the window: s <= the newest answered
  return ((answered_bits_ >> back) & 1u) != 0;
}

void ControlClassifier::markAnswered(uint64_t s) {
  if (!any_answered_) {
    any_answered_ = true;
    max_answered_ = s;
    answered_bits_ = 1;
    return;
  }
  if (s > max_answered_) {
    const uint64_t shift = s - max_answered_;
    answered_bits_ = shift >= kAnsweredWindow ? 0 : answered_bits_ << shift;
    answered_bits_ |= 1;
    max_answered_ = s;
    return;
  }
  const uint64_t back = max_answered_ - s;
  if (back < kAnsweredWindow) answered_bits_ |= uint64_t{1} << back;
}

}  // namespace quad::plant
