#pragma once

// A campaign's REALTIME cases: the complete system config each case flies over DDS (the base
// system config with the case's scenario, law, weights and control_to_plant injection), and the
// case's outcome from the real-time run's figures (services/lab/realtime/realtime_run.h).

#include <string>

#include "common/config/campaign_config.h"
#include "services/lab/campaign.h"
#include "services/lab/offline_runner.h"
#include "services/lab/realtime/realtime_run.h"

namespace quad::lab {

/// The largest delay the case's jitter adds [ms]: uniform width, 4 stddev (normal), the spikes'
/// max_ms; 0 without jitter.
double jitterBoundMs(const impair::JitterConfig& j);

/// The plant.max_control_age_periods a case flies with: campaign.scenario's value if nonzero,
/// else ceil((delay_ms + jitterBoundMs) * rate_hz / 1000) + 20, capped at 10000.
long caseMaxControlAge(const config::CampaignConfig& campaign, const CaseSpec& spec);

/// The case's system config as a message: campaign.system_message (system.proto's defaults when
/// the campaign names none) with loop.rate_hz, plant.mode PLANT_REALTIME, plant.duration_s and
/// plant.initial_state from the scenario; controller.initial_controller and controller.weights
/// from the case; injection.seed = spec.seed and injection.control_to_plant with the case's
/// delay, jitter and loss (the base's order and max_queue kept, max_queue raised to hold the
/// delay; absent for an undelayed case without jitter and loss when the base has none);
/// plant.max_control_age_periods = caseMaxControlAge; plant.failsafe_after_periods raised by
/// the delay in whole periods. The base's other fields are kept.
config::pb::SystemConfig realtimeCaseConfig(const config::CampaignConfig& campaign,
                                            const CaseSpec& spec);

/// realtimeCaseConfig as protobuf text format.
std::string realtimeCaseConfigText(const config::CampaignConfig& campaign, const CaseSpec& spec);

/// The outcome of a real-time run: cost, deviation, final norm and convergence from its
/// trajectory (OfflineRunner::assess, against the undelayed offline run), Stop::kLeftEnvelope
/// for a plant that ended in its terminal safe state, the plant's failsafe entries and loop
/// latency p99; converging also needs no failsafe entry (the hover failsafe is not the law under
/// test).
CaseOutcome realtimeOutcome(const RealtimeRunResult& run, OfflineRunner& runner,
                            const CaseSpec& spec);

}  // namespace quad::lab
