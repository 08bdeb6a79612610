// quadlab: runs a latency campaign (common/config/campaign.proto): every case of its groups,
// judged by the group's pass criteria; prints a results table and writes DIR/cases.csv,
// DIR/junit.xml and, with a margin block, the delay-margin table DIR/margins.csv.
// Design and outputs: docs/latency_lab.md.

#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "common/config/campaign_config.h"
#include "services/lab/campaign.h"
#include "services/lab/offline_runner.h"
#include "services/lab/realtime/realtime_margin.h"
#include "services/lab/realtime/realtime_run.h"
#include "services/lab/realtime_cases.h"
#include "services/runtime/cli.h"
#include "services/runtime/files.h"
#include "services/runtime/shutdown.h"
#include "services/runtime/startup.h"
#include "services/runtime/summary.h"

namespace {

constexpr const char* kUsage =
    R"(usage: quadlab --campaign FILE [--out DIR] [--bin-dir DIR] [--domain N]
               [--profiles FILE] [--keystore DIR | --insecure]

Runs a latency campaign: every case of its groups (laws x weight sets x delays x jitter x loss x
repetitions) flown from the campaign's scenario, each judged by its group's pass criteria.

  --campaign FILE  campaign, protobuf text format (schema: common/config/campaign.proto;
                   example: deploy/config/paper_campaign.pb.txt)
  --out DIR        output folder, created if missing (default: results/campaign/<name>)
  --bin-dir DIR    CAMPAIGN_REALTIME: the folder with plant/quad_plant and
                   controller/quad_controller (default: the folder above quadlab's own,
                   i.e. build/services)
  --domain N       CAMPAIGN_REALTIME: DDS domain id of every run, in [0, 232] (default
                   $QUAD_DDS_DOMAIN, else 0)
  --profiles FILE  CAMPAIGN_REALTIME: Fast DDS QoS profiles (default: $QUAD_DDS_PROFILES, else
                   the services' own default, deploy/dds/quad_qos.xml)
  --keystore DIR   CAMPAIGN_REALTIME: the services' DDS-Security keystore (default
                   $QUAD_DDS_KEYSTORE; deploy/make_keystore.sh makes one)
  --insecure       CAMPAIGN_REALTIME: the services run without DDS-Security
  -h, --help       this text

Modes (campaign field mode):
  CAMPAIGN_DETERMINISTIC  offline (common/sim, no DDS): the control delayed by d whole loop
                          periods, the input over [t_k, t_k+1) computed from state k - d (as
                          the lockstep plant's plant.lockstep_delay_periods); bit for bit
                          reproducible
  CAMPAIGN_REALTIME       over DDS in real time, one case after the other: quad_controller and
                          quad_plant as child processes, the delay (d / rate_hz [ms]), jitter
                          and loss injected on the controls the plant receives, late controls
                          applied (plant.max_control_age_periods); each run's files in
                          DIR/runs/case_<n>/

Criteria (each optional, per group): max_attitude_deviation from the same law's undelayed
offline run, max over t of ||x_I - x_I,ref||_inf [rad, rad/s]; max_final_attitude_norm
||x_I(T)||_2; no_failsafe; max_loop_latency_p99_ms [ms] (real time). A run that stopped early
(left the state envelope, the controller threw) fails the first two. "conv" is the convergence
verdict of common/sim/delay_margin.h (||x_I|| peaks lower over the last quarter of the run than
over the third); J is the attitude cost of eq. (19).

Outputs: DIR/cases.csv (one row per case, the table's figures and more), DIR/junit.xml (one
testsuite per group, one testcase per case; a failing must-pass case has a <failure>, a failing
informative case a <skipped>, a case whose real-time run failed an <error>), DIR/margins.csv
with a margin block (per law x weight set, the theoretical margin of the linearised loop beside
the deterministic bisection and, with margin.realtime_max_delay_ms, the real-time one). Plots:
deploy/plot.py campaign DIR, or deploy/run_campaign.sh for both steps. Then a key=value summary.

Exit status: 0 every must-pass case passed, 1 a must-pass case failed, 2 bad arguments or
campaign, 3 a runtime failure (an output cannot be written, a real-time run failed: its case
shows stop=runtime_error, the other cases still run), or SIGINT/SIGTERM (the run in flight is
stopped, the cases flown so far are written).
)";

constexpr int kExitCaseFailed = 1;
constexpr int kExitRuntime = 3;

void writeFile(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) throw std::runtime_error("cannot write '" + path + "': " + std::strerror(errno));
  f << text;
  if (!f.flush()) throw std::runtime_error("error writing '" + path + "'");
}

/// Where and how the real-time cases fly.
struct RealtimeSetup {
  int domain = 0;
  std::string bin_dir, profiles, keystore;
  bool insecure = false;
};

/// build/services: the folder above the one holding this executable (build/services/lab).
std::string defaultBinDir() {
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return "";
  return self.parent_path().parent_path().string();
}

RealtimeSetup realtimeSetup(const quad::services::Startup& startup, const std::string& bin_dir) {
  RealtimeSetup r;
  const auto domain = [](const std::string& what, const std::string& text) {
    const double v = quad::services::parseNumber(what, text, 0, 232, "a whole number in [0, 232]");
    if (v != static_cast<double>(static_cast<int>(v))) {
      throw quad::services::UsageError(what + " '" + text +
                                       "': must be a whole number in [0, 232]");
    }
    return static_cast<int>(v);
  };
  if (!startup.domainFlag().empty()) {
    r.domain = domain("--domain", startup.domainFlag());
  } else if (const char* env = std::getenv("QUAD_DDS_DOMAIN"); env != nullptr && *env != '\0') {
    r.domain = domain("QUAD_DDS_DOMAIN", env);
  }
  r.bin_dir = bin_dir.empty() ? defaultBinDir() : bin_dir;
  r.profiles = startup.profilesFlag();
  r.keystore = startup.keystoreFlag();
  r.insecure = startup.insecureFlag();
  return r;
}

/// Flies one REALTIME case; a failed run becomes a case stopped with Stop::kRuntimeError.
quad::lab::CaseOutcome flyRealtime(const quad::config::CampaignConfig& campaign,
                                   const quad::lab::CaseSpec& spec, const RealtimeSetup& setup,
                                   const std::string& out, quad::lab::OfflineRunner& runner) {
  quad::lab::RealtimeRunSpec run;
  run.system_config_text = quad::lab::realtimeCaseConfigText(campaign, spec);
  run.domain_id = setup.domain;
  run.bin_dir = setup.bin_dir;
  run.profiles = setup.profiles;
  run.keystore = setup.keystore;
  run.insecure = setup.insecure;
  run.work_dir = out + "/runs/case_" + std::to_string(spec.index);
  run.timeout_s = campaign.scenario.duration_s * 3.0 + campaign.system.plant.start_timeout_s + 30.0;
  run.cancelled = [] { return quad::services::Shutdown::requested(); };
  const auto start = std::chrono::steady_clock::now();
  try {
    return quad::lab::realtimeOutcome(quad::lab::runRealtime(run), runner, spec);
  } catch (const quad::lab::RealtimeRunCancelled&) {
    throw;
  } catch (const std::exception& e) {
    quad::lab::CaseOutcome o;
    o.stop = quad::lab::Stop::kRuntimeError;
    o.stop_detail = e.what();
    o.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return o;
  }
}

/// The real-time margin of one margin row (CAMPAIGN_REALTIME with realtime_max_delay_ms).
void measureRealtimeMargin(const quad::config::CampaignConfig& campaign,
                           const quad::config::NamedWeights& weights, const RealtimeSetup& setup,
                           const std::string& out, quad::lab::MarginRow* row) {
  quad::lab::CaseSpec spec;
  spec.law = row->law;
  spec.weights = weights;
  spec.seed = campaign.seed;
  spec.name = "margin";
  quad::lab::RealtimeMarginSpec m;
  m.base.system_config_text = quad::lab::realtimeCaseConfigText(campaign, spec);
  m.base.domain_id = setup.domain;
  m.base.bin_dir = setup.bin_dir;
  m.base.profiles = setup.profiles;
  m.base.keystore = setup.keystore;
  m.base.insecure = setup.insecure;
  m.base.work_dir =
      out + "/runs/margin_" + std::string(quad::control::toString(row->law)) + "_" + weights.name;
  m.base.timeout_s =
      campaign.scenario.duration_s * 3.0 + campaign.system.plant.start_timeout_s + 30.0;
  m.base.cancelled = [] { return quad::services::Shutdown::requested(); };
  m.max_delay_ms = *campaign.margin->realtime_max_delay_ms;
  const auto start = std::chrono::steady_clock::now();
  const quad::lab::RealtimeMargin r = quad::lab::measureRealtimeDelayMargin(m);
  row->realtime_measured = true;
  row->realtime_undelayed_converges = r.undelayed_converges;
  row->realtime_found = r.found;
  row->realtime_first_diverging_ms = r.first_diverging_ms;
  row->realtime_first_diverging_periods = r.first_diverging_periods;
  row->realtime_first_diverging_lag_periods = r.first_diverging_lag_periods;
  row->realtime_runs = r.runs;
  row->realtime_wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

int fly(const quad::services::Startup& startup, const std::string& campaign_path, std::string out,
        const std::string& bin_dir) {
  const quad::config::CampaignConfig campaign = quad::config::loadCampaignConfig(campaign_path);
  const bool realtime = campaign.mode == quad::config::CampaignMode::kRealtime;
  const RealtimeSetup setup = realtimeSetup(startup, bin_dir);
  quad::lab::OfflineRunner runner(campaign);
  const std::vector<quad::lab::CaseSpec> cases = quad::lab::expandCases(campaign);
  if (realtime) {
    // Every case's system config is validated before anything flies.
    for (const auto& spec : cases) {
      const std::string text = quad::lab::realtimeCaseConfigText(campaign, spec);
      const std::string source =
          campaign_path + " case " + std::to_string(spec.index) + " (" + spec.name + ")";
      (void)quad::config::parseSystemConfig(text, source);
    }
  }
  if (out.empty()) out = "results/campaign/" + campaign.name;
  const quad::services::ResourceUsage usage;

  try {
    quad::services::createDirectories(out);
    std::printf("Campaign %s: %zu cases in %zu groups, %s, %.3f s at %g Hz (%ld steps) each",
                campaign.name.c_str(), cases.size(), campaign.groups.size(),
                quad::config::toString(campaign.mode), campaign.scenario.duration_s,
                campaign.scenario.rate_hz, campaign.scenario.steps);
    if (realtime) std::printf(", DDS domain %d", setup.domain);
    std::printf("\n\n");
    std::fflush(stdout);
    std::vector<quad::lab::CaseResult> results;
    results.reserve(cases.size());
    bool interrupted = false;
    long runtime_errors = 0;
    for (const auto& spec : cases) {
      if (quad::services::Shutdown::requested()) {
        interrupted = true;
        break;
      }
      const auto& group = campaign.groups[static_cast<std::size_t>(spec.group)];
      quad::lab::CaseResult r;
      r.spec = spec;
      if (realtime) {
        try {
          r.outcome = flyRealtime(campaign, spec, setup, out, runner);
        } catch (const quad::lab::RealtimeRunCancelled&) {
          interrupted = true;
          break;
        }
        if (r.outcome.stop == quad::lab::Stop::kRuntimeError) {
          ++runtime_errors;
          std::fprintf(stderr, "quadlab: case %ld (%s): %s\n", spec.index, spec.name.c_str(),
                       r.outcome.stop_detail.c_str());
        }
        std::printf("case %ld/%zu done: %s\n", spec.index + 1, cases.size(), spec.name.c_str());
        std::fflush(stdout);
      } else {
        r.outcome = runner.run(spec);
      }
      r.judgement = quad::lab::judge(group.criteria, group.must_pass, r.outcome);
      r.theory_margin_periods = runner.theoryMarginPeriods(spec.law, spec.weights);
      results.push_back(std::move(r));
    }
    if (realtime) std::printf("\n");
    std::printf("%s", quad::lab::resultsTable(campaign, results).c_str());
    writeFile(out + "/cases.csv", quad::lab::casesCsv(campaign, results));
    writeFile(out + "/junit.xml", quad::lab::junitXml(campaign, results));

    if (campaign.margin && !interrupted) {
      std::vector<quad::lab::MarginRow> rows;
      for (const auto& w : campaign.margin->weights) {
        for (const auto law : campaign.margin->laws) {
          rows.push_back(runner.margin(law, w, campaign.margin->max_delay_periods));
          if (campaign.margin->realtime_max_delay_ms) {
            try {
              measureRealtimeMargin(campaign, w, setup, out, &rows.back());
            } catch (const quad::lab::RealtimeRunCancelled&) {
              interrupted = true;
              break;
            }
          }
        }
        if (interrupted) break;
      }
      const double rt_max = campaign.margin->realtime_max_delay_ms.value_or(0.0);
      std::printf(
          "\nDelay margin at %g Hz: theory (the loop linearised at hover, zero-order hold, least "
          "attitude channel)\nbeside the deterministic bisection over the scenario (smallest "
          "delay that stops converging)%s:\n%s",
          campaign.scenario.rate_hz,
          rt_max > 0 ? " and the real-time one over DDS (d_rt, in periods)" : "",
          quad::lab::marginsTable(rows, campaign.margin->max_delay_periods, rt_max,
                                  campaign.scenario.rate_hz)
              .c_str());
      writeFile(out + "/margins.csv", quad::lab::marginsCsv(rows, campaign.scenario.rate_hz));
    }

    const quad::lab::Tally t = quad::lab::tally(results);
    std::printf("\n");
    quad::services::KeyValueSummary summary;
    summary.text("campaign", campaign.name)
        .text("mode", quad::config::toString(campaign.mode))
        .count("cases", cases.size())
        .count("flown", results.size())
        .count("passed", static_cast<uint64_t>(t.passed))
        .count("failed", static_cast<uint64_t>(t.failed))
        .count("failed_informative", static_cast<uint64_t>(t.failed_informative))
        .count("runtime_errors", static_cast<uint64_t>(runtime_errors))
        .count("interrupted", interrupted ? 1 : 0)
        .text("out", out);
    usage.addTo(&summary);
    summary.print(stdout);
    if (interrupted || runtime_errors > 0) {
      std::fprintf(stderr, "quadlab: %s\n",
                   interrupted ? "interrupted by a signal" : "a real-time run failed");
      return kExitRuntime;
    }
    return t.failed > 0 ? kExitCaseFailed : 0;
  } catch (const quad::config::ConfigError&) {
    throw;
  } catch (const std::exception& e) {
    std::fflush(stdout);
    std::fprintf(stderr, "quadlab: %s\n", e.what());
    return kExitRuntime;
  }
}

int run(int argc, char** argv) {
  quad::services::Startup startup("quadlab", kUsage, {false, true, nullptr});
  std::string campaign_path, out, bin_dir;
  startup.args().option("--campaign", &campaign_path);
  startup.args().option("--out", &out);
  startup.args().option("--bin-dir", &bin_dir);
  startup.parse(argc, argv);
  if (campaign_path.empty()) throw quad::services::UsageError("--campaign FILE is required");
  return fly(startup, campaign_path, out, bin_dir);
}

}  // namespace

int main(int argc, char** argv) {
  // Signals::kShutdown: SIGINT/SIGTERM set a flag that stops the real-time run in flight (its
  // services run in process groups of their own) and the campaign between cases.
  return quad::services::runMain("quadlab", [&] { return run(argc, argv); });
}
