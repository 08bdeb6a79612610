#pragma once

// The plant service's glue between the typed system config, the DDS-free core and the final
// key=value summary (keys documented in docs/services.md).

#include <string>

#include "common/config/system_config.h"
#include "services/plant/plant_core.h"
#include "services/runtime/summary.h"

namespace quad::plant {

/// The core's options from the validated system config (the state deadline in real time only).
PlantCoreOptions coreOptions(const config::SystemConfig& cfg);

/// One line for logs and the summary's terminal_reason: which step, which component, its value
/// and the bound, e.g. "step 12 -> 13 gave x[7] (phidot) = 3.3e+04 rad/s: must be finite and
/// |phidot| <= 200 rad/s (plant.state_envelope)".
std::string terminalReason(const TerminalState& t);

/// The plant's summary keys, from mode to terminal(_reason), in their documented order.
void addSummary(const config::SystemConfig& cfg, const PlantCore& core, const Counters& c,
                services::KeyValueSummary* out);

}  // namespace quad::plant
