// quadctl: command-line client of the controller service. `status` prints the current
// ControllerStatus; `swap` asks for another control law (and optionally new weights) and waits
// until the controller has applied or rejected it.

#include <spdlog/spdlog.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "services/runtime/cli.h"
#include "services/runtime/clock.h"
#include "services/dds/dds_node.h"
#include "services/dds/request_result.h"
#include "services/runtime/shutdown.h"
#include "common/config/system_config.h"
#include "idl/controller_swap.h"
#include "idl/controller_swapPubSubTypes.h"

namespace {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;
using quad::services::ArgParser;
using Clock = std::chrono::steady_clock;

std::string usage() {
  return std::string(R"(usage: quadctl [common flags] [--vehicle ID] [--timeout S] status
       quadctl [common flags] [--vehicle ID] [--timeout S] swap NAME [--q LIST] [--r LIST]

Client of quad_controller over DDS.
  status            print the controller's current status (quad/controller_status) as
                    key=value lines
  swap NAME         ask the controller to run law NAME (classic or modified; the controller
                    checks it) from the next state on, and wait for its answer:
                    applied -> "applied: NAME from seq N" and the status, exit 0;
                    rejected -> "rejected: <why>" on stderr, exit 3;
                    superseded (another request arrived before this one took effect, and
                    its law is the one that applies) -> "superseded: ..." on stderr, exit 4
  --q LIST          new diagonal of Q over [phi phidot theta thetadot psi psidot]: 6
                    comma-separated values, or 1 for all six (angles > 0, rates >= 0)
  --r LIST          new diagonal of R over [u2 u3 u4]: 3 values, or 1 for all three (> 0)
                    With only one of --q/--r the other keeps the running value; with neither
                    the law keeps the running weights.
  --vehicle ID      vehicle to address (default: the config's vehicle_id, else 1)
  --timeout S       give up after S seconds, in (0, 3600] (default 5)
  --config FILE     system configuration (only vehicle_id is used)
)") + quad::services::kCommonFlagsHelp +
         R"(
Exit status: 0 done, 1 no answer within the timeout (or a runtime failure), 2 bad arguments,
3 swap rejected by the controller, 4 swap superseded by a newer request.
)";
}

std::string joinDoubles(const double* v, std::size_t n) {
  std::string out;
  char buf[32];
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "%s%.17g", i ? "," : "", v[i]);
    out += buf;
  }
  return out;
}

void printStatus(const quad::msg::ControllerStatus& s) {
  auto u = [](uint64_t v) { return static_cast<unsigned long long>(v); };
  std::printf("vehicle_id=%u\n", s.vehicle_id());
  std::printf("active_controller=%s\n", s.active_controller().c_str());
  std::printf("law_generation=%u\n", s.law_generation());
  std::printf("active_since_seq=%llu\n", u(s.active_since_seq()));
  std::printf("active_since_valid=%s\n", s.active_since_valid() ? "true" : "false");
  std::printf("q_diag=%s\n", joinDoubles(s.q_diag().data(), 6).c_str());
  std::printf("r_diag=%s\n", joinDoubles(s.r_diag().data(), 3).c_str());
  std::printf("last_request_id=%llu\n", u(s.last_request_id()));
  std::printf("last_request_result=%s\n",
              quad::services::requestResultName(s.last_request_result()));
  std::printf("last_request_message=%s\n", s.last_request_message().c_str());
  std::string recent;
  for (std::size_t i = 0; i < s.recent_request_ids().size(); ++i) {
    if (s.recent_request_ids()[i] == 0) continue;
    if (!recent.empty()) recent += ",";
    recent += std::to_string(s.recent_request_ids()[i]) + ":" +
              quad::services::requestResultName(s.recent_request_results()[i]);
  }
  std::printf("recent_requests=%s\n", recent.c_str());
  std::printf("states_received=%llu\n", u(s.states_received()));
  std::printf("controls_published=%llu\n", u(s.controls_published()));
  std::printf("states_rejected=%llu\n", u(s.states_rejected()));
  std::printf("solve_failures=%llu\n", u(s.solve_failures()));
  std::printf("seq_gaps=%llu\n", u(s.seq_gaps()));
  std::printf("swaps_applied=%llu\n", u(s.swaps_applied()));
  std::printf("swaps_rejected=%llu\n", u(s.swaps_rejected()));
  std::printf("deadline_misses=%llu\n", u(s.deadline_misses()));
  std::printf("dds_deadline_misses=%llu\n", u(s.dds_deadline_misses()));
  std::printf("stamp_ns=%lld\n", static_cast<long long>(s.stamp_ns()));
  std::fflush(stdout);
}

/// "v" or "v1,...,vN" -> N values; nullopt if a token is not a number or the count is wrong.
template <std::size_t N>
std::optional<std::array<double, N>> parseList(const std::string& text) {
  std::vector<double> values;
  std::stringstream ss(text);
  std::string token;
  while (std::getline(ss, token, ',')) {
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (token.empty() || end != token.c_str() + token.size()) return std::nullopt;
    values.push_back(v);
  }
  if (!text.empty() && text.back() == ',') return std::nullopt;
  std::array<double, N> out{};
  if (values.size() == 1) {
    out.fill(values[0]);
  } else if (values.size() == N) {
    std::copy(values.begin(), values.end(), out.begin());
  } else {
    return std::nullopt;
  }
  return out;
}

uint64_t newRequestId() {
  std::random_device rd;
  const uint64_t r = (static_cast<uint64_t>(rd()) << 32) ^ static_cast<uint64_t>(rd());
  const uint64_t id = r ^ static_cast<uint64_t>(quad::services::systemNowNs());
  return id == 0 ? 1 : id;
}

Clock::time_point deadlineAfter(double seconds) {
  return Clock::now() +
         std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

double secondsLeft(Clock::time_point deadline) {
  return std::max(0.0, std::chrono::duration<double>(deadline - Clock::now()).count());
}

// The status of `vehicle` most recently received, if any arrived (takes every sample there is).
std::optional<quad::msg::ControllerStatus> takeStatus(fdds::DataReader* reader, uint32_t vehicle) {
  std::optional<quad::msg::ControllerStatus> latest;
  quad::msg::ControllerStatus sample;
  fdds::SampleInfo info;
  while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
    if (info.valid_data && sample.vehicle_id() == vehicle) latest = sample;
  }
  return latest;
}

/// The outcome of request `id` in the status's recent list, or REQUEST_NONE if it is not there.
uint32_t recentResult(const quad::msg::ControllerStatus& s, uint64_t id) {
  for (std::size_t i = 0; i < s.recent_request_ids().size(); ++i) {
    if (s.recent_request_ids()[i] == id) return s.recent_request_results()[i];
  }
  return quad::msg::REQUEST_NONE;
}

struct Options {
  std::string command;
  std::string name;  // swap
  std::optional<std::array<double, 6>> q;
  std::optional<std::array<double, 3>> r;
  uint32_t vehicle = 1;
  double timeout_s = 5.0;
  quad::services::DdsOptions dds;
};

int runStatus(const Options& o, fdds::DataReader* status_reader) {
  const Clock::time_point deadline = deadlineAfter(o.timeout_s);
  while (!quad::services::Shutdown::requested()) {
    if (const auto s = takeStatus(status_reader, o.vehicle)) {
      printStatus(*s);
      return 0;
    }
    if (Clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::fprintf(stderr,
               "quadctl: no controller status for vehicle %u on DDS domain %d within %g s (is "
               "quad_controller running on this domain?)\n",
               o.vehicle, o.dds.domain_id, o.timeout_s);
  return 1;
}

int runSwap(const Options& o, fdds::DataReader* status_reader, fdds::DataWriter* swap_writer) {
  const Clock::time_point deadline = deadlineAfter(o.timeout_s);
  // A reliable sample written before the controller's reader is matched would go nowhere.
  if (!quad::services::waitForReaders(swap_writer, 1, secondsLeft(deadline))) {
    std::fprintf(stderr,
                 "quadctl: no controller subscribed to swap requests on DDS domain %d within %g "
                 "s (is quad_controller running on this domain?)\n",
                 o.dds.domain_id, o.timeout_s);
    return 1;
  }
  quad::msg::SwapRequest request;
  request.vehicle_id(o.vehicle);
  request.request_id(newRequestId());
  request.controller(o.name);
  request.has_weights(o.q.has_value() || o.r.has_value());
  if (o.q.has_value() != o.r.has_value()) {
    // The other diagonal keeps its running value: read it from the current status.
    std::optional<quad::msg::ControllerStatus> current;
    while (!(current = takeStatus(status_reader, o.vehicle)) && Clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (!current) {
      std::fprintf(stderr,
                   "quadctl: no status from the controller of vehicle %u within %g s, needed for "
                   "the running %s\n",
                   o.vehicle, o.timeout_s, o.q ? "R (--r)" : "Q (--q)");
      return 1;
    }
    request.q_diag(o.q ? *o.q : current->q_diag());
    request.r_diag(o.r ? *o.r : current->r_diag());
  } else if (o.q) {
    request.q_diag(*o.q);
    request.r_diag(*o.r);
  }

  // Resend (same id; the controller handles it once) until the controller answers: the first
  // write can still be lost if the controller has not matched this writer yet.
  constexpr auto kResend = std::chrono::milliseconds(250);
  auto next_send = Clock::now();
  bool answered = false;
  bool seen_pending = false;
  while (!quad::services::Shutdown::requested()) {
    if (!answered && Clock::now() >= next_send) {
      if (!swap_writer->write(&request)) {
        std::fprintf(stderr, "quadctl: cannot write the swap request\n");
        return 1;
      }
      next_send = Clock::now() + kResend;
    }
    quad::msg::ControllerStatus s;
    fdds::SampleInfo info;
    while (status_reader->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data || s.vehicle_id() != o.vehicle) continue;
      const auto id = static_cast<unsigned long long>(request.request_id());
      if (s.last_request_id() == request.request_id()) {
        answered = true;
        switch (s.last_request_result()) {
          case quad::msg::REQUEST_APPLIED:
            std::printf("applied: %s from seq %llu\n", s.active_controller().c_str(),
                        static_cast<unsigned long long>(s.active_since_seq()));
            printStatus(s);
            return 0;
          case quad::msg::REQUEST_REJECTED:
            std::fprintf(stderr, "rejected: %s\n", s.last_request_message().c_str());
            return 3;
          case quad::msg::REQUEST_PENDING: seen_pending = true; break;
          default: break;
        }
        continue;
      }
      // A status about a later request: this one's outcome is in the recent list.
      switch (recentResult(s, request.request_id())) {
        case quad::msg::REQUEST_APPLIED:
          std::printf(
              "applied: request %llu took effect; a later request has been handled "
              "since (current status below)\n",
              id);
          printStatus(s);
          return 0;
        case quad::msg::REQUEST_REJECTED:
          std::fprintf(stderr,
                       "rejected: request %llu (the reason is in the controller's log: a later "
                       "request's status replaced this one's)\n",
                       id);
          return 3;
        case quad::msg::REQUEST_SUPERSEDED:
          std::fprintf(stderr,
                       "superseded: request %llu was replaced by a newer request before it took "
                       "effect; the running law is the newer request's (%s from seq %llu)\n",
                       id, s.active_controller().c_str(),
                       static_cast<unsigned long long>(s.active_since_seq()));
          return 4;
        case quad::msg::REQUEST_PENDING:
          answered = true;
          seen_pending = true;
          break;
        default: break;
      }
    }
    if (Clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (seen_pending) {
    std::fprintf(stderr,
                 "quadctl: request %llu accepted but still pending after %g s: the controller "
                 "switches at the next state it receives (is the plant running?), unless a newer "
                 "request superseded it\n",
                 static_cast<unsigned long long>(request.request_id()), o.timeout_s);
  } else {
    std::fprintf(stderr,
                 "quadctl: no answer to swap request %llu from the controller of vehicle %u "
                 "within %g s\n",
                 static_cast<unsigned long long>(request.request_id()), o.vehicle, o.timeout_s);
  }
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  quad::services::Shutdown::install();

  std::string config_path, vehicle, timeout, q, r, domain, profiles, log_level;
  std::vector<std::string> words;
  ArgParser args("quadctl", usage());
  args.option("--config", &config_path);
  args.option("--vehicle", &vehicle);
  args.option("--timeout", &timeout);
  args.option("--q", &q);
  args.option("--r", &r);
  args.option("--domain", &domain);
  args.option("--profiles", &profiles);
  args.option("--log-level", &log_level);
  args.positional(&words);
  args.parse(argc, argv);

  Options o;
  if (words.empty()) args.fail("missing command: status or swap NAME");
  o.command = words[0];
  if (o.command == "status") {
    if (words.size() > 1) args.fail("status takes no argument (got '" + words[1] + "')");
    if (!q.empty() || !r.empty()) args.fail("--q and --r are only valid with swap");
  } else if (o.command == "swap") {
    if (words.size() < 2) args.fail("swap needs a controller NAME (classic or modified)");
    if (words.size() > 2) args.fail("swap takes one NAME (got also '" + words[2] + "')");
    o.name = words[1];
    if (o.name.size() > 32) args.fail("swap NAME '" + o.name + "' is longer than 32 characters");
    if (!q.empty() && !(o.q = parseList<6>(q))) {
      args.fail("--q '" + q + "': expected 6 comma-separated numbers, or 1 for all six");
    }
    if (!r.empty() && !(o.r = parseList<3>(r))) {
      args.fail("--r '" + r + "': expected 3 comma-separated numbers, or 1 for all three");
    }
  } else {
    args.fail("unknown command '" + o.command + "': allowed status, swap");
  }
  if (!timeout.empty()) {
    char* end = nullptr;
    o.timeout_s = std::strtod(timeout.c_str(), &end);
    if (end != timeout.c_str() + timeout.size() || !std::isfinite(o.timeout_s) ||
        o.timeout_s <= 0 || o.timeout_s > 3600) {
      args.fail("--timeout '" + timeout + "': must be a number of seconds in (0, 3600]");
    }
  }
  try {
    quad::services::setupLogging("quadctl", log_level.empty() ? "warn" : log_level);
  } catch (const std::invalid_argument& e) {
    args.fail(e.what());
  }
  if (!config_path.empty()) {
    try {
      o.vehicle = quad::config::loadSystemConfig(config_path).vehicle_id;
    } catch (const quad::config::ConfigError& e) {
      std::fprintf(stderr, "quadctl: invalid config:\n%s\n", e.what());
      return 2;
    }
  }
  if (!vehicle.empty()) {
    char* end = nullptr;
    const long long v = std::strtoll(vehicle.c_str(), &end, 10);
    if (end != vehicle.c_str() + vehicle.size() || v < 0 || v >= (1LL << 31)) {
      args.fail("--vehicle '" + vehicle + "': must be an integer in [0, 2^31)");
    }
    o.vehicle = static_cast<uint32_t>(v);
  }
  try {
    o.dds = quad::services::resolveDdsOptions(domain, profiles);
  } catch (const std::invalid_argument& e) {
    args.fail(e.what());
  }
  quad::services::routeFastDdsLogsToStderr();

  try {
    quad::services::DdsNode node(o.dds, "quadctl");
    auto* status_topic = node.topic(quad::services::kStatusTopic,
                                    fdds::TypeSupport(new quad::msg::ControllerStatusPubSubType()));
    fdds::DataReader* status_reader = node.createReader(status_topic, "status_reader");
    if (o.command == "status") return runStatus(o, status_reader);
    auto* swap_topic = node.topic(quad::services::kSwapTopic,
                                  fdds::TypeSupport(new quad::msg::SwapRequestPubSubType()));
    fdds::DataWriter* swap_writer = node.createWriter(swap_topic, "swap_writer");
    return runSwap(o, status_reader, swap_writer);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "quadctl: %s\n", e.what());
    return 1;
  }
}
