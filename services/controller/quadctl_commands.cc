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
      .text("instance_name", s.instance_name().size() == 0 ? "unknown" : s.instance_name().c_str())
      .count("ownership_strength", s.ownership_strength())
      .count("ownership_conflicts", s.ownership_conflicts())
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

/// The newest plant report of `vehicle` received, if any (takes every sample there is).
void takeReports(fdds::DataReader* reader, uint32_t vehicle,
                 std::optional<quad::msg::PlantReport>* latest) {
  if (reader == nullptr) return;
  quad::msg::PlantReport sample;
  fdds::SampleInfo info;
  while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
    if (info.valid_data && sample.vehicle_id() == vehicle) *latest = sample;
  }
}

/// Control writers of o.vehicle this quadctl has discovered (0 without a registry).
std::size_t controlWritersOf(const QuadctlOptions& o) {
  if (!o.control_writers) return 0;
  std::size_t n = 0;
  for (const auto& w : o.control_writers->writers()) {
    if (w.has_vehicle && w.vehicle_id == o.vehicle) ++n;
  }
  return n;
}

int matchedWriters(fdds::DataReader* reader) {
  if (reader == nullptr) return 0;
  fdds::SubscriptionMatchedStatus status;
  reader->get_subscription_matched_status(status);
  return status.current_count;
}

/// The outcome of request `id` in the status's recent list, or REQUEST_NONE if it is not there.
uint32_t recentResult(const quad::msg::ControllerStatus& s, uint64_t id) {
  for (std::size_t i = 0; i < s.recent_request_ids().size(); ++i) {
    if (s.recent_request_ids()[i] == id) return s.recent_request_results()[i];
  }
  return quad::msg::REQUEST_NONE;
}

}  // namespace

void ControllerRoster::add(const quad::msg::ControllerStatus& s) {
  for (auto& c : controllers_) {
    if (c.instance_name().to_string() == s.instance_name().to_string()) {
      c = s;
      return;
    }
  }
  if (controllers_.size() < kMaxControllers) controllers_.push_back(s);
}

const quad::msg::ControllerStatus* ControllerRoster::find(const std::string& name) const {
  for (const auto& c : controllers_) {
    if (c.instance_name().to_string() == name) return &c;
  }
  return nullptr;
}

const quad::msg::ControllerStatus* ControllerRoster::principal(
    const std::string& in_command) const {
  if (const auto* c = find(in_command)) return c;
  const quad::msg::ControllerStatus* best = nullptr;
  for (const auto& c : controllers_) {
    if (best == nullptr || c.ownership_strength() > best->ownership_strength()) best = &c;
  }
  return best;
}

std::string ControllerRoster::role(const quad::msg::ControllerStatus& s,
                                   const std::string& in_command) {
  if (in_command.empty()) return "unknown";
  return s.instance_name().to_string() == in_command ? "in_command" : "standby";
}

int runStatus(const QuadctlOptions& o, fdds::DataReader* status_reader,
              fdds::DataReader* report_reader) {
  const Clock::time_point deadline = deadlineAfter(o.timeout_s);
  // Every controller of the vehicle (one status writer each, transient-local: their current
  // status arrives at once) and, if a plant flies, one report naming the controller in command
  // (every plant.report_period_ms). Settled when every matched status writer has been heard and
  // a report is in (if a plant is matched), or kSettle after the first status.
  constexpr auto kSettle = std::chrono::milliseconds(1000);
  constexpr auto kMinSettle = std::chrono::milliseconds(150);
  ControllerRoster roster;
  std::optional<quad::msg::PlantReport> report;
  std::optional<Clock::time_point> first;
  while (!quad::services::Shutdown::requested()) {
    quad::msg::ControllerStatus sample;
    fdds::SampleInfo info;
    while (status_reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data && sample.vehicle_id() == o.vehicle) roster.add(sample);
    }
    takeReports(report_reader, o.vehicle, &report);
    if (!roster.empty() && !first) first = Clock::now();
    if (first) {
      // Discovery may still be matching: every controller's control writer seen in discovery
      // (o.control_writers) must have been heard too.
      const std::size_t expected =
          std::max(static_cast<std::size_t>(std::max(matchedWriters(status_reader), 0)),
                   controlWritersOf(o));
      const bool all_heard = roster.size() >= expected &&
                             (report.has_value() || matchedWriters(report_reader) == 0) &&
                             Clock::now() >= *first + kMinSettle;
      if (all_heard || Clock::now() >= *first + kSettle || Clock::now() >= deadline) break;
    }
    if (Clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (!roster.empty()) {
    const std::string in_command = report ? report->in_command().to_string() : std::string();
    printStatus(*roster.principal(in_command));
    quad::services::KeyValueSummary kv;
    kv.count("controllers", roster.size())
        .text("controller_in_command", in_command.empty() ? "unknown" : in_command);
    if (report) {
      kv.count("in_command_strength", report->in_command_strength())
          .count("in_command_since_seq", report->in_command_since_seq())
          .text("in_command_since_ns", std::to_string(report->in_command_since_ns()))
          .count("takeovers", report->takeovers())
          .count("plant_ownership_conflicts", report->ownership_conflicts());
    }
    std::size_t i = 0;
    for (const auto& c : roster.controllers()) {
      kv.text("controller_" + std::to_string(i++),
              "name:" + (c.instance_name().size() == 0 ? std::string("unknown") : c.instance_name().to_string()) +
                  ",strength:" + std::to_string(c.ownership_strength()) +
                  ",law:" + c.active_controller().to_string() +
                  ",role:" + ControllerRoster::role(c, in_command));
    }
    kv.print(stdout);
    return 0;
  }
  std::fprintf(stderr,
               "quadctl: no controller status for vehicle %u on DDS domain %d within %g s (is "
               "quad_controller running on this domain?)\n",
               o.vehicle, o.dds.domain_id, o.timeout_s);
  return 1;
}

int runSwap(const QuadctlOptions& o, fdds::DataReader* status_reader,
            fdds::DataReader* report_reader, fdds::DataWriter* swap_writer) {
  const Clock::time_point started = Clock::now();
  const Clock::time_point deadline = deadlineAfter(o.timeout_s);
  // A reliable sample written before the controller's reader is matched would go nowhere.
  if (!quad::services::waitForReaders(swap_writer, 1, secondsLeft(deadline))) {
    std::fprintf(stderr,
                 "quadctl: no controller subscribed to swap requests on DDS domain %d within %g "
                 "s (is quad_controller running on this domain?)\n",
                 o.dds.domain_id, o.timeout_s);
    return 1;
  }
  // Every controller of the vehicle must get the request (a standby follows swaps), and the
  // request is volatile: a controller matched after the last resend never sees it. So give
  // discovery 1 s (at most half the timeout) from quadctl's start, then wait, up to 1 s more, until the writer
  // has matched a reader per controller known (status writers matched, control writers
  // discovered).
  {
    // 1 s, at most half the timeout.
    const auto settle = std::min<Clock::duration>(
        std::chrono::seconds(1), std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>(o.timeout_s / 2)));
    const auto settled = started + settle;
    const auto until = std::min(deadline, std::max(settled, Clock::now()) + std::chrono::seconds(1));
    while (Clock::now() < until) {
      if (Clock::now() < settled) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        continue;
      }
      fdds::PublicationMatchedStatus matched;
      swap_writer->get_publication_matched_status(matched);
      const std::size_t known =
          std::max(static_cast<std::size_t>(std::max(matchedWriters(status_reader), 1)),
                   controlWritersOf(o));
      if (static_cast<std::size_t>(matched.current_count) >= known) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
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
  //
  // Every controller of the vehicle gets the request (a standby follows the swap). The result
  // reported is the one of the controller in command, named by the plant's reports; the other
  // controllers' answers heard by then are listed first (other_answer_<name>=...). Without a
  // plant report (no report writer matched) once every controller known (matched status
  // writers, control writers discovered) has answered, or when the controller in command has
  // not answered kOthersWait after the first final answer, the first final answer decides; a
  // controller in command whose status quadctl hears is waited for until the timeout.
  constexpr auto kResend = std::chrono::milliseconds(250);
  constexpr auto kOthersWait = std::chrono::milliseconds(1000);
  auto next_send = Clock::now();
  bool seen_pending = false;
  bool sent = false;
  std::optional<quad::msg::PlantReport> report;
  struct Answer {
    std::string name;
    uint32_t result;
    quad::msg::ControllerStatus status;
  };
  std::vector<Answer> answers;  // final answers, one per controller (<= kMaxControllers)
  std::vector<std::string> heard;  // controllers whose status arrived (<= kMaxControllers)
  std::optional<Clock::time_point> first_answer;
  const auto resultOf = [&](const quad::msg::ControllerStatus& st) {
    if (st.last_request_id() == request.request_id()) return st.last_request_result();
    return recentResult(st, request.request_id());
  };
  while (!quad::services::Shutdown::requested()) {
    if (Clock::now() >= next_send) {
      if (swap_writer->write(&request)) sent = true;
      next_send = Clock::now() + kResend;
    }
    takeReports(report_reader, o.vehicle, &report);
    quad::msg::ControllerStatus st;
    fdds::SampleInfo st_info;
    while (status_reader->take_next_sample(&st, &st_info) == ReturnCode_t::RETCODE_OK) {
      if (!st_info.valid_data || st.vehicle_id() != o.vehicle) continue;
      const uint32_t result = resultOf(st);
      if (result == quad::msg::REQUEST_PENDING) seen_pending = true;
      if (std::find(heard.begin(), heard.end(), st.instance_name().to_string()) == heard.end() &&
          heard.size() < ControllerRoster::kMaxControllers) {
        heard.push_back(st.instance_name().to_string());
      }
      if (result != quad::msg::REQUEST_APPLIED && result != quad::msg::REQUEST_REJECTED &&
          result != quad::msg::REQUEST_SUPERSEDED) {
        continue;
      }
      const std::string name = st.instance_name().to_string();
      const bool known = std::any_of(answers.begin(), answers.end(),
                                     [&](const Answer& a) { return a.name == name; });
      if (!known && answers.size() < ControllerRoster::kMaxControllers) {
        answers.push_back({name, result, st});
      }
      if (!first_answer) first_answer = Clock::now();
    }
    // Which answer decides.
    const Answer* decisive = nullptr;
    const std::string in_command = report ? report->in_command().to_string() : std::string();
    for (const Answer& a : answers) {
      if (!in_command.empty() && a.name == in_command) decisive = &a;
    }
    const std::size_t known =
        std::max(static_cast<std::size_t>(std::max(matchedWriters(status_reader), 1)),
                 controlWritersOf(o));
    // No plant: no report writer matched 300 ms after the first answer (discovery of a plant's
    // report writer can lag that of the controllers' status writers).
    const bool no_plant = !report && matchedWriters(report_reader) == 0 &&
                          answers.size() >= known &&
                          Clock::now() >= *first_answer + std::chrono::milliseconds(300);
    // A controller in command whose status quadctl hears is waited for until the timeout.
    const bool in_command_heard =
        !in_command.empty() && std::find(heard.begin(), heard.end(), in_command) != heard.end();
    if (decisive == nullptr && !answers.empty() && !in_command_heard &&
        (no_plant || Clock::now() >= *first_answer + kOthersWait)) {
      decisive = &answers.front();
    }
    // Then wait, resending, for every other controller known to answer too (until the timeout:
    // a standby that missed the request would fly the old law after a takeover).
    if (decisive != nullptr && answers.size() < std::max(known, heard.size()) &&
        Clock::now() < deadline) {
      decisive = nullptr;
    }
    if (decisive == nullptr) {
      if (Clock::now() >= deadline) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    for (const Answer& a : answers) {
      if (&a == decisive) continue;
      std::printf("other_answer_%s=%s\n", a.name.empty() ? "unknown" : a.name.c_str(),
                  quad::contract::requestResultName(a.result));
    }
    for (const std::string& name : heard) {
      const bool answered = std::any_of(answers.begin(), answers.end(),
                                        [&](const Answer& a) { return a.name == name; });
      if (!answered) {
        std::printf("other_answer_%s=none\n", name.empty() ? "unknown" : name.c_str());
      }
    }
    std::printf("answer_of=%s\n", decisive->name.empty() ? "unknown" : decisive->name.c_str());
    {
      const quad::msg::ControllerStatus& s = decisive->status;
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
          default: break;
        }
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
        default: break;
      }
    }
    break;  // not reached: a decisive answer is final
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
