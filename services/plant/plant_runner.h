#pragma once

// The plant's loops: the wait for the first control, the real-time loop (CLOCK_MONOTONIC,
// absolute sleeps, zero-order hold, failsafe) and the lockstep loop (each state waits for its
// answer), plus the thread that publishes the PlantReport. The loop runs on the calling thread,
// which owns the state; controls reach it through PlantCore.

#include <string>

#include "common/config/system_config.h"
#include "services/plant/plant_core.h"
#include "services/plant/plant_node.h"

namespace quad::plant {

enum class RunOutcome {
  kCompleted,        ///< plant.steps cycles flown (lockstep: the final state answered)
  kInterrupted,      ///< SIGINT/SIGTERM
  kStartTimeout,     ///< no control answered state 0 within plant.start_timeout_s
  kLockstepTimeout,  ///< a state stayed unanswered for plant.lockstep_timeout_s
  /// A step gave a state outside plant.state_envelope (PlantCore::terminal()): the loop stopped
  /// at once and the last valid state was published again with contract::kStateFinal.
  kStateEnvelope,
};

struct RunResult {
  RunOutcome outcome = RunOutcome::kCompleted;
  std::string message;    ///< for the timeouts: what was waited for, how long, on which domain
  bool loop_ran = false;  ///< the first control came and the loop started
};

/// Runs the plant as configured (cfg is the effective configuration, overrides applied) until
/// it completes, is interrupted or times out. Publishes the last state with contract::kStateFinal
/// and calls core.finish() whenever the loop ran; stops the report thread after a last report.
RunResult runPlant(const config::SystemConfig& cfg, PlantCore& core, PlantNode& node);

}  // namespace quad::plant
