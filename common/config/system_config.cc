#include "common/config/system_config.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <cstdio>
#include <unistd.h>

#include "common/config/system.pb.h"
#include "common/config/validation.h"
#include "common/sim/delay_line.h"

namespace quad::config {
namespace {

using detail::formatDouble;
using detail::Validator;

constexpr double kMinRate = 1.0;          // [Hz]
constexpr double kMaxRate = 10000.0;      // [Hz]
constexpr double kMaxDuration = 86400.0;  // [s]; 86400 s * 1e4 Hz = 8.64e8 steps fits a long
constexpr double kStepTolerance = 1e-9;
constexpr double kMsToS = 1e-3;
constexpr uint32_t kMaxControlAgePeriods = 10000;  // plant.max_control_age_periods [periods]
// system.proto: vehicle_id in [0, 2^31), although its wire type is uint32.
constexpr uint32_t kMaxVehicleId = 2147483647u;
// system.proto: monitor.max_vehicles in [1, 64] (each tracked vehicle costs a few MB).
constexpr uint32_t kMaxMonitorVehicles = 64;

LoopTimingConfig convertLoop(const pb::LoopTiming& l, Validator& v) {
  LoopTimingConfig out{};
  out.rate_hz = l.rate_hz();
  out.deadline_periods = l.deadline_periods();
  const bool rate_ok = v.closed("loop.rate_hz", l.rate_hz(), kMinRate, kMaxRate);
  v.closed("loop.deadline_periods", l.deadline_periods(), 1.0, 1000.0);
  out.dt_s = rate_ok ? 1.0 / l.rate_hz() : 0.0;
  out.deadline_s = rate_ok ? l.deadline_periods() / l.rate_hz() : 0.0;
  return out;
}

PlantMode convertMode(pb::PlantMode m, Validator& v) {
  switch (m) {
    case pb::PLANT_REALTIME: return PlantMode::kRealtime;
    case pb::PLANT_LOCKSTEP: return PlantMode::kLockstep;
  }
  v.fail("plant.mode = " + std::to_string(static_cast<int>(m)) +
         ": must be PLANT_REALTIME or PLANT_LOCKSTEP");
  return PlantMode::kRealtime;
}

// plant.cpu_affinity / controller.cpu_affinity at path: each id in [0, kMaxCpuId], none twice.
// Returned ascending.
std::vector<int> convertCpuAffinity(const google::protobuf::RepeatedField<uint32_t>& ids,
                                    const std::string& path, Validator& v) {
  std::vector<int> out;
  for (int i = 0; i < ids.size(); ++i) {
    const uint32_t id = ids.Get(i);
    if (id > static_cast<uint32_t>(kMaxCpuId)) {
      v.fail(detail::indexed(path, i) + " = " + std::to_string(id) + ": must be a CPU id in [0, " +
             std::to_string(kMaxCpuId) + "]");
      continue;
    }
    if (std::find(out.begin(), out.end(), static_cast<int>(id)) != out.end()) {
      v.fail(detail::indexed(path, i) + " = " + std::to_string(id) +
             ": listed twice (each CPU at most once)");
      continue;
    }
    out.push_back(static_cast<int>(id));
  }
  std::sort(out.begin(), out.end());
  return out;
}

PlantConfig convertPlant(const pb::PlantSection& p, const pb::LoopTiming& loop, Validator& v) {
  PlantConfig out{};
  out.mode = convertMode(p.mode(), v);
  out.duration_s = p.duration_s();
  out.steps = 0;
  const bool duration_ok = v.closed("plant.duration_s", p.duration_s(), 0.0, kMaxDuration);
  const bool rate_ok = loop.rate_hz() >= kMinRate && loop.rate_hz() <= kMaxRate;
  if (duration_ok && rate_ok && p.duration_s() > 0.0) {
    const double ratio = p.duration_s() * loop.rate_hz();
    const long steps = std::lround(ratio);
    if (steps < 1 || std::abs(ratio - static_cast<double>(steps)) > kStepTolerance * ratio) {
      v.fail("plant.duration_s * loop.rate_hz = " + formatDouble(ratio) +
             ": must be a whole number of steps (within 1e-9 relative) unless duration_s is 0");
    } else {
      out.steps = steps;
    }
  }
  out.x0 = detail::convertInitialState(p.initial_state(), "plant.initial_state", v);

  v.closed("plant.failsafe_after_periods", p.failsafe_after_periods(), 1.0, 100000.0);
  out.failsafe_after_periods = p.failsafe_after_periods();
  v.openClosed("plant.start_timeout_s", p.start_timeout_s(), 0.0, 3600.0);
  out.start_timeout_s = p.start_timeout_s();
  v.openClosed("plant.lockstep_timeout_s", p.lockstep_timeout_s(), 0.0, 3600.0);
  out.lockstep_timeout_s = p.lockstep_timeout_s();
  v.closed("plant.lockstep_resend_ms", p.lockstep_resend_ms(), 1.0, 10000.0);
  out.lockstep_resend_s = p.lockstep_resend_ms() * kMsToS;
  out.lockstep_paced = p.lockstep_paced();
  out.lockstep_delay_periods = 0;
  if (v.closed("plant.lockstep_delay_periods", p.lockstep_delay_periods(), 0.0,
               static_cast<double>(quad::sim::kMaxDelayPeriods))) {
    if (p.lockstep_delay_periods() > 0 && p.mode() != pb::PLANT_LOCKSTEP) {
      v.fail("plant.lockstep_delay_periods = " + std::to_string(p.lockstep_delay_periods()) +
             ": a delay needs plant.mode PLANT_LOCKSTEP (the real-time mode delays nothing)");
    } else {
      out.lockstep_delay_periods = static_cast<long>(p.lockstep_delay_periods());
    }
  }
  out.max_control_age_periods = 0;
  if (v.closed("plant.max_control_age_periods", p.max_control_age_periods(), 0.0,
               static_cast<double>(kMaxControlAgePeriods))) {
    if (p.max_control_age_periods() > 0 && p.mode() != pb::PLANT_REALTIME) {
      v.fail("plant.max_control_age_periods = " + std::to_string(p.max_control_age_periods()) +
             ": late controls are applied only with plant.mode PLANT_REALTIME (lockstep waits "
             "for every answer; its delay is plant.lockstep_delay_periods)");
    } else {
      out.max_control_age_periods = static_cast<long>(p.max_control_age_periods());
    }
  }
  // A PlantReport holds at most 512 loop samples (idl/plant_report.idl); at most 400 per period
  // keeps a margin for late answers, so that no sample is dropped at the configured rate. Left
  // unset, the period is the default 100 ms, shortened as needed above 4 kHz.
  double report_period_ms = p.report_period_ms();
  if (!p.has_report_period_ms() && rate_ok) {
    report_period_ms = std::min(report_period_ms, 400.0 / loop.rate_hz() * 1000.0);
  }
  if (v.closed("plant.report_period_ms", report_period_ms, 10.0, 1000.0) && rate_ok) {
    const double per_report = report_period_ms * kMsToS * loop.rate_hz();
    v.require("plant.report_period_ms", report_period_ms, per_report <= 400.0 * (1.0 + 1e-12),
              "<= 400 / loop.rate_hz * 1000 (at most 400 loop samples per report)");
  }
  out.report_period_s = report_period_ms * kMsToS;
  v.closed("plant.loop_thread_priority", p.loop_thread_priority(), 0.0, 99.0);
  out.loop_thread_priority = static_cast<int>(p.loop_thread_priority());  // thrown if > 99
  out.cpu_affinity = convertCpuAffinity(p.cpu_affinity(), "plant.cpu_affinity", v);
  const std::size_t errors_before = v.errors().size();
  out.state_envelope =
      detail::convertStateEnvelope(p.state_envelope(), "plant.state_envelope", v);
  // Only against valid bounds (and a valid x0: a non-finite entry is already reported).
  if (v.errors().size() == errors_before && out.x0.allFinite()) {
    detail::checkInsideEnvelope(out.x0, "plant.initial_state", out.state_envelope,
                                "plant.state_envelope", v);
  }
  return out;
}

bool isNameChar(char ch) {
  return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
         ch == '.' || ch == '_' || ch == '-';
}

quad::control::ControllerKind convertKind(pb::ControllerType t, Validator& v) {
  switch (t) {
    case pb::CONTROLLER_CLASSIC: return quad::control::ControllerKind::kClassic;
    case pb::CONTROLLER_MODIFIED: return quad::control::ControllerKind::kModified;
  }
  v.fail("controller.initial_controller = " + std::to_string(static_cast<int>(t)) +
         ": must be CONTROLLER_CLASSIC or CONTROLLER_MODIFIED");
  return quad::control::ControllerKind::kClassic;
}

ControllerConfig convertController(const pb::ControllerSection& c, Validator& v) {
  ControllerConfig out{};
  out.initial = convertKind(c.initial_controller(), v);
  detail::WeightDiagonals d{};
  if (c.has_weights()) {
    const pb::Weights& w = c.weights();
    detail::checkWeightName(w, "controller.weights.name", /*required=*/false, v);
    d = detail::convertWeightDiagonals(w.q_diag().data(), w.q_diag_size(),
                                       "controller.weights.q_diag", w.r_diag().data(),
                                       w.r_diag_size(), "controller.weights.r_diag", v);
  } else {
    // Q = I6, R = I3: the middle weight set of eq. (81).
    d.q.fill(1.0);
    d.r.fill(1.0);
  }
  out.q_diag = d.q;
  out.r_diag = d.r;
  out.weights = detail::toSdreWeights(d);
  out.altitude = detail::convertAltitude(c.altitude(), "controller.altitude", v);
  v.closed("controller.status_period_ms", c.status_period_ms(), 10.0, 60000.0);
  out.status_period_s = c.status_period_ms() * kMsToS;
  v.closed("controller.control_thread_priority", c.control_thread_priority(), 0.0, 99.0);
  out.control_thread_priority = static_cast<int>(c.control_thread_priority());  // ditto
  out.cpu_affinity = convertCpuAffinity(c.cpu_affinity(), "controller.cpu_affinity", v);
  v.closed("controller.max_swap_requests_per_s", c.max_swap_requests_per_s(), 0.01, 1000.0);
  out.max_swap_requests_per_s = c.max_swap_requests_per_s();
  v.closed("controller.swap_request_burst", c.swap_request_burst(), 1.0, 1000.0);
  out.swap_request_burst = c.swap_request_burst();
  if (v.closed("controller.test_clock_shift_ms", c.test_clock_shift_ms(), -86400000.0,
               86400000.0)) {
    out.test_clock_shift_ns = static_cast<int64_t>(std::llround(c.test_clock_shift_ms() * 1e6));
  }
  v.closed("controller.ownership_strength", c.ownership_strength(), 1.0,
           static_cast<double>(kMaxOwnershipStrength));
  out.ownership_strength = c.ownership_strength();
  if (c.has_instance_name()) {
    const std::string error = instanceNameError(c.instance_name());
    if (!error.empty()) v.fail("controller.instance_name = '" + c.instance_name() + "': " + error);
    out.instance_name = c.instance_name();
  }
  return out;
}

MonitorConfig convertMonitor(const pb::MonitorSection& m, Validator& v) {
  MonitorConfig out{};
  v.closed("monitor.window_s", m.window_s(), 0.1, 3600.0);
  out.window_s = m.window_s();
  v.closed("monitor.every_nth_cycle", m.every_nth_cycle(), 1.0, 1000000.0);
  out.every_nth_cycle = m.every_nth_cycle();
  v.closed("monitor.flush_period_ms", m.flush_period_ms(), 10.0, 500.0);
  out.flush_period_s = m.flush_period_ms() * kMsToS;
  v.openClosed("monitor.transient_s", m.transient_s(), 0.0, 60.0);
  out.transient_s = m.transient_s();
  v.closed("monitor.max_vehicles", m.max_vehicles(), 1.0, static_cast<double>(kMaxMonitorVehicles));
  out.max_vehicles = m.max_vehicles();
  return out;
}

DiscoveryConfig convertDiscovery(const pb::DiscoverySection& d, Validator& v) {
  DiscoveryConfig out{};
  v.closed("discovery.new_participants_per_s", d.new_participants_per_s(), 0.1, 10000.0);
  out.new_participants_per_s = d.new_participants_per_s();
  v.closed("discovery.new_participant_burst", d.new_participant_burst(), 1.0, 1000.0);
  out.new_participant_burst = d.new_participant_burst();
  v.closed("discovery.rate_limited_hold_s", d.rate_limited_hold_s(), 0.5, 3600.0);
  out.rate_limited_hold_s = d.rate_limited_hold_s();
  return out;
}

impair::ImpairmentConfig convertLink(const pb::LinkImpairment& l, const std::string& path,
                                     Validator& v) {
  const std::string pre = path + ".";
  impair::ImpairmentConfig out;
  v.closed(pre + "delay_ms", l.delay_ms(), 0.0, 10000.0);
  out.fixed_delay_ms = l.delay_ms();
  out.jitter = detail::convertJitter(l.jitter(), pre + "jitter", v);
  out.loss = detail::convertLoss(l.loss(), pre + "loss", v);
  switch (l.order()) {
    case pb::DELIVER_BY_RELEASE_TIME: out.ordering = impair::Ordering::kReleaseTime; break;
    case pb::DELIVER_FIFO: out.ordering = impair::Ordering::kFifo; break;
    default:
      v.fail(pre + "order = " + std::to_string(static_cast<int>(l.order())) +
             ": must be DELIVER_BY_RELEASE_TIME or DELIVER_FIFO");
  }
  v.closed(pre + "max_queue", l.max_queue(), 1.0, 65536.0);
  out.max_queue = l.max_queue();
  return out;
}

InjectionConfig convertInjection(const pb::LatencyInjection& i, Validator& v) {
  InjectionConfig out;
  out.seed = i.seed();
  if (i.has_state_to_controller()) {
    out.state_to_controller =
        convertLink(i.state_to_controller(), "injection.state_to_controller", v);
  }
  if (i.has_control_to_plant()) {
    out.control_to_plant = convertLink(i.control_to_plant(), "injection.control_to_plant", v);
  }
  return out;
}

}  // namespace

pb::SystemConfig parseSystemConfigText(const std::string& text, const std::string& source_name) {
  pb::SystemConfig msg;
  detail::parseText(text, source_name, &msg);
  return msg;
}

SystemConfig validateSystemConfig(const pb::SystemConfig& msg, const std::string& source_name) {
  Validator v(source_name);
  SystemConfig out{};
  v.require("vehicle_id", msg.vehicle_id(), msg.vehicle_id() <= kMaxVehicleId,
            "in [0, 2147483647] (< 2^31)");
  out.vehicle_id = msg.vehicle_id();
  out.params = detail::convertParams(msg.params(), "params", v);
  out.actuator = detail::convertActuator(msg.actuator(), "actuator", v);
  out.loop = convertLoop(msg.loop(), v);
  out.plant = convertPlant(msg.plant(), msg.loop(), v);
  out.controller = convertController(msg.controller(), v);
  out.monitor = convertMonitor(msg.monitor(), v);
  out.injection = convertInjection(msg.injection(), v);
  out.discovery = convertDiscovery(msg.discovery(), v);
  if (!v.errors().empty()) detail::throwErrors(v.errors());
  return out;
}

SystemConfig parseSystemConfig(const std::string& text, const std::string& source_name) {
  return validateSystemConfig(parseSystemConfigText(text, source_name), source_name);
}

SystemConfig loadSystemConfig(const std::string& path) {
  return parseSystemConfig(detail::readConfigFile(path, "system config"), path);
}

std::string readSystemConfigFile(const std::string& path) {
  return detail::readConfigFile(path, "system config");
}

SystemConfig defaultSystemConfig() {
  return parseSystemConfig("", "<defaults>");
}

std::string validateWeightDiagonals(const std::array<double, 6>& q,
                                    const std::array<double, 3>& r) {
  Validator v;
  detail::convertWeightDiagonals(q.data(), 6, "q_diag", r.data(), 3, "r_diag", v);
  std::string all;
  for (const auto& e : v.errors()) {
    if (!all.empty()) all += "; ";
    all += e;
  }
  return all;
}

quad::control::SdreWeights weightsFromDiagonals(const std::array<double, 6>& q,
                                                const std::array<double, 3>& r) {
  const std::string error = validateWeightDiagonals(q, r);
  if (!error.empty()) throw std::invalid_argument("weightsFromDiagonals: " + error);
  return detail::toSdreWeights({q, r});
}

}  // namespace quad::config

namespace quad::config {

std::string instanceNameError(const std::string& name) {
  if (name.empty() || name.size() > kMaxInstanceNameLength) {
    return "must have 1 to " + std::to_string(kMaxInstanceNameLength) + " characters, has " +
           std::to_string(name.size());
  }
  for (const char ch : name) {
    if (!isNameChar(ch)) return "allowed characters are A-Z a-z 0-9 . _ -";
  }
  return {};
}

std::string defaultInstanceName() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0 || host[0] == '\0') std::snprintf(host, sizeof host, "host");
  std::string name = std::string(host) + "-" + std::to_string(static_cast<long>(getpid()));
  for (char& ch : name) {
    if (!isNameChar(ch)) ch = '_';
  }
  if (name.size() > kMaxInstanceNameLength) name = name.substr(name.size() - kMaxInstanceNameLength);
  return name;
}

}  // namespace quad::config
