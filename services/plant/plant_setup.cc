#include "services/plant/plant_setup.h"

#include "services/runtime/clock.h"

namespace quad::plant {

std::string terminalReason(const TerminalState& t) {
  return "step " + std::to_string(t.from_seq) + " -> " + std::to_string(t.from_seq + 1) +
         " gave " + model::describe(t.violation) + " (plant.state_envelope)";
}

PlantCoreOptions coreOptions(const config::SystemConfig& cfg) {
  PlantCoreOptions o;
  o.vehicle_id = cfg.vehicle_id;
  o.params = cfg.params;
  o.actuator = cfg.actuator;
  o.dt_s = cfg.loop.dt_s;
  o.failsafe_after_periods = cfg.plant.failsafe_after_periods;
  o.x0 = cfg.plant.x0;
  o.lockstep = cfg.plant.mode == config::PlantMode::kLockstep;
  o.steps = cfg.plant.steps;
  o.envelope = cfg.plant.state_envelope;
  o.delay_periods = cfg.plant.lockstep_delay_periods;
  o.max_control_age_periods = cfg.plant.max_control_age_periods;
  if (!o.lockstep) o.state_deadline_ns = services::secondsToNs(cfg.loop.deadline_s);
  return o;
}

void addSummary(const config::SystemConfig& cfg, const PlantCore& core, const Counters& c,
                services::KeyValueSummary* out) {
  const stats::Summary lat = core.latency();
  const auto us = [](int64_t ns) { return static_cast<double>(ns) * 1e-3; };
  out->text("mode", cfg.plant.mode == config::PlantMode::kLockstep ? "lockstep" : "realtime")
      .count("lockstep_delay_periods", static_cast<uint64_t>(cfg.plant.lockstep_delay_periods))
      .count("max_control_age_periods", static_cast<uint64_t>(cfg.plant.max_control_age_periods))
      .count("cycles", c.cycles)
      .count("controls_on_time", c.controls_on_time)
      .count("controls_late", c.controls_late)
      .count("controls_applied_late", c.controls_applied_late)
      .count("controls_missing", c.controls_missing)
      .count("controls_duplicate", c.controls_duplicate)
      .count("controls_rejected", c.controls_rejected)
      .count("states_resent", c.states_resent)
      .count("failsafe_entries", c.failsafe_entries)
      .count("failsafe_exits", c.failsafe_exits)
      .count("failsafe_cycles", c.failsafe_cycles)
      .count("overruns", c.overruns)
      .count("deadline_misses", c.deadline_misses)
      .count("deadline_misses_queued", c.deadline_misses_queued)
      .count("deadline_misses_timer_late", c.deadline_misses_timer_late)
      .count("dds_deadline_misses", c.dds_deadline_misses)
      .fixed("state_gap_max_ms", static_cast<double>(c.state_gap_max_ns) * 1e-6, 3)
      .fixed("loop_latency_p50_us", us(lat.p50), 3)
      .fixed("loop_latency_p99_us", us(lat.p99), 3)
      .fixed("loop_latency_max_us", us(lat.max), 3);
  // One-way per direction across clocks that differ: the controller's clock minus the plant's,
  // estimated from the four timestamps of each answered cycle (stats::OneWayLatency).
  const OneWayReport ow = core.oneWay();
  if (ow.clock.valid) {
    out->fixed("clock_offset_us", ow.clock.offset_ns * 1e-3, 3)
        .fixed("clock_offset_bound_us", ow.clock.bound_ns * 1e-3, 3);
  } else {
    out->text("clock_offset_us", "-").text("clock_offset_bound_us", "-");
  }
  if (ow.clock.drift_valid) {
    out->fixed("clock_drift_ppm", ow.clock.drift_ppm, 3);
  } else {
    out->text("clock_drift_ppm", "-");
  }
  out->count("clock_exchanges_refused", ow.exchanges_refused)
      .count("clock_restarts", ow.clock_restarts)
      .count("one_way_samples", ow.to_controller.count)
      .fixed("one_way_to_controller_p50_us", us(ow.to_controller.p50), 3)
      .fixed("one_way_to_controller_p99_us", us(ow.to_controller.p99), 3)
      .fixed("one_way_to_plant_p50_us", us(ow.to_plant.p50), 3)
      .fixed("one_way_to_plant_p99_us", us(ow.to_plant.p99), 3)
      .fixed("one_way_largest_bound_us", ow.largest_bound_ns * 1e-3, 3)
      .count("one_way_negative", ow.delays_negative);
  out->exact("final_attitude_norm", core.state().x.segment<6>(6).norm())
      .exact("sim_time_s", core.state().t)
      .text("terminal", core.terminal() ? "state_envelope" : "none");
  if (core.terminal()) out->text("terminal_reason", terminalReason(*core.terminal()));
}

}  // namespace quad::plant
