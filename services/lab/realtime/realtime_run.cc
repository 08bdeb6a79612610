#include "services/lab/realtime/realtime_run.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "services/lab/realtime/child_process.h"

namespace quad::lab {

namespace {

using Clock = std::chrono::steady_clock;

constexpr int kMaxDomain = 232;                               // RTPS port mapping limit
constexpr std::chrono::milliseconds kControllerGrace{10000};  // SIGTERM -> summary -> exit
constexpr std::chrono::milliseconds kAbortGrace{2000};        // on a timeout or an exception
constexpr std::chrono::milliseconds kCancelPoll{20};
constexpr std::size_t kLogTailBytes = 2000;
constexpr int kPlantTerminalExit = 3;  // quad_plant's terminal safe state (docs/services.md)

std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::string tail(const std::string& path) {
  const std::string text = readText(path);
  if (text.size() <= kLogTailBytes) return text;
  return "[...]" + text.substr(text.size() - kLogTailBytes);
}

void writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw std::runtime_error("cannot write " + path);
}

/// A finite number from a CSV field or a summary value.
bool parseDouble(const std::string& s, double* out) {
  if (s.empty()) return false;
  char* end = nullptr;
  *out = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(*out);
}

double summaryNumber(const std::map<std::string, std::string>& kv, const std::string& key,
                     const std::string& source) {
  const auto it = kv.find(key);
  if (it == kv.end()) throw std::runtime_error(source + ": summary key " + key + " missing");
  double v = 0.0;
  if (!parseDouble(it->second, &v)) {
    throw std::runtime_error(source + ": summary key " + key + " = '" + it->second +
                             "': not a finite number");
  }
  return v;
}

uint64_t summaryCount(const std::map<std::string, std::string>& kv, const std::string& key,
                      const std::string& source) {
  const double v = summaryNumber(kv, key, source);
  if (v < 0.0 || v != std::floor(v)) {
    throw std::runtime_error(source + ": summary key " + key + " = " + kv.at(key) +
                             ": not a count");
  }
  return static_cast<uint64_t>(v);
}

/// Nearest-rank percentile of non-empty `v` (reordered).
double nearestRank(std::vector<double>& v, double p) {
  auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(v.size())));
  rank = std::clamp<std::size_t>(rank, 1, v.size());
  std::nth_element(v.begin(), v.begin() + static_cast<long>(rank - 1), v.end());
  return v[rank - 1];
}

void checkSpec(const RealtimeRunSpec& spec) {
  if (spec.bin_dir.empty()) throw std::invalid_argument("runRealtime: bin_dir is empty");
  if (spec.work_dir.empty()) throw std::invalid_argument("runRealtime: work_dir is empty");
  if (!(spec.timeout_s > 0.0) || !std::isfinite(spec.timeout_s)) {
    throw std::invalid_argument("runRealtime: timeout_s = " + std::to_string(spec.timeout_s) +
                                ": must be finite and > 0 [s]");
  }
  if (spec.domain_id < 0 || spec.domain_id > kMaxDomain) {
    throw std::invalid_argument("runRealtime: domain_id = " + std::to_string(spec.domain_id) +
                                ": must be in [0, 232]");
  }
}

}  // namespace

std::map<std::string, std::string> parseSummary(const std::string& text) {
  std::map<std::string, std::string> kv;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos || eq == 0) continue;
    const std::string key = line.substr(0, eq);
    if (key.find_first_of(" \t") != std::string::npos) continue;
    kv[key] = line.substr(eq + 1);
  }
  return kv;
}

sim::Trajectory parseTrajectoryCsv(const std::string& text, const model::Quadrotor& plant,
                                   const std::string& source) {
  std::istringstream in(text);
  std::string line;
  std::string header = "seq,t";
  for (int i = 1; i <= 12; ++i) header += ",x" + std::to_string(i);
  for (int i = 1; i <= 4; ++i) header += ",u" + std::to_string(i);
  header += ",answered_seq,controller,failsafe";
  if (!std::getline(in, line) || line != header) {
    throw std::runtime_error(source + ":1: expected the header '" + header + "'");
  }
  sim::Trajectory traj;
  std::vector<std::string> f;
  long line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string where = source + ":" + std::to_string(line_no) + ": ";
    f.clear();
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      f.push_back(
          line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (f.size() != 21) {
      throw std::runtime_error(where + "a row has 21 fields, this one " + std::to_string(f.size()));
    }
    double v[19];
    for (int i = 0; i < 19; ++i) {
      if (!parseDouble(f[static_cast<std::size_t>(i)], &v[i])) {
        throw std::runtime_error(where + "field " + std::to_string(i + 1) + " = '" +
                                 f[static_cast<std::size_t>(i)] + "': not a finite number");
      }
    }
    const long expected_seq = static_cast<long>(traj.t.size());
    if (v[0] != static_cast<double>(expected_seq)) {
      throw std::runtime_error(where + "seq " + f[0] + ": expected " +
                               std::to_string(expected_seq));
    }
    model::State x;
    for (int i = 0; i < 12; ++i) x(i) = v[2 + i];
    const model::Input u(v[14], v[15], v[16], v[17]);
    traj.t.push_back(v[1]);
    traj.x.push_back(x);
    traj.u.push_back(u);
    traj.answered.push_back(static_cast<long>(v[18]));
    traj.u_applied.push_back(plant.actuate(u).u);
  }
  return traj;
}

RealtimeRunResult runRealtime(const RealtimeRunSpec& spec) {
  checkSpec(spec);
  const config::SystemConfig cfg =
      config::parseSystemConfig(spec.system_config_text, "RealtimeRunSpec.system_config_text");
  if (cfg.plant.mode != config::PlantMode::kRealtime) {
    throw std::invalid_argument("runRealtime: plant.mode must be PLANT_REALTIME");
  }
  if (cfg.plant.steps <= 0) {
    throw std::invalid_argument("runRealtime: plant.duration_s must be > 0 (a bounded run)");
  }
  std::error_code ec;
  std::filesystem::create_directories(spec.work_dir, ec);
  if (ec) throw std::runtime_error("cannot create " + spec.work_dir + ": " + ec.message());
  const std::string dir = spec.work_dir + "/";
  const std::string config_path = dir + "system.pb.txt";
  const std::string trajectory_path = dir + "trajectory.csv";
  writeText(config_path, spec.system_config_text);
  std::filesystem::remove(trajectory_path, ec);  // a stale one must not pass for this run's

  const auto argv = [&](const std::string& bin) {
    std::vector<std::string> a = {spec.bin_dir + "/" + bin, "--config", config_path, "--domain",
                                  std::to_string(spec.domain_id)};
    if (!spec.keystore.empty()) {
      a.push_back("--keystore");
      a.push_back(spec.keystore);
    }
    if (spec.insecure) a.push_back("--insecure");
    if (!spec.profiles.empty()) {
      a.push_back("--profiles");
      a.push_back(spec.profiles);
    }
    return a;
  };
  RealtimeRunResult r;
  const Clock::time_point started = Clock::now();
  const Clock::time_point deadline = started + std::chrono::duration_cast<Clock::duration>(
                                                   std::chrono::duration<double>(spec.timeout_s));
  {
    // Destroyed in reverse order on an exception: the plant first, then the controller (each
    // SIGKILLed with its group if still running).
    ChildProcess controller(argv("controller/quad_controller"), dir + "controller.out",
                            dir + "controller.log");
    std::vector<std::string> plant_argv = argv("plant/quad_plant");
    plant_argv.push_back("--trajectory");
    plant_argv.push_back(trajectory_path);
    ChildProcess plant(plant_argv, dir + "plant.out", dir + "plant.log");
    std::optional<int> plant_exit;
    while (!plant_exit && Clock::now() < deadline) {
      plant_exit = plant.waitUntil(std::min(deadline, Clock::now() + kCancelPoll));
      if (!plant_exit && spec.cancelled && spec.cancelled()) {
        plant.stop(kAbortGrace);
        controller.stop(kAbortGrace);
        throw RealtimeRunCancelled("real-time run on domain " + std::to_string(spec.domain_id) +
                                   " cancelled");
      }
    }
    if (!plant_exit) {
      plant.stop(kAbortGrace);
      controller.stop(kAbortGrace);
      throw std::runtime_error(
          "quad_plant did not finish within timeout_s = " + std::to_string(spec.timeout_s) +
          " s (domain " + std::to_string(spec.domain_id) + "); its log:\n" +
          tail(dir + "plant.log"));
    }
    r.plant_exit = *plant_exit;
    r.controller_exit = controller.stop(kControllerGrace);
  }
  r.wall_time_s = std::chrono::duration<double>(Clock::now() - started).count();
  if (r.plant_exit != 0 && r.plant_exit != kPlantTerminalExit) {
    // A controller that failed first (e.g. bad profiles) leaves the plant without a control:
    // its log may say why (143: stopped by runRealtime's SIGTERM).
    const std::string controller_part = "\nquad_controller exited with status " +
                                        std::to_string(r.controller_exit) + "; its log:\n" +
                                        tail(dir + "controller.log");
    throw std::runtime_error("quad_plant exited with status " + std::to_string(r.plant_exit) +
                             " (domain " + std::to_string(spec.domain_id) + "); its log:\n" +
                             tail(dir + "plant.log") + controller_part);
  }
  if (r.controller_exit != 0) {
    throw std::runtime_error("quad_controller exited with status " +
                             std::to_string(r.controller_exit) + "; its log:\n" +
                             tail(dir + "controller.log"));
  }
  r.terminal = r.plant_exit == kPlantTerminalExit;
  r.plant_summary = parseSummary(readText(dir + "plant.out"));
  r.controller_summary = parseSummary(readText(dir + "controller.out"));
  const std::string ps = dir + "plant.out";
  r.rate_hz = cfg.loop.rate_hz;
  r.steps = static_cast<uint64_t>(cfg.plant.steps);
  r.cycles = summaryCount(r.plant_summary, "cycles", ps);
  r.failsafe_entries = summaryCount(r.plant_summary, "failsafe_entries", ps);
  r.failsafe_cycles = summaryCount(r.plant_summary, "failsafe_cycles", ps);
  r.controls_on_time = summaryCount(r.plant_summary, "controls_on_time", ps);
  r.controls_applied_late = summaryCount(r.plant_summary, "controls_applied_late", ps);
  r.controls_late = summaryCount(r.plant_summary, "controls_late", ps);
  r.controls_missing = summaryCount(r.plant_summary, "controls_missing", ps);
  r.max_control_age_periods = summaryCount(r.plant_summary, "max_control_age_periods", ps);
  r.overruns = summaryCount(r.plant_summary, "overruns", ps);
  r.loop_latency_p50_ms = summaryNumber(r.plant_summary, "loop_latency_p50_us", ps) * 1e-3;
  r.loop_latency_p99_ms = summaryNumber(r.plant_summary, "loop_latency_p99_us", ps) * 1e-3;
  r.loop_latency_max_ms = summaryNumber(r.plant_summary, "loop_latency_max_us", ps) * 1e-3;
  r.injected = r.plant_summary.count("injected_direction") > 0;
  if (r.injected) {
    r.injected_configured_p50_ms =
        summaryNumber(r.plant_summary, "injected_configured_delay_p50_ms", ps);
    r.injected_configured_p99_ms =
        summaryNumber(r.plant_summary, "injected_configured_delay_p99_ms", ps);
    r.injected_measured_p50_ms = summaryNumber(r.plant_summary, "injected_delay_p50_ms", ps);
    r.injected_measured_p99_ms = summaryNumber(r.plant_summary, "injected_delay_p99_ms", ps);
  }

  const model::Quadrotor plant_model(cfg.params, cfg.actuator);
  r.trajectory = parseTrajectoryCsv(readText(trajectory_path), plant_model, trajectory_path);
  r.trajectory.left_envelope = r.terminal;
  r.trajectory.wall_time_s = r.wall_time_s;
  const std::size_t rows = r.trajectory.x.size();
  if (rows == 0) throw std::runtime_error(trajectory_path + ": no rows");
  if (!r.terminal && rows != r.steps + 1) {
    throw std::runtime_error(trajectory_path + ": " + std::to_string(rows) + " rows, expected " +
                             std::to_string(r.steps + 1) + " (plant.duration_s * rate + 1)");
  }
  std::vector<double> lag;
  lag.reserve(rows);
  for (std::size_t k = 0; k < rows; ++k) {
    const long a = r.trajectory.answered[k];
    if (a >= 0) lag.push_back(static_cast<double>(static_cast<long>(k) - a));
  }
  if (!lag.empty()) {
    r.answer_lag_max_periods = *std::max_element(lag.begin(), lag.end());
    r.answer_lag_p50_periods = nearestRank(lag, 50.0);
  }
  r.final_attitude_norm = r.trajectory.x.back().segment<6>(6).norm();
  return r;
}

}  // namespace quad::lab
