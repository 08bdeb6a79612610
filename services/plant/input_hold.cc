#include "services/plant/input_hold.h"

namespace quad::plant {

StepEvents InputHold::close(uint64_t seq, const Answer& answer, bool late) {
  StepEvents ev;
  ev.seq = seq;
  if (answer.valid) {
    if (late) {
      ev.applied_late = true;
      ++counts_.applied_late;
    } else {
      ev.on_time = true;
      ++counts_.on_time;
    }
    missing_run_ = 0;
    held_ = answer;
    if (failsafe_) {
      failsafe_ = false;
      ++counts_.failsafe_exits;
      ev.failsafe_left = true;
      ev.failsafe_run = failsafe_run_;
      failsafe_run_ = 0;
    }
  } else {
    ++counts_.missing;
    ++missing_run_;
    if (!lockstep_ && !failsafe_ && missing_run_ >= failsafe_after_) {
      failsafe_ = true;
      ++counts_.failsafe_entries;
      ev.failsafe_entered = true;
    }
  }
  ev.missing_run = missing_run_;
  if (failsafe_) {
    ++counts_.failsafe_cycles;
    ++failsafe_run_;
  }
  ev.held_answered_seq = held_.valid ? static_cast<int64_t>(held_.seq) : -1;
  return ev;
}

CycleInput InputHold::input(const Answer& answer) const {
  CycleInput in;
  const Answer* from = nullptr;
  if (answer.valid) {
    from = &answer;
  } else if (failsafe_) {
    in.failsafe = true;
  } else if (held_.valid) {
    from = &held_;
  }
  if (from == nullptr) {
    in.u = failsafe_u_;
    return in;
  }
  in.u = from->u;
  in.answered_seq = static_cast<int64_t>(from->seq);
  in.controller = from->controller;
  return in;
}

}  // namespace quad::plant
