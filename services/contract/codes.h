#pragma once

// The codes of the topic contract (idl/*.idl) as C++ constants, for code that must stay free of
// the middleware (the plant, controller and monitor cores). services/dds/idl_codes.h ties every
// value here to its IDL constant with a static_assert and holds the conversions from and to the
// generated types; nothing else spells a wire code as a number.

#include <cstdint>
#include <optional>

#include "common/control/controller.h"

namespace quad::contract {

/// Bits of VehicleState.flags (idl/vehicle_state.idl STATE_FLAG_*).
inline constexpr uint32_t kStateFailsafe = 1;   ///< the input held over this cycle is the failsafe
inline constexpr uint32_t kStateSaturated = 2;  ///< the actuator model clamped a rotor
inline constexpr uint32_t kStateLockstep = 4;   ///< the plant runs in lockstep
inline constexpr uint32_t kStateFinal = 8;      ///< last state of the run

/// The largest forward step of a state seq (VehicleState.seq, ControlCommand.state_seq) that a
/// receiver counts as missed samples [seqs]: 100 000 cycles, 100 s at 1 kHz, beyond any stall a
/// flight survives. A larger jump is an anomaly (a foreign or corrupt writer), counted as a seq
/// jump and taken as the writer's new position; a lower seq is a regression (a new run).
inline constexpr uint64_t kMaxSeqGap = 100'000;

/// ControllerStatus.last_request_result and recent_request_results (idl/controller_swap.idl
/// REQUEST_*).
enum class RequestResult : uint32_t {
  kNone = 0,        ///< no request handled yet
  kPending = 1,     ///< accepted, takes effect at the next state received
  kApplied = 2,     ///< in effect from active_since_seq
  kRejected = 3,    ///< refused; the running law is untouched
  kSuperseded = 4,  ///< replaced by a newer request before it took effect
};
/// Entries of ControllerStatus.recent_request_ids / _results (idl RECENT_REQUESTS).
inline constexpr int kRecentRequests = 8;

/// "none", "pending", "applied", "rejected" or "superseded"; "none" for an unknown code.
inline const char* requestResultName(uint32_t code) {
  switch (static_cast<RequestResult>(code)) {
    case RequestResult::kPending: return "pending";
    case RequestResult::kApplied: return "applied";
    case RequestResult::kRejected: return "rejected";
    case RequestResult::kSuperseded: return "superseded";
    case RequestResult::kNone: break;
  }
  return "none";
}

/// The law that computed a control, as one number on the wire: ControlCommand.controller
/// (enum ControllerType), PlantReport LoopSample.controller (octet), and the run log's and the
/// config's ControllerType. 0 classic, 1 modified.
inline constexpr uint32_t kLawClassic = 0;
inline constexpr uint32_t kLawModified = 1;
/// Number of laws; law codes are the indices 0 .. kLawCount - 1.
inline constexpr int kLawCount = 2;

inline constexpr uint32_t lawCode(control::ControllerKind kind) {
  return kind == control::ControllerKind::kClassic ? kLawClassic : kLawModified;
}
/// The law of a wire code; nullopt for a code that names no law.
inline std::optional<control::ControllerKind> lawFromCode(uint32_t code) {
  if (code == kLawClassic) return control::ControllerKind::kClassic;
  if (code == kLawModified) return control::ControllerKind::kModified;
  return std::nullopt;
}

}  // namespace quad::contract
