#pragma once

#include <cstdint>

#include "idl/controller_swap.h"

namespace quad::services {

/// Name of a ControllerStatus.last_request_result (REQUEST_* of idl/controller_swap.idl), as
/// printed by quad_controller's logs and quadctl: none, pending, applied, rejected or
/// superseded.
inline const char* requestResultName(uint32_t result) {
  switch (result) {
    case msg::REQUEST_PENDING: return "pending";
    case msg::REQUEST_APPLIED: return "applied";
    case msg::REQUEST_REJECTED: return "rejected";
    case msg::REQUEST_SUPERSEDED: return "superseded";
    default: return "none";
  }
}

}  // namespace quad::services
