#pragma once

// The plant service's glue between the typed system config, the DDS-free core and the final
// key=value summary (keys documented in docs/services.md).

#include "common/config/system_config.h"
#include "services/plant/plant_core.h"
#include "services/runtime/summary.h"

namespace quad::plant {

/// The core's options from the validated system config (the state deadline in real time only).
PlantCoreOptions coreOptions(const config::SystemConfig& cfg);

/// The plant's summary keys, from mode to sim_time_s, in their documented order.
void addSummary(const config::SystemConfig& cfg, const PlantCore& core, const Counters& c,
                services::KeyValueSummary* out);

}  // namespace quad::plant
