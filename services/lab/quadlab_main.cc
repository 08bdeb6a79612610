// quadlab: runs a latency campaign (common/config/campaign.proto): every case of its groups,
// judged by the group's pass criteria; prints a results table and writes DIR/cases.csv,
// DIR/junit.xml and, with a margin block, the delay-margin table DIR/margins.csv.
// Design and outputs: docs/latency_lab.md.

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <string>
#include <vector>

#include "common/config/campaign_config.h"
#include "services/lab/campaign.h"
#include "services/lab/offline_runner.h"
#include "services/runtime/files.h"
#include "services/runtime/startup.h"
#include "services/runtime/summary.h"

namespace {

constexpr const char* kUsage = R"(usage: quadlab --campaign FILE [--out DIR]

Runs a latency campaign: every case of its groups (laws x weight sets x delays x jitter x loss x
repetitions) flown from the campaign's scenario, each judged by its group's pass criteria.

  --campaign FILE  campaign, protobuf text format (schema: common/config/campaign.proto;
                   example: deploy/config/paper_campaign.pb.txt)
  --out DIR        output folder, created if missing (default: results/campaign/<name>)
  -h, --help       this text

Modes (campaign field mode):
  CAMPAIGN_DETERMINISTIC  offline (common/sim, no DDS): the control delayed by d whole loop
                          periods, the input over [t_k, t_k+1) computed from state k - d (as
                          the lockstep plant's plant.lockstep_delay_periods); bit for bit
                          reproducible
  CAMPAIGN_REALTIME       over DDS in real time, the delay (d / rate_hz [ms]), jitter and loss
                          injected on the controls the plant receives

Criteria (each optional, per group): max_attitude_deviation from the same law's undelayed
offline run, max over t of ||x_I - x_I,ref||_inf [rad, rad/s]; max_final_attitude_norm
||x_I(T)||_2; no_failsafe; max_loop_latency_p99_ms [ms] (real time). A run that stopped early
(left the state envelope, the controller threw) fails the first two. "conv" is the convergence
verdict of common/sim/delay_margin.h (||x_I|| peaks lower over the last quarter of the run than
over the third); J is the attitude cost of eq. (19).

Outputs: DIR/cases.csv (one row per case, the table's figures and more), DIR/junit.xml (one
testsuite per group, one testcase per case; a failing must-pass case has a <failure>, a failing
informative case a <skipped>), DIR/margins.csv with a margin block (per law x weight set, the
theoretical margin of the linearised loop beside the deterministic bisection). Plots:
deploy/plot.py campaign DIR, or deploy/run_campaign.sh for both steps. Then a key=value summary.

Exit status: 0 every must-pass case passed, 1 a must-pass case failed, 2 bad arguments or
campaign, 3 a runtime failure (an output cannot be written, a run failed to start).
)";

constexpr int kExitCaseFailed = 1;
constexpr int kExitRuntime = 3;

void writeFile(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) throw std::runtime_error("cannot write '" + path + "': " + std::strerror(errno));
  f << text;
  if (!f.flush()) throw std::runtime_error("error writing '" + path + "'");
}

int fly(quad::services::Startup& startup, const std::string& campaign_path, std::string out) {
  const quad::config::CampaignConfig campaign = quad::config::loadCampaignConfig(campaign_path);
  if (campaign.mode == quad::config::CampaignMode::kRealtime) {
    throw quad::config::ConfigError(campaign_path +
                                    ": mode = CAMPAIGN_REALTIME: not available in this build "
                                    "(needs services/lab/realtime)");
  }
  (void)startup;
  quad::lab::OfflineRunner runner(campaign);
  if (out.empty()) out = "results/campaign/" + campaign.name;
  const quad::services::ResourceUsage usage;

  try {
    quad::services::createDirectories(out);
    const std::vector<quad::lab::CaseSpec> cases = quad::lab::expandCases(campaign);
    std::printf("Campaign %s: %zu cases in %zu groups, %s, %.3f s at %g Hz (%ld steps) each\n\n",
                campaign.name.c_str(), cases.size(), campaign.groups.size(),
                quad::config::toString(campaign.mode), campaign.scenario.duration_s,
                campaign.scenario.rate_hz, campaign.scenario.steps);
    std::fflush(stdout);
    std::vector<quad::lab::CaseResult> results;
    results.reserve(cases.size());
    for (const auto& spec : cases) {
      const auto& group = campaign.groups[static_cast<std::size_t>(spec.group)];
      quad::lab::CaseResult r;
      r.spec = spec;
      r.outcome = runner.run(spec);
      r.judgement = quad::lab::judge(group.criteria, group.must_pass, r.outcome);
      r.theory_margin_periods = runner.theoryMarginPeriods(spec.law, spec.weights);
      results.push_back(std::move(r));
    }
    std::printf("%s", quad::lab::resultsTable(campaign, results).c_str());
    writeFile(out + "/cases.csv", quad::lab::casesCsv(campaign, results));
    writeFile(out + "/junit.xml", quad::lab::junitXml(campaign, results));

    if (campaign.margin) {
      std::vector<quad::lab::MarginRow> rows;
      for (const auto& w : campaign.margin->weights) {
        for (const auto law : campaign.margin->laws) {
          rows.push_back(runner.margin(law, w, campaign.margin->max_delay_periods));
        }
      }
      std::printf(
          "\nDelay margin at %g Hz: theory (the loop linearised at hover, zero-order hold, least "
          "attitude channel)\nbeside the deterministic bisection over the scenario (smallest "
          "delay that stops converging):\n%s",
          campaign.scenario.rate_hz,
          quad::lab::marginsTable(rows, campaign.margin->max_delay_periods).c_str());
      writeFile(out + "/margins.csv", quad::lab::marginsCsv(rows, campaign.scenario.rate_hz));
    }

    const quad::lab::Tally t = quad::lab::tally(results);
    std::printf("\n");
    quad::services::KeyValueSummary summary;
    summary.text("campaign", campaign.name)
        .text("mode", quad::config::toString(campaign.mode))
        .count("cases", results.size())
        .count("passed", static_cast<uint64_t>(t.passed))
        .count("failed", static_cast<uint64_t>(t.failed))
        .count("failed_informative", static_cast<uint64_t>(t.failed_informative))
        .text("out", out);
    usage.addTo(&summary);
    summary.print(stdout);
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
  quad::services::Startup startup("quadlab", kUsage, {false, false, nullptr});
  std::string campaign_path, out;
  startup.args().option("--campaign", &campaign_path);
  startup.args().option("--out", &out);
  startup.parse(argc, argv);
  if (campaign_path.empty()) throw quad::services::UsageError("--campaign FILE is required");
  return fly(startup, campaign_path, out);
}

}  // namespace

int main(int argc, char** argv) {
  return quad::services::runMain(
      "quadlab", [&] { return run(argc, argv); }, quad::services::Signals::kDefault);
}
