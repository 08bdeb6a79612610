#include "services/controller/quadctl_commands.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <thread>

#include "services/contract/codes.h"
#include "services/runtime/clock.h"
#include "services/runtime/shutdown.h"
#include "services/runtime/summary.h"

namespace quad::controller {
namespace {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;
using Clock = std::chrono::steady_clock;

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
  std::string recent;
  for (std::size_t i = 0; i < s.recent_request_ids().size(); ++i) {
    if (s.recent_request_ids()[i] == 0) continue;
    if (!recent.empty()) recent += ",";
    recent += std::to_string(s.recent_request_ids()[i]) + ":" +
              quad::contract::requestResultName(s.recent_request_results()[i]);
  }
  quad::services::KeyValueSummary kv;
  kv.count("vehicle_id", s.vehicle_id())
      .text("active_controller", s.active_controller().c_str())
      .count("law_generation", s.law_generation())
      .count("active_since_seq", s.active_since_seq())
      .text("active_since_valid", s.active_since_valid() ? "true" : "false")
      .text("q_diag", joinDoubles(s.q_diag().data(), 6))
      .text("r_diag", joinDoubles(s.r_diag().data(), 3))
      .count("last_request_id", s.last_request_id())
      .text("last_request_result", quad::contract::requestResultName(s.last_request_result()))
      .text("last_request_message", s.last_request_message().c_str())
      .text("recent_requests", recent)
      .count("states_received", s.states_received())
      .count("controls_published", s.controls_published())
      .count("states_rejected", s.states_rejected())
      .count("solve_failures", s.solve_failures())
      .count("seq_gaps", s.seq_gaps())
      .count("seq_jumps", s.seq_jumps())
      .count("seq_regressions", s.seq_regressions())
      .count("states_flood_dropped", s.states_flood_dropped())
      .count("swaps_applied", s.swaps_applied())
      .count("swaps_rejected", s.swaps_rejected())
      .count("swaps_rate_limited", s.swaps_rate_limited())
      .count("swaps_superseded", s.swaps_superseded())
      .count("deadline_misses", s.deadline_misses())
      .count("dds_deadline_misses", s.dds_deadline_misses())
      .text("stamp_ns", std::to_string(s.stamp_ns()));
  kv.print(stdout);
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

}  // namespace

int runStatus(const QuadctlOptions& o, fdds::DataReader* status_reader) {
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

int runSwap(const QuadctlOptions& o, fdds::DataReader* status_reader,
            fdds::DataWriter* swap_writer) {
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

  // Resend (same id) until the outcome is final: the first write can still be lost if the
  // controller has not matched this writer yet, and with many requests at once the status that
  // carried the outcome can be replaced before it is read. The controller handles an id once
  // and answers a resend again with the outcome it already has (docs/architecture.md, Hot
  // swap). A write that times out (the controller's request queue is full: the reliable writer
  // holds it back) is tried again at the next resend.
  constexpr auto kResend = std::chrono::milliseconds(250);
  auto next_send = Clock::now();
  bool seen_pending = false;
  bool sent = false;
  while (!quad::services::Shutdown::requested()) {
    if (Clock::now() >= next_send) {
      if (swap_writer->write(&request)) sent = true;
      next_send = Clock::now() + kResend;
    }
    quad::msg::ControllerStatus s;
    fdds::SampleInfo info;
    while (status_reader->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data || s.vehicle_id() != o.vehicle) continue;
      const auto id = static_cast<unsigned long long>(request.request_id());
      if (s.last_request_id() == request.request_id()) {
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
          seen_pending = true;
          break;
        default: break;
      }
    }
    if (Clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (!sent && !quad::services::Shutdown::requested()) {
    std::fprintf(stderr, "quadctl: cannot write the swap request\n");
    return 1;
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

}  // namespace quad::controller
