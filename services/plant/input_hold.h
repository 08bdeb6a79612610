#pragma once

// The zero-order hold and the failsafe state machine: chooses the input of each cycle. A cycle
// closed with a fresh answer (its on-time answer, or in real time with
// plant.max_control_age_periods a late one newer than the held input) takes that answer and
// holds it; a cycle without one keeps the held input, and after failsafe_after_periods such
// cycles in a row (real time only) the plant hovers on the failsafe input [m g, 0, 0, 0] until
// the next fresh answer.
//
// Threads: not synchronised. PlantCore calls close() and acceptFinal() from the loop thread
// under its mutex, input(), held() and failsafe() from the loop thread without it (the only
// writer), and failsafe() and counts() under the mutex from any thread.

#include <cstdint>

#include "common/model/quadrotor.h"

namespace quad::plant {

/// Trajectory rows whose input answered no control (failsafe, or before any): no law code.
inline constexpr uint8_t kNoController = 255;

/// A fresh control (on time, or late and applied), as the input of the cycle it closes.
struct Answer {
  bool valid = false;                     ///< false: no answer
  uint64_t seq = 0;                       ///< the state it answered
  model::Input u = model::Input::Zero();  ///< [N, N, N, N m]
  uint8_t controller = kNoController;     ///< law code (contract::kLaw*)
};

/// The commanded input over one cycle and where it came from.
struct CycleInput {
  model::Input u = model::Input::Zero();  ///< before the actuator model [N, N, N, N m]
  int64_t answered_seq = -1;              ///< -1: none / failsafe
  uint8_t controller = kNoController;
  bool failsafe = false;
};

/// What happened in one step() (for the shell's logs).
struct StepEvents {
  uint64_t seq = 0;           ///< the cycle that was stepped (n of n -> n+1)
  bool on_time = false;       ///< closed with its on-time answer
  bool applied_late = false;  ///< closed with a late answer (close(..., late = true))
  bool failsafe_entered = false;
  bool failsafe_left = false;
  uint64_t missing_run = 0;        ///< consecutive steps without a fresh control, this one included
  uint64_t failsafe_run = 0;       ///< on failsafe_left: failsafe steps just ended
  int64_t held_answered_seq = -1;  ///< on a missing step: seq the held input answered
};

class InputHold {
 public:
  struct Counts {
    uint64_t on_time = 0;       ///< cycles closed with their answer (plus acceptFinal())
    uint64_t applied_late = 0;  ///< cycles closed with a late answer
    uint64_t missing = 0;       ///< cycles closed without a fresh one (held or failsafe input)
    uint64_t failsafe_entries = 0;
    uint64_t failsafe_exits = 0;
    uint64_t failsafe_cycles = 0;  ///< cycles closed with the failsafe input
  };

  /// `failsafe_after_periods` >= 1 (PlantCore checks it); `lockstep`: never enters the
  /// failsafe (the controller sets the pace).
  InputHold(const model::Input& failsafe_u, unsigned failsafe_after_periods, bool lockstep)
      : failsafe_u_(failsafe_u), failsafe_after_(failsafe_after_periods), lockstep_(lockstep) {}

  /// Closes cycle `seq` with its fresh answer (`answer.valid` false: none came; `late`: it is a
  /// late one, answering a state before `seq`): holds the answer, runs the failsafe state
  /// machine and counts. The cycle's input is then input({}).
  StepEvents close(uint64_t seq, const Answer& answer, bool late = false);
  /// The final state's on-time answer was taken (lockstep; no step follows): counted on time.
  void acceptFinal() { ++counts_.on_time; }
  /// The input over a cycle whose on-time answer is `answer`: that answer if valid, else the
  /// failsafe input while the failsafe is on, else the held input, else the failsafe input
  /// (no control received yet).
  CycleInput input(const Answer& answer) const;

  bool failsafe() const { return failsafe_; }
  /// The newest fresh answer (valid = false before the first).
  const Answer& held() const { return held_; }
  const model::Input& failsafeInput() const { return failsafe_u_; }
  const Counts& counts() const { return counts_; }

 private:
  const model::Input failsafe_u_;
  const unsigned failsafe_after_;
  const bool lockstep_;
  Answer held_;
  bool failsafe_ = false;
  uint64_t missing_run_ = 0;
  uint64_t failsafe_run_ = 0;
  Counts counts_;
};

}  // namespace quad::plant
