// sdre_realtime_margin: the real-time delay margin of one law and weight set, measured by
// bisection over DDS (services/lab/realtime/realtime_margin.h).

#include <google/protobuf/text_format.h>

#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "services/lab/realtime/realtime_margin.h"
#include "services/runtime/shutdown.h"
#include "services/runtime/startup.h"

namespace {

constexpr const char* kUsage =
    R"(usage: sdre_realtime_margin --bin-dir DIR --out DIR [--config FILE]
                            [--controller classic|modified] [--q Q --r R] [--duration S]
                            [--max-delay-ms X] [--resolution-ms X] [--domain N] [--profiles FILE]

The real-time delay margin of one SDRE law and weight set: quad_controller and quad_plant fly the
system config in real time over DDS, one run after the other, with a fixed delay on the
controls (injection control_to_plant.delay_ms) and the plant applying late controls
(plant.max_control_age_periods, set to cover every delay tried); the smallest delay at which a
run stops converging is found by bisection. A run converges if the plant completes (exit 3, the
terminal safe state, does not), never enters the failsafe, and ||x_I|| peaks lower over the last
quarter of the run than over the third (common/sim/delay_margin.h).

  --bin-dir DIR        build/services (plant/quad_plant, controller/quad_controller)
  --out DIR            each run's files in DIR/delay_<ms>ms/ (config, trajectory.csv, *.out, *.log)
  --config FILE        system config (protobuf text; default: the built-in defaults, Q = I, R = I,
                       1 kHz, 10 s from eq. (82)); its other injection fields are kept
  --controller LAW     classic or modified: overrides controller.initial_controller
  --q Q, --r R         Q = Q I6, R = R I3: override controller.weights (both or neither)
  --duration S         overrides plant.duration_s [s]
  --max-delay-ms X     largest delay tried [ms], in (0, 10000]; default 100
  --resolution-ms X    stop when the bracket is this narrow [ms], > 0; default one loop period
  --domain N           DDS domain of every run (default $QUAD_DDS_DOMAIN, else 0)
  --profiles FILE      QoS profiles (deploy/dds/quad_qos.xml)
  --keystore DIR       the services' DDS-Security keystore (default $QUAD_DDS_KEYSTORE)
  --insecure           the services run without DDS-Security
  -h, --help           this text

A run whose plant overran (woke more than a period late, so that simulated time fell behind and
the delay spans fewer periods than delay / T) in more than 1 % of its cycles is flown again, at
most twice; the last flight counts.

Output: one line per delay (delay [ms], the delay the inputs flew with, seq - answered_seq median
[periods], loop latency p50 [ms], failsafe entries, overruns, flights, plant exit, the peaks of
||x_I|| over the third and last quarter, the final ||x_I||, the verdict, wall time [s]), then
key=value lines: undelayed_converges, found, first_diverging_ms, first_diverging_periods,
first_diverging_lag_periods, last_converging_ms, last_converging_periods, runs, flights. SIGINT/SIGTERM stop the run in flight and its processes.

Exit status: 0 on success, 2 on bad arguments or config, 1 on a runtime failure.
)";

int run(int argc, char** argv) {
  quad::services::Startup startup("sdre_realtime_margin", kUsage);
  std::string bin_dir, out_dir, controller, q_text, r_text, duration_text, max_text, res_text;
  startup.args().option("--bin-dir", &bin_dir);
  startup.args().option("--out", &out_dir);
  startup.args().option("--controller", &controller);
  startup.args().option("--q", &q_text);
  startup.args().option("--r", &r_text);
  startup.args().option("--duration", &duration_text);
  startup.args().option("--max-delay-ms", &max_text);
  startup.args().option("--resolution-ms", &res_text);
  startup.parse(argc, argv);
  using quad::services::UsageError;
  if (bin_dir.empty()) throw UsageError("--bin-dir DIR is required");
  if (out_dir.empty()) throw UsageError("--out DIR is required");
  if (q_text.empty() != r_text.empty()) throw UsageError("--q and --r go together");

  std::vector<quad::services::ConfigOverride> overrides;
  if (!controller.empty()) {
    if (controller != "classic" && controller != "modified") {
      throw UsageError("--controller '" + controller + "': must be classic or modified");
    }
    overrides.push_back(
        {"--controller", controller, [controller](quad::config::pb::SystemConfig* m) {
           m->mutable_controller()->set_initial_controller(
               controller == "classic" ? quad::config::pb::CONTROLLER_CLASSIC
                                       : quad::config::pb::CONTROLLER_MODIFIED);
         }});
  }
  if (!q_text.empty()) {
    const double q = quad::services::parseNumber("--q", q_text, 0.0, 1e12, "a weight in (0, 1e12]");
    const double r = quad::services::parseNumber("--r", r_text, 0.0, 1e12, "a weight in (0, 1e12]");
    overrides.push_back(
        {"--q/--r", q_text + "/" + r_text, [q, r](quad::config::pb::SystemConfig* m) {
           auto* w = m->mutable_controller()->mutable_weights();
           w->clear_q_diag();
           w->clear_r_diag();
           w->add_q_diag(q);
           w->add_r_diag(r);
         }});
  }
  if (!duration_text.empty()) {
    const double s =
        quad::services::parseNumber("--duration", duration_text, 0.0, 86400.0, "in (0, 86400] [s]");
    overrides.push_back({"--duration", duration_text, [s](quad::config::pb::SystemConfig* m) {
                           m->mutable_plant()->set_duration_s(s);
                         }});
  }
  const quad::config::SystemConfig cfg = startup.systemConfig(overrides);  // validates
  quad::config::pb::SystemConfig msg = quad::config::parseSystemConfigText(
      startup.configText(), startup.configPath().empty() ? "defaults" : startup.configPath());
  for (const auto& o : overrides) o.apply(&msg);
  std::string text;
  if (!google::protobuf::TextFormat::PrintToString(msg, &text)) {
    throw std::runtime_error("cannot print the config");
  }

  quad::lab::RealtimeMarginSpec spec;
  spec.base.system_config_text = text;
  spec.base.domain_id = 0;
  if (!startup.domainFlag().empty()) {
    spec.base.domain_id = static_cast<int>(
        quad::services::parseNumber("--domain", startup.domainFlag(), 0, 232, "in [0, 232]"));
  } else if (const char* env = std::getenv("QUAD_DDS_DOMAIN"); env != nullptr && *env != '\0') {
    spec.base.domain_id = static_cast<int>(
        quad::services::parseNumber("QUAD_DDS_DOMAIN", env, 0, 232, "in [0, 232]"));
  }
  spec.base.bin_dir = bin_dir;
  spec.base.profiles = startup.profilesFlag();
  spec.base.keystore = startup.keystoreFlag();
  spec.base.insecure = startup.insecureFlag();
  spec.base.work_dir = out_dir;
  spec.base.timeout_s = cfg.plant.duration_s + 60.0;
  spec.base.cancelled = [] { return quad::services::Shutdown::requested(); };
  if (!max_text.empty()) {
    spec.max_delay_ms = quad::services::parseNumber("--max-delay-ms", max_text, 1e-9, 10000.0,
                                                    "in (0, 10000] [ms]");
  }
  if (!res_text.empty()) {
    spec.resolution_ms = quad::services::parseNumber("--resolution-ms", res_text, 1e-6, 10000.0,
                                                     "in (0, 10000] [ms]");
  }

  const auto& w = cfg.controller;
  std::printf(
      "Real-time delay margin: %s law, Q = diag(%g, ...), R = diag(%g, ...), %g Hz, %.3f s "
      "per run, domain %d\n\n",
      quad::control::toString(w.initial), w.q_diag[0], w.r_diag[0], cfg.loop.rate_hz,
      cfg.plant.duration_s, spec.base.domain_id);
  std::printf("%10s %8s %9s %8s %8s %7s %4s %10s %10s %10s %-10s %7s\n", "delay[ms]", "lag[T]",
              "loop[ms]", "failsafe", "overruns", "flights", "exit", "peak_q3", "peak_q4",
              "|x_I(T)|", "verdict", "wall[s]");
  std::fflush(stdout);
  const quad::lab::RealtimeMargin m = quad::lab::measureRealtimeDelayMargin(spec);
  for (const auto& r : m.flown) {
    std::printf("%10.4g %8.0f %9.3f %8llu %8llu %7d %4d %10.4g %10.4g %10.4g %-10s %7.2f\n",
                r.delay_ms, r.answer_lag_p50_periods, r.loop_latency_p50_ms,
                static_cast<unsigned long long>(r.failsafe_entries),
                static_cast<unsigned long long>(r.overruns), r.flights, r.plant_exit,
                r.peak_third_quarter, r.peak_last_quarter, r.final_attitude_norm,
                r.converging ? "converges" : "diverges", r.wall_time_s);
  }
  std::printf(
      "\nundelayed_converges=%d\nfound=%d\nfirst_diverging_ms=%g\nfirst_diverging_periods=%g\n"
      "first_diverging_lag_periods=%g\nlast_converging_ms=%g\nlast_converging_periods=%g\n"
      "runs=%d\nflights=%d\n",
      m.undelayed_converges ? 1 : 0, m.found ? 1 : 0, m.first_diverging_ms,
      m.first_diverging_periods, m.first_diverging_lag_periods, m.last_converging_ms,
      m.last_converging_periods, m.runs, m.flights);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return quad::services::runMain("sdre_realtime_margin", [&] { return run(argc, argv); });
}
