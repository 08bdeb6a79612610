#include "services/lab/campaign.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace quad::lab {
namespace {

const char* lawName(control::ControllerKind k) {
  return control::toString(k);
}

std::string check(const CriterionResult& c) {
  if (!c.checked) return "-";
  return c.pass ? "PASS" : "FAIL";
}

std::string latencyText(const CaseOutcome& o) {
  return o.loop_latency_p99_ms ? formatFigure(*o.loop_latency_p99_ms) : std::string("-");
}

/// The CSV's columns; the table shows a subset with the same text per field.
const std::vector<std::string>& csvHeader() {
  static const std::vector<std::string> h = {"case",
                                             "group",
                                             "law",
                                             "weights",
                                             "delay_periods",
                                             "delay_ms",
                                             "jitter",
                                             "loss",
                                             "rep",
                                             "seed",
                                             "stop",
                                             "converging",
                                             "cost",
                                             "max_attitude_deviation",
                                             "deviation_check",
                                             "final_attitude_norm",
                                             "final_norm_check",
                                             "failsafe_entries",
                                             "failsafe_check",
                                             "loop_latency_p99_ms",
                                             "latency_check",
                                             "must_pass",
                                             "verdict",
                                             "theory_margin_periods",
                                             "theory_margin_ms",
                                             "wall_time_s"};
  return h;
}

std::vector<std::string> csvFields(const config::CampaignConfig& c, const CaseResult& r) {
  const CaseSpec& s = r.spec;
  const CaseOutcome& o = r.outcome;
  const CaseJudgement& j = r.judgement;
  const config::CaseGroupConfig& g = c.groups[static_cast<std::size_t>(s.group)];
  return {std::to_string(s.index),
          g.name,
          lawName(s.law),
          s.weights.name,
          std::to_string(s.delay_periods),
          formatFigure(s.delay_ms),
          s.jitter.label,
          s.loss.label,
          std::to_string(s.repetition),
          std::to_string(s.seed),
          toString(o.stop),
          o.converging ? "1" : "0",
          formatFigure(o.cost),
          formatFigure(o.max_attitude_deviation),
          check(j.deviation),
          formatFigure(o.final_attitude_norm),
          check(j.final_norm),
          std::to_string(o.failsafe_entries),
          check(j.failsafe),
          o.loop_latency_p99_ms ? formatFigure(*o.loop_latency_p99_ms) : std::string(""),
          check(j.latency),
          g.must_pass ? "1" : "0",
          toString(j.verdict),
          formatFigure(r.theory_margin_periods),
          formatFigure(r.theory_margin_periods * 1e3 / c.scenario.rate_hz),
          formatFigure(o.wall_time_s)};
}

void add(std::string* out, const std::string& piece) {
  if (!out->empty()) *out += "; ";
  *out += piece;
}

}  // namespace

std::vector<CaseSpec> expandCases(const config::CampaignConfig& campaign) {
  std::vector<CaseSpec> out;
  out.reserve(static_cast<std::size_t>(std::max(0L, campaign.total_cases)));
  for (std::size_t gi = 0; gi < campaign.groups.size(); ++gi) {
    const config::CaseGroupConfig& g = campaign.groups[gi];
    for (const auto& w : g.weights) {
      for (const auto law : g.laws) {
        for (const long d : g.delay_periods) {
          for (const auto& jitter : g.jitter) {
            for (const auto& loss : g.loss) {
              for (uint32_t rep = 0; rep < g.repetitions; ++rep) {
                CaseSpec s;
                s.group = static_cast<int>(gi);
                s.index = static_cast<long>(out.size());
                s.law = law;
                s.weights = w;
                s.delay_periods = d;
                s.delay_ms = static_cast<double>(d) * 1e3 / campaign.scenario.rate_hz;
                s.jitter = jitter;
                s.loss = loss;
                s.repetition = rep;
                s.seed = campaign.seed + rep;
                s.name = std::string("law=") + lawName(law) + " weights=" + w.name +
                         " delay=" + std::to_string(d) + " jitter=" + jitter.label +
                         " loss=" + loss.label + " rep=" + std::to_string(rep);
                out.push_back(std::move(s));
              }
            }
          }
        }
      }
    }
  }
  return out;
}

const char* toString(Stop stop) {
  switch (stop) {
    case Stop::kNone: return "none";
    case Stop::kLeftEnvelope: return "left_envelope";
    case Stop::kControllerError: return "controller_error";
    case Stop::kRuntimeError: return "runtime_error";
  }
  return "none";
}

const char* toString(Verdict v) {
  switch (v) {
    case Verdict::kPass: return "PASS";
    case Verdict::kFail: return "FAIL";
    case Verdict::kFailInformative: return "FAIL-INFO";
    case Verdict::kError: return "ERROR";
  }
  return "PASS";
}

std::string CaseJudgement::violations() const {
  std::string out;
  for (const CriterionResult* c : {&deviation, &final_norm, &failsafe, &latency}) {
    if (c->checked && !c->pass) add(&out, c->violation);
  }
  return out;
}

CaseJudgement judge(const config::PassCriteria& criteria, bool must_pass,
                    const CaseOutcome& outcome) {
  CaseJudgement j;
  const bool stopped = outcome.stop != Stop::kNone;
  const std::string stop_text = std::string("the run stopped early (") + toString(outcome.stop) +
                                (outcome.stop_detail.empty() ? "" : ": " + outcome.stop_detail) +
                                ")";
  const auto bound = [&](CriterionResult* r, const char* name, double figure,
                         const std::optional<double>& limit) {
    if (!limit) return;
    r->checked = true;
    if (stopped) {
      r->pass = false;
      r->violation = std::string(name) + ": " + stop_text;
    } else if (!(figure <= *limit)) {  // NaN fails
      r->pass = false;
      r->violation = std::string(name) + ": " + formatFigure(figure) + " > " + formatFigure(*limit);
    }
  };
  bound(&j.deviation, "max_attitude_deviation", outcome.max_attitude_deviation,
        criteria.max_attitude_deviation);
  bound(&j.final_norm, "max_final_attitude_norm", outcome.final_attitude_norm,
        criteria.max_final_attitude_norm);
  if (criteria.no_failsafe) {
    j.failsafe.checked = true;
    if (outcome.failsafe_entries > 0) {
      j.failsafe.pass = false;
      j.failsafe.violation =
          "no_failsafe: " + std::to_string(outcome.failsafe_entries) + " failsafe entries";
    }
  }
  if (criteria.max_loop_latency_p99_ms) {
    j.latency.checked = true;
    if (!outcome.loop_latency_p99_ms) {
      j.latency.pass = false;
      j.latency.violation = "max_loop_latency_p99_ms: no loop latency measured";
    } else if (!(*outcome.loop_latency_p99_ms <= *criteria.max_loop_latency_p99_ms)) {
      j.latency.pass = false;
      j.latency.violation =
          "max_loop_latency_p99_ms: " + formatFigure(*outcome.loop_latency_p99_ms) + " > " +
          formatFigure(*criteria.max_loop_latency_p99_ms);
    }
  }
  const bool pass = j.deviation.pass && j.final_norm.pass && j.failsafe.pass && j.latency.pass;
  j.verdict = pass ? Verdict::kPass : (must_pass ? Verdict::kFail : Verdict::kFailInformative);
  if (outcome.stop == Stop::kRuntimeError) j.verdict = Verdict::kError;
  return j;
}

double attitudeDeviation(const sim::Trajectory& a, const sim::Trajectory& b) {
  const std::size_t n = std::min(a.x.size(), b.x.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    worst = std::max(worst, (a.x[k].segment<6>(6) - b.x[k].segment<6>(6)).cwiseAbs().maxCoeff());
  }
  return worst;
}

std::string formatFigure(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string casesCsv(const config::CampaignConfig& campaign,
                     const std::vector<CaseResult>& results) {
  std::string out;
  const auto line = [&](const std::vector<std::string>& fields) {
    for (std::size_t i = 0; i < fields.size(); ++i) {
      if (i) out += ',';
      out += fields[i];  // no field holds a comma, quote or newline (names are [a-z0-9_]+)
    }
    out += '\n';
  };
  line(csvHeader());
  for (const auto& r : results) line(csvFields(campaign, r));
  return out;
}

Tally tally(const std::vector<CaseResult>& results) {
  Tally t;
  for (const auto& r : results) {
    switch (r.judgement.verdict) {
      case Verdict::kPass: ++t.passed; break;
      case Verdict::kFail: ++t.failed; break;
      case Verdict::kFailInformative: ++t.failed_informative; break;
      case Verdict::kError: ++t.errors; break;
    }
  }
  return t;
}

std::string resultsTable(const config::CampaignConfig& campaign,
                         const std::vector<CaseResult>& results) {
  // Columns of the CSV shown in the table, in this order (the CSV adds seed, must_pass,
  // theory_margin_periods, theory_margin_ms and wall_time_s).
  static const std::vector<std::pair<std::string, std::string>> kColumns = {
      {"case", "case"},
      {"group", "group"},
      {"law", "law"},
      {"weights", "weights"},
      {"delay_periods", "d[T]"},
      {"delay_ms", "d[ms]"},
      {"jitter", "jitter"},
      {"loss", "loss"},
      {"rep", "rep"},
      {"stop", "stop"},
      {"converging", "conv"},
      {"cost", "J"},
      {"max_attitude_deviation", "dev"},
      {"deviation_check", "dev?"},
      {"final_attitude_norm", "|x_I(T)|"},
      {"final_norm_check", "norm?"},
      {"failsafe_entries", "fs"},
      {"failsafe_check", "fs?"},
      {"loop_latency_p99_ms", "p99[ms]"},
      {"latency_check", "p99?"},
      {"verdict", "verdict"}};
  const auto& header = csvHeader();
  std::vector<std::size_t> index;
  for (const auto& [column, title] : kColumns) {
    index.push_back(
        static_cast<std::size_t>(std::find(header.begin(), header.end(), column) - header.begin()));
  }
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> titles;
  for (const auto& [column, title] : kColumns) titles.push_back(title);
  rows.push_back(titles);
  for (const auto& r : results) {
    const auto all = csvFields(campaign, r);
    std::vector<std::string> row;
    for (std::size_t k = 0; k < index.size(); ++k) {
      std::string v = all[index[k]];
      if (v.empty()) v = "-";  // no figure (the CSV leaves the field empty)
      row.push_back(v);
    }
    rows.push_back(row);
  }
  std::vector<std::size_t> width(kColumns.size(), 0);
  for (const auto& row : rows) {
    for (std::size_t k = 0; k < row.size(); ++k) width[k] = std::max(width[k], row[k].size());
  }
  std::string out;
  for (const auto& row : rows) {
    std::string line;
    for (std::size_t k = 0; k < row.size(); ++k) {
      if (k) line += "  ";
      line += row[k];
      if (k + 1 < row.size()) line += std::string(width[k] - row[k].size(), ' ');
    }
    out += line + "\n";
  }
  const Tally t = tally(results);
  out += std::to_string(results.size()) + " cases: " + std::to_string(t.passed) + " passed, " +
         std::to_string(t.failed) + " failed (must pass), " + std::to_string(t.failed_informative) +
         " failed (informative)" +
         (t.errors > 0 ? ", " + std::to_string(t.errors) + " errors" : "") + "\n";
  return out;
}

std::string xmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    switch (ch) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default:
        if (c < 0x20 && ch != '\t' && ch != '\n' && ch != '\r') {
          out += '?';
        } else {
          out += ch;
        }
    }
  }
  return out;
}

std::string junitXml(const config::CampaignConfig& campaign,
                     const std::vector<CaseResult>& results) {
  const auto seconds = [](double s) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3f", s);
    return std::string(buf);
  };
  const auto attr = [](const std::string& s) { return "\"" + xmlEscape(s) + "\""; };
  std::ostringstream body;
  double total_time = 0;
  for (std::size_t gi = 0; gi < campaign.groups.size(); ++gi) {
    const auto& g = campaign.groups[gi];
    std::vector<const CaseResult*> mine;
    double time = 0;
    for (const auto& r : results) {
      if (r.spec.group == static_cast<int>(gi)) {
        mine.push_back(&r);
        time += r.outcome.wall_time_s;
      }
    }
    std::vector<CaseResult> copy;
    for (const auto* r : mine) copy.push_back(*r);
    const Tally t = tally(copy);
    total_time += time;
    body << "  <testsuite name=" << attr(g.name) << " tests=\"" << mine.size() << "\" failures=\""
         << t.failed << "\" errors=\"" << t.errors << "\" skipped=\"" << t.failed_informative
         << "\" time=\"" << seconds(time) << "\">\n";
    body << "    <properties>\n"
         << "      <property name=\"mode\" value=" << attr(config::toString(campaign.mode))
         << "/>\n"
         << "      <property name=\"must_pass\" value=\"" << (g.must_pass ? "true" : "false")
         << "\"/>\n"
         << "    </properties>\n";
    for (const CaseResult* r : mine) {
      const CaseOutcome& o = r->outcome;
      body << "    <testcase classname=" << attr(campaign.name + "." + g.name)
           << " name=" << attr(r->spec.name) << " time=\"" << seconds(o.wall_time_s) << "\">\n";
      const std::string violations = r->judgement.violations();
      if (r->judgement.verdict == Verdict::kFail) {
        body << "      <failure type=\"criteria\" message=" << attr(violations) << ">"
             << xmlEscape(violations) << "</failure>\n";
      } else if (r->judgement.verdict == Verdict::kError) {
        body << "      <error type=\"runtime\" message=" << attr(o.stop_detail) << ">"
             << xmlEscape(o.stop_detail) << "</error>\n";
      } else if (r->judgement.verdict == Verdict::kFailInformative) {
        body << "      <skipped message="
             << attr("informative case (must_pass: false) failed: " + violations) << "/>\n";
      }
      std::string out = std::string("stop=") + toString(o.stop) + "\n";
      if (!o.stop_detail.empty()) out += "stop_detail=" + o.stop_detail + "\n";
      out += std::string("converging=") + (o.converging ? "1" : "0") + "\n";
      out += "cost=" + formatFigure(o.cost) + "\n";
      out += "max_attitude_deviation=" + formatFigure(o.max_attitude_deviation) + "\n";
      out += "final_attitude_norm=" + formatFigure(o.final_attitude_norm) + "\n";
      out += "failsafe_entries=" + std::to_string(o.failsafe_entries) + "\n";
      out += "loop_latency_p99_ms=" + latencyText(o) + "\n";
      out += "theory_margin_periods=" + formatFigure(r->theory_margin_periods) + "\n";
      body << "      <system-out>" << xmlEscape(out) << "</system-out>\n";
      body << "    </testcase>\n";
    }
    body << "  </testsuite>\n";
  }
  const Tally t = tally(results);
  std::ostringstream xml;
  xml << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<testsuites name=" << attr(campaign.name) << " tests=\"" << results.size()
      << "\" failures=\"" << t.failed << "\" errors=\"" << t.errors << "\" skipped=\""
      << t.failed_informative << "\" time=\"" << seconds(total_time) << "\">\n"
      << body.str() << "</testsuites>\n";
  return xml.str();
}

std::string measuredText(const MarginRow& row, long max_delay_periods) {
  if (!row.undelayed_converges) return "none";
  if (!row.found) return "> " + std::to_string(max_delay_periods);
  return std::to_string(row.first_diverging);
}

std::string realtimeText(const MarginRow& row, double realtime_max_delay_ms, double rate_hz) {
  if (!row.realtime_measured) return "-";
  if (!row.realtime_undelayed_converges) return "none";
  if (!row.realtime_found) return "> " + formatFigure(realtime_max_delay_ms * rate_hz / 1e3);
  return formatFigure(row.realtime_first_diverging_periods);
}

std::string marginsCsv(const std::vector<MarginRow>& rows, double rate_hz) {
  std::string out =
      "law,weights,rate_hz,theory_margin_periods,theory_margin_ms,theory_critical_periods,"
      "crossover_rad_s,phase_margin_deg,undelayed_converges,measured_found,"
      "measured_first_diverging_periods,measured_runs,measured_wall_time_s,"
      "realtime_undelayed_converges,realtime_found,realtime_first_diverging_ms,"
      "realtime_first_diverging_periods,realtime_first_diverging_lag_periods,realtime_runs,"
      "realtime_wall_time_s\n";
  for (const auto& r : rows) {
    out += std::string(lawName(r.law)) + "," + r.weights + "," + formatFigure(rate_hz) + "," +
           formatFigure(r.theory_periods) + "," + formatFigure(r.theory_ms) + "," +
           std::to_string(r.theory_critical_periods) + "," + formatFigure(r.crossover_rad_s) + "," +
           formatFigure(r.phase_margin_deg) + "," + (r.undelayed_converges ? "1" : "0") + "," +
           (r.found ? "1" : "0") + "," + std::to_string(r.first_diverging) + "," +
           std::to_string(r.runs) + "," + formatFigure(r.wall_time_s);
    if (r.realtime_measured) {
      out += std::string(",") + (r.realtime_undelayed_converges ? "1" : "0") + "," +
             (r.realtime_found ? "1" : "0") + "," + formatFigure(r.realtime_first_diverging_ms) +
             "," + formatFigure(r.realtime_first_diverging_periods) + "," +
             formatFigure(r.realtime_first_diverging_lag_periods) + "," +
             std::to_string(r.realtime_runs) + "," + formatFigure(r.realtime_wall_time_s);
    } else {
      out += ",,,,,,,";
    }
    out += "\n";
  }
  return out;
}

std::string marginsTable(const std::vector<MarginRow>& rows, long max_delay_periods,
                         double realtime_max_delay_ms, double rate_hz) {
  const bool realtime =
      std::any_of(rows.begin(), rows.end(), [](const MarginRow& r) { return r.realtime_measured; });
  std::string out;
  char buf[320];
  std::snprintf(buf, sizeof buf, "%-10s %-9s | %10s %9s %5s %10s %7s | %8s %5s %8s", "weights",
                "law", "tau[T]", "tau[ms]", "d_th", "w_c", "PM[deg]", "d_meas", "runs", "time[s]");
  out += buf;
  if (realtime) {
    std::snprintf(buf, sizeof buf, " | %8s %7s %5s %8s", "d_rt[T]", "lag[T]", "runs", "time[s]");
    out += buf;
  }
  out += "\n";
  for (const auto& r : rows) {
    const std::string d_th = r.theory_critical_periods < 0
                                 ? std::string("inf")
                                 : std::to_string(r.theory_critical_periods);
    std::snprintf(buf, sizeof buf, "%-10s %-9s | %10s %9s %5s %10s %7s | %8s %5d %8s",
                  r.weights.c_str(), lawName(r.law), formatFigure(r.theory_periods).c_str(),
                  formatFigure(r.theory_ms).c_str(), d_th.c_str(),
                  formatFigure(r.crossover_rad_s).c_str(), formatFigure(r.phase_margin_deg).c_str(),
                  measuredText(r, max_delay_periods).c_str(), r.runs,
                  formatFigure(r.wall_time_s).c_str());
    out += buf;
    if (realtime) {
      std::snprintf(
          buf, sizeof buf, " | %8s %7s %5d %8s",
          realtimeText(r, realtime_max_delay_ms, rate_hz).c_str(),
          r.realtime_measured ? formatFigure(r.realtime_first_diverging_lag_periods).c_str() : "-",
          r.realtime_runs, formatFigure(r.realtime_wall_time_s).c_str());
      out += buf;
    }
    out += "\n";
  }
  return out;
}

}  // namespace quad::lab
