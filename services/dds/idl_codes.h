#pragma once

// The one place where the IDL's constants (idl/*.idl), the run log's and the config's enums and
// the C++ constants of services/contract/codes.h meet: every value is tied by a static_assert, and
// the conversions between the generated types and the C++ enums live here.

#include <optional>
#include <tuple>
#include <type_traits>
#include <utility>

#include "common/config/system.pb.h"
#include "common/runlog/runlog.pb.h"
#include "idl/control_command.h"
#include "idl/controller_swap.h"
#include "idl/vehicle_state.h"
#include "services/contract/codes.h"

namespace quad::services {

static_assert(msg::STATE_FLAG_FAILSAFE == contract::kStateFailsafe &&
                  msg::STATE_FLAG_SATURATED == contract::kStateSaturated &&
                  msg::STATE_FLAG_LOCKSTEP == contract::kStateLockstep &&
                  msg::STATE_FLAG_FINAL == contract::kStateFinal,
              "contract::kState* must match idl/vehicle_state.idl STATE_FLAG_*");

static_assert(
    msg::REQUEST_NONE == static_cast<uint32_t>(contract::RequestResult::kNone) &&
        msg::REQUEST_PENDING == static_cast<uint32_t>(contract::RequestResult::kPending) &&
        msg::REQUEST_APPLIED == static_cast<uint32_t>(contract::RequestResult::kApplied) &&
        msg::REQUEST_REJECTED == static_cast<uint32_t>(contract::RequestResult::kRejected) &&
        msg::REQUEST_SUPERSEDED == static_cast<uint32_t>(contract::RequestResult::kSuperseded),
    "contract::RequestResult must match idl/controller_swap.idl REQUEST_*");

template <class Array>
constexpr std::size_t arraySize() {
  return std::tuple_size<std::remove_reference_t<Array>>::value;
}
static_assert(
    msg::RECENT_REQUESTS == contract::kRecentRequests &&
        arraySize<decltype(std::declval<msg::ControllerStatus&>().recent_request_ids())>() ==
            contract::kRecentRequests &&
        arraySize<decltype(std::declval<msg::ControllerStatus&>().recent_request_results())>() ==
            contract::kRecentRequests,
    "contract::kRecentRequests must match ControllerStatus.recent_request_* (idl/)");

static_assert(static_cast<uint32_t>(msg::CONTROLLER_CLASSIC) == contract::kLawClassic &&
                  static_cast<uint32_t>(msg::CONTROLLER_MODIFIED) == contract::kLawModified &&
                  static_cast<int>(msg::CONTROLLER_MODIFIED) + 1 == contract::kLawCount,
              "contract::kLaw* must match idl/control_command.idl ControllerType");
static_assert(runlog::pb::CLASSIC == contract::kLawClassic &&
                  runlog::pb::MODIFIED == contract::kLawModified &&
                  runlog::pb::ControllerType_ARRAYSIZE == contract::kLawCount,
              "contract::kLaw* must match common/runlog/runlog.proto ControllerType");
static_assert(config::pb::CONTROLLER_CLASSIC == contract::kLawClassic &&
                  config::pb::CONTROLLER_MODIFIED == contract::kLawModified &&
                  config::pb::ControllerType_ARRAYSIZE == contract::kLawCount,
              "contract::kLaw* must match common/config/system.proto ControllerType");

inline msg::ControllerType toMsg(control::ControllerKind kind) {
  return static_cast<msg::ControllerType>(contract::lawCode(kind));
}

/// The run log's ControllerType of a wire law code; nullopt for a code that names no law.
inline std::optional<runlog::pb::ControllerType> toRunlog(uint32_t law_code) {
  if (!contract::lawFromCode(law_code)) return std::nullopt;
  return static_cast<runlog::pb::ControllerType>(law_code);
}

}  // namespace quad::services
