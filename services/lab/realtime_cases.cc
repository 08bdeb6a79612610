#include "services/lab/realtime_cases.h"

#include <google/protobuf/text_format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace quad::lab {
namespace {

constexpr long kAgeSlackPeriods = 20;  // the loop's own latency and host stalls
constexpr long kMaxAge = 10000;
constexpr long kMaxFailsafe = 100000;
constexpr long kMaxQueue = 65536;
constexpr long kQueueSlack = 100;

/// The delay and jitter bound of a case in whole periods (rounded up).
long delayPeriods(const config::CampaignConfig& c, const CaseSpec& s) {
  return static_cast<long>(
      std::ceil((s.delay_ms + jitterBoundMs(s.jitter.config)) * c.scenario.rate_hz / 1e3 - 1e-9));
}

}  // namespace

double jitterBoundMs(const impair::JitterConfig& j) {
  switch (j.kind) {
    case impair::JitterKind::kNone: return 0.0;
    case impair::JitterKind::kUniform: return j.uniform_width_ms;
    case impair::JitterKind::kNormal: return 4.0 * j.normal_stddev_ms;
    case impair::JitterKind::kSpikes: return j.spike_max_ms;
  }
  return 0.0;
}

long caseMaxControlAge(const config::CampaignConfig& campaign, const CaseSpec& spec) {
  if (campaign.scenario.max_control_age_periods > 0) {
    return campaign.scenario.max_control_age_periods;
  }
  return std::min(kMaxAge, delayPeriods(campaign, spec) + kAgeSlackPeriods);
}

config::pb::SystemConfig realtimeCaseConfig(const config::CampaignConfig& campaign,
                                            const CaseSpec& spec) {
  namespace pb = config::pb;
  pb::SystemConfig m = campaign.system_message;
  m.mutable_loop()->set_rate_hz(campaign.scenario.rate_hz);

  pb::PlantSection* plant = m.mutable_plant();
  plant->set_mode(pb::PLANT_REALTIME);
  plant->set_duration_s(campaign.scenario.duration_s);
  plant->clear_initial_state();
  for (int i = 0; i < 12; ++i) plant->add_initial_state(campaign.scenario.x0(i));
  plant->set_lockstep_delay_periods(0);
  plant->set_max_control_age_periods(static_cast<uint32_t>(caseMaxControlAge(campaign, spec)));
  const long delay = delayPeriods(campaign, spec);
  plant->set_failsafe_after_periods(static_cast<uint32_t>(
      std::min(kMaxFailsafe, static_cast<long>(plant->failsafe_after_periods()) + delay)));

  pb::ControllerSection* controller = m.mutable_controller();
  controller->set_initial_controller(spec.law == control::ControllerKind::kClassic
                                         ? pb::CONTROLLER_CLASSIC
                                         : pb::CONTROLLER_MODIFIED);
  pb::Weights* w = controller->mutable_weights();
  w->Clear();
  w->set_name(spec.weights.name);
  for (int i = 0; i < 6; ++i) w->add_q_diag(spec.weights.weights.q(i, i));
  for (int i = 0; i < 3; ++i) w->add_r_diag(spec.weights.weights.r(i, i));

  pb::LatencyInjection* injection = m.mutable_injection();
  injection->set_seed(spec.seed);
  const bool impaired = spec.delay_ms > 0 || spec.jitter.config.kind != impair::JitterKind::kNone ||
                        spec.loss.config.kind != impair::LossKind::kNone;
  if (!impaired && !injection->has_control_to_plant()) return m;
  pb::LinkImpairment* link = injection->mutable_control_to_plant();
  link->set_delay_ms(spec.delay_ms);
  if (spec.jitter.config.kind == impair::JitterKind::kNone) {
    link->clear_jitter();
  } else {
    *link->mutable_jitter() = spec.jitter.message;
  }
  if (spec.loss.config.kind == impair::LossKind::kNone) {
    link->clear_loss();
  } else {
    *link->mutable_loss() = spec.loss.message;
  }
  const long queue = std::min(kMaxQueue, delay + kQueueSlack);
  if (static_cast<long>(link->max_queue()) < queue) {
    link->set_max_queue(static_cast<uint32_t>(queue));
  }
  return m;
}

std::string realtimeCaseConfigText(const config::CampaignConfig& campaign, const CaseSpec& spec) {
  std::string text;
  if (!google::protobuf::TextFormat::PrintToString(realtimeCaseConfig(campaign, spec), &text)) {
    throw std::runtime_error("realtimeCaseConfigText: cannot print the system config");
  }
  return text;
}

CaseOutcome realtimeOutcome(const RealtimeRunResult& run, OfflineRunner& runner,
                            const CaseSpec& spec) {
  CaseOutcome o = runner.assess(run.trajectory, spec.law, spec.weights);
  if (run.terminal && o.stop == Stop::kNone) o.stop = Stop::kLeftEnvelope;
  if (run.terminal) {
    o.stop_detail =
        "the plant ended in its terminal safe state (exit 3)" +
        (run.trajectory.t.empty() ? std::string()
                                  : " at t = " + formatFigure(run.trajectory.t.back()) + " s");
    o.converging = false;
  }
  o.failsafe_entries = static_cast<long>(run.failsafe_entries);
  if (run.failsafe_entries > 0) o.converging = false;
  o.loop_latency_p99_ms = run.loop_latency_p99_ms;
  o.wall_time_s = run.wall_time_s;
  return o;
}

}  // namespace quad::lab
