#include "common/config/campaign_config.h"

#include <cmath>
#include <map>
#include <set>

#include "common/config/campaign.pb.h"
#include "common/config/validation.h"
#include "common/sim/delay_line.h"

namespace quad::config {
namespace {

using detail::formatDouble;
using detail::indexed;
using detail::Validator;

constexpr double kMaxRate = 10000.0;
constexpr long kMinSteps = 8;  // the convergence verdict compares the last two quarters
constexpr double kStepTolerance = 1e-9;
constexpr double kMaxCriterion = 1000.0;   // [rad, rad/s]
constexpr double kMaxLatencyMs = 60000.0;  // [ms]

CampaignScenario convertScenario(const pb::CampaignScenario& s, Validator& v) {
  CampaignScenario out{};
  out.duration_s = s.duration_s();
  out.rate_hz = s.rate_hz();
  out.dt_s = 1.0 / s.rate_hz();
  out.steps = 0;
  const bool duration_ok =
      v.openClosed("scenario.duration_s", s.duration_s(), 0.0, kMaxCampaignDuration);
  const bool rate_ok = v.closed("scenario.rate_hz", s.rate_hz(), 1.0, kMaxRate);
  if (duration_ok && rate_ok) {
    const double ratio = s.duration_s() * s.rate_hz();
    const long steps = std::lround(ratio);
    const std::string path = "scenario.duration_s * scenario.rate_hz";
    if (std::abs(ratio - static_cast<double>(steps)) > kStepTolerance * ratio) {
      v.fail(path + " = " + formatDouble(ratio) +
             ": must be a whole number of steps (within 1e-9 relative)");
    } else if (steps < kMinSteps) {
      v.fail(path + " = " + formatDouble(ratio) +
             ": must be at least 8 steps (the convergence verdict compares the run's last two "
             "quarters)");
    } else {
      out.steps = steps;
    }
  }
  out.x0 = detail::convertInitialState(s.initial_state(), "scenario.initial_state", v);
  out.max_control_age_periods = s.max_control_age_periods();
  v.closed("scenario.max_control_age_periods", s.max_control_age_periods(), 0.0, 10000.0);
  return out;
}

std::vector<control::ControllerKind> convertLaws(const google::protobuf::RepeatedField<int>& laws,
                                                 const std::string& path, Validator& v) {
  if (laws.empty()) return {control::ControllerKind::kClassic, control::ControllerKind::kModified};
  std::vector<control::ControllerKind> out;
  std::set<int> seen;
  for (int i = 0; i < laws.size(); ++i) {
    const int law = laws.Get(i);
    if (law != pb::CONTROLLER_CLASSIC && law != pb::CONTROLLER_MODIFIED) {
      v.fail(indexed(path, i) + " = " + std::to_string(law) +
             ": must be CONTROLLER_CLASSIC or CONTROLLER_MODIFIED");
      continue;
    }
    if (!seen.insert(law).second) {
      v.fail(indexed(path, i) + " = " +
             pb::ControllerType_Name(static_cast<pb::ControllerType>(law)) +
             ": listed twice (each law at most once)");
      continue;
    }
    out.push_back(law == pb::CONTROLLER_CLASSIC ? control::ControllerKind::kClassic
                                                : control::ControllerKind::kModified);
  }
  return out;
}

std::vector<NamedWeights> convertWeightList(
    const google::protobuf::RepeatedPtrField<pb::Weights>& list, const std::string& path,
    Validator& v) {
  if (list.empty()) return paperWeightSets();
  std::vector<NamedWeights> out;
  std::map<std::string, int> first_index;
  for (int i = 0; i < list.size(); ++i) {
    const pb::Weights& w = list.Get(i);
    const std::string at = indexed(path, i);
    NamedWeights nw;
    nw.name = w.name();
    if (detail::checkWeightName(w, at + ".name", /*required=*/true, v)) {
      const auto [it, inserted] = first_index.emplace(w.name(), i);
      if (!inserted) {
        v.fail(at + ".name = \"" + w.name() + "\": duplicate of " + indexed(path, it->second) +
               ".name (names must be unique)");
      }
    }
    nw.weights = detail::toSdreWeights(
        detail::convertWeightDiagonals(w.q_diag().data(), w.q_diag_size(), at + ".q_diag",
                                       w.r_diag().data(), w.r_diag_size(), at + ".r_diag", v));
    out.push_back(nw);
  }
  return out;
}

std::vector<long> convertDelays(const pb::CaseGroup& g, const std::string& path, Validator& v) {
  const double max_delay = static_cast<double>(sim::kMaxDelayPeriods);
  std::vector<long> out;
  for (int i = 0; i < g.delay_periods_size(); ++i) {
    if (v.closed(indexed(path + ".delay_periods", i), g.delay_periods(i), 0.0, max_delay)) {
      out.push_back(static_cast<long>(g.delay_periods(i)));
    }
  }
  if (g.has_delay_range()) {
    const pb::DelayRange& r = g.delay_range();
    const std::string pre = path + ".delay_range.";
    const bool first_ok = v.closed(pre + "first", r.first(), 0.0, max_delay);
    bool last_ok = false;
    if (first_ok) {
      last_ok =
          v.require(pre + "last", r.last(), r.last() >= r.first() && r.last() <= max_delay,
                    "in [" + pre + "first (= " + std::to_string(r.first()) + "), 10000] [periods]");
    }
    const bool step_ok = v.closed(pre + "step", r.step(), 1.0, max_delay);
    if (first_ok && last_ok && step_ok) {
      for (long d = r.first(); d <= static_cast<long>(r.last()); d += r.step()) out.push_back(d);
    }
  }
  if (g.delay_periods_size() == 0 && !g.has_delay_range()) out.push_back(0);
  std::set<long> seen;
  for (const long d : out) {
    if (!seen.insert(d).second) {
      v.fail(path + ": delay " + std::to_string(d) +
             " [periods] listed twice (delay_periods and delay_range together give each delay "
             "at most once)");
      break;
    }
  }
  return out;
}

std::string jitterLabel(const impair::JitterConfig& j) {
  switch (j.kind) {
    case impair::JitterKind::kNone: return "none";
    case impair::JitterKind::kUniform: return "uniform:" + formatDouble(j.uniform_width_ms) + "ms";
    case impair::JitterKind::kNormal: return "normal:" + formatDouble(j.normal_stddev_ms) + "ms";
    case impair::JitterKind::kSpikes:
      return "spikes:p" + formatDouble(j.spike_probability) + "/" + formatDouble(j.spike_min_ms) +
             "-" + formatDouble(j.spike_max_ms) + "ms/a" + formatDouble(j.spike_alpha);
  }
  return "none";
}

std::string lossLabel(const impair::LossConfig& l) {
  switch (l.kind) {
    case impair::LossKind::kNone: return "none";
    case impair::LossKind::kIndependent: return "indep:" + formatDouble(l.probability);
    case impair::LossKind::kGilbertElliott:
      return "ge:" + formatDouble(l.p_good_to_bad) + "/" + formatDouble(l.p_bad_to_good) + "/" +
             formatDouble(l.loss_good) + "/" + formatDouble(l.loss_bad);
  }
  return "none";
}

PassCriteria convertCriteria(const pb::PassCriteria& c, const std::string& path, bool realtime,
                             Validator& v) {
  PassCriteria out;
  const std::string pre = path + ".";
  if (c.has_max_attitude_deviation()) {
    v.closed(pre + "max_attitude_deviation", c.max_attitude_deviation(), 0.0, kMaxCriterion);
    out.max_attitude_deviation = c.max_attitude_deviation();
  }
  if (c.has_max_final_attitude_norm()) {
    v.closed(pre + "max_final_attitude_norm", c.max_final_attitude_norm(), 0.0, kMaxCriterion);
    out.max_final_attitude_norm = c.max_final_attitude_norm();
  }
  out.no_failsafe = c.no_failsafe();
  if (c.has_max_loop_latency_p99_ms()) {
    if (!realtime) {
      v.fail(pre +
             "max_loop_latency_p99_ms: CAMPAIGN_REALTIME only (the deterministic loop has "
             "no loop latency); mode is CAMPAIGN_DETERMINISTIC");
    } else {
      v.openClosed(pre + "max_loop_latency_p99_ms", c.max_loop_latency_p99_ms(), 0.0,
                   kMaxLatencyMs);
    }
    out.max_loop_latency_p99_ms = c.max_loop_latency_p99_ms();
  }
  return out;
}

CaseGroupConfig convertGroup(const pb::CaseGroup& g, const std::string& path, bool realtime,
                             Validator& v) {
  CaseGroupConfig out;
  out.name = g.name();
  if (!g.has_name() || g.name().empty()) {
    v.fail(path + ".name: required ([a-z0-9_]+)");
  } else if (!detail::isValidName(g.name())) {
    v.fail(path + ".name = \"" + g.name() + "\": must match [a-z0-9_]+");
  }
  out.laws = convertLaws(g.law(), path + ".law", v);
  out.weights = convertWeightList(g.weights(), path + ".weights", v);
  out.delay_periods = convertDelays(g, path, v);
  const std::string rt_only =
      ": CAMPAIGN_REALTIME only (the deterministic loop delays by whole "
      "periods, without jitter or loss); mode is CAMPAIGN_DETERMINISTIC";
  if (!realtime && g.jitter_size() > 0) v.fail(path + ".jitter" + rt_only);
  if (!realtime && g.loss_size() > 0) v.fail(path + ".loss" + rt_only);
  for (int i = 0; i < g.jitter_size(); ++i) {
    JitterValue j;
    j.config = detail::convertJitter(g.jitter(i), indexed(path + ".jitter", i), v);
    j.label = jitterLabel(j.config);
    j.message = g.jitter(i);
    out.jitter.push_back(j);
  }
  if (out.jitter.empty()) out.jitter.push_back({"none", {}, {}});
  for (int i = 0; i < g.loss_size(); ++i) {
    LossValue l;
    l.config = detail::convertLoss(g.loss(i), indexed(path + ".loss", i), v);
    l.label = lossLabel(l.config);
    l.message = g.loss(i);
    out.loss.push_back(l);
  }
  if (out.loss.empty()) out.loss.push_back({"none", {}, {}});
  out.repetitions = g.repetitions();
  if (v.closed(path + ".repetitions", g.repetitions(), 1.0, kMaxRepetitions) && !realtime &&
      g.repetitions() != 1) {
    v.fail(path + ".repetitions = " + std::to_string(g.repetitions()) +
           ": must be 1 with CAMPAIGN_DETERMINISTIC (its runs are identical bit for bit)");
  }
  out.criteria = convertCriteria(g.criteria(), path + ".criteria", realtime, v);
  out.must_pass = g.must_pass();
  return out;
}

std::string folderOf(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return "";
  return path.substr(0, slash == 0 ? 1 : slash);
}

}  // namespace

const char* toString(CampaignMode mode) {
  return mode == CampaignMode::kRealtime ? "realtime" : "deterministic";
}

std::vector<NamedWeights> paperWeightSets() {
  const auto make = [](const char* name, double q, double r) {
    NamedWeights w;
    w.name = name;
    w.weights.q = q * Eigen::Matrix<double, 6, 6>::Identity();
    w.weights.r = r * Eigen::Matrix3d::Identity();
    return w;
  };
  return {make("q1_r100", 1, 100), make("q1_r1", 1, 1), make("q100_r1", 100, 1)};
}

CampaignConfig parseCampaignConfig(const std::string& text, const std::string& source_name,
                                   const std::string& base_dir) {
  pb::Campaign msg;
  detail::parseText(text, source_name, &msg);

  Validator v(source_name);
  CampaignConfig out;
  out.name = msg.name();
  if (!msg.has_name() || msg.name().empty()) {
    v.fail("name: required ([a-z0-9_]+)");
  } else if (!detail::isValidName(msg.name())) {
    v.fail("name = \"" + msg.name() + "\": must match [a-z0-9_]+");
  }
  bool realtime = false;
  switch (msg.mode()) {
    case pb::CAMPAIGN_DETERMINISTIC: out.mode = CampaignMode::kDeterministic; break;
    case pb::CAMPAIGN_REALTIME:
      out.mode = CampaignMode::kRealtime;
      realtime = true;
      break;
    default:
      out.mode = CampaignMode::kDeterministic;
      v.fail("mode = " + std::to_string(static_cast<int>(msg.mode())) +
             ": must be CAMPAIGN_DETERMINISTIC or CAMPAIGN_REALTIME");
  }
  out.scenario = convertScenario(msg.scenario(), v);

  if (msg.case_group_size() == 0) v.fail("case_group: at least one group is required");
  std::map<std::string, int> first_index;
  double total = 0;
  for (int i = 0; i < msg.case_group_size(); ++i) {
    const std::string path = indexed("case_group", i);
    out.groups.push_back(convertGroup(msg.case_group(i), path, realtime, v));
    const CaseGroupConfig& g = out.groups.back();
    if (!g.name.empty()) {
      const auto [it, inserted] = first_index.emplace(g.name, i);
      if (!inserted) {
        v.fail(path + ".name = \"" + g.name + "\": duplicate of " +
               indexed("case_group", it->second) + ".name (names must be unique)");
      }
    }
    total += static_cast<double>(g.laws.size()) * static_cast<double>(g.weights.size()) *
             static_cast<double>(g.delay_periods.size()) * static_cast<double>(g.jitter.size()) *
             static_cast<double>(g.loss.size()) * static_cast<double>(g.repetitions);
  }
  out.total_cases = 0;
  if (total > static_cast<double>(kMaxCampaignCases)) {
    v.fail("case_group: " + formatDouble(total) +
           " cases in all (laws x weights x delays x jitter x loss x repetitions, summed over "
           "the groups): must be at most 10000");
  } else {
    out.total_cases = static_cast<long>(total);
  }

  out.seed = msg.seed();
  if (msg.has_margin()) {
    const pb::MarginTable& m = msg.margin();
    MarginTableConfig t;
    t.laws = convertLaws(m.law(), "margin.law", v);
    t.weights = convertWeightList(m.weights(), "margin.weights", v);
    t.max_delay_periods = m.max_delay_periods();
    v.closed("margin.max_delay_periods", m.max_delay_periods(), 1.0,
             static_cast<double>(sim::kMaxDelayPeriods));
    if (m.has_realtime_max_delay_ms()) {
      if (!realtime) {
        v.fail(
            "margin.realtime_max_delay_ms: CAMPAIGN_REALTIME only (it flies over DDS); mode "
            "is CAMPAIGN_DETERMINISTIC");
      } else {
        v.openClosed("margin.realtime_max_delay_ms", m.realtime_max_delay_ms(), 0.0, 10000.0);
      }
      t.realtime_max_delay_ms = m.realtime_max_delay_ms();
    }
    out.margin = t;
  }

  if (msg.has_system_config() && msg.system_config().empty()) {
    v.fail("system_config: must name a file when present (omit it for system.proto's defaults)");
  }
  if (!v.errors().empty()) detail::throwErrors(v.errors());

  // The base system config: its own errors name its own path.
  if (msg.has_system_config()) {
    std::string path = msg.system_config();
    if (path[0] != '/' && !base_dir.empty()) path = base_dir + "/" + path;
    out.system_config_path = path;
    out.system_message = parseSystemConfigText(readSystemConfigFile(path), path);
    out.system = validateSystemConfig(out.system_message, path);
  } else {
    out.system = defaultSystemConfig();
  }
  // The scenario's initial state must be one the plant may fly.
  Validator envelope_check(source_name);
  detail::checkInsideEnvelope(
      out.scenario.x0, "scenario.initial_state", out.system.plant.state_envelope,
      (out.system_config_path.empty() ? std::string("<defaults>") : out.system_config_path) +
          " plant.state_envelope",
      envelope_check);
  if (!envelope_check.errors().empty()) detail::throwErrors(envelope_check.errors());
  return out;
}

CampaignConfig loadCampaignConfig(const std::string& path) {
  return parseCampaignConfig(detail::readConfigFile(path, "campaign config"), path, folderOf(path));
}

}  // namespace quad::config
