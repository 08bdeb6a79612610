#include "services/plant/plant_runner.h"

#include <spdlog/spdlog.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "services/contract/codes.h"
#include "services/plant/periodic_schedule.h"
#include "services/plant/plant_setup.h"
#include "services/runtime/clock.h"
#include "services/runtime/rate_limit.h"
#include "services/runtime/realtime.h"
#include "services/runtime/shutdown.h"

namespace quad::plant {

namespace {

using services::secondsToNs;
using services::Shutdown;
using services::steadyNowNs;
using SteadyTime = std::chrono::steady_clock::time_point;

constexpr int64_t kStartResendNs = 10'000'000;   // republish x0 every 10 ms while waiting
constexpr int64_t kShutdownPollNs = 10'000'000;  // longest wait before looking at the signal flag
constexpr int64_t kMaxSleepChunkNs = 50'000'000;

SteadyTime toTimePoint(int64_t steady_ns) {
  return SteadyTime(std::chrono::nanoseconds(steady_ns));
}

/// Sleeps on CLOCK_MONOTONIC until `deadline_ns` (absolute, the clock of steadyNowNs), in chunks
/// so that a shutdown request is seen. Returns false if shutdown was requested.
bool sleepUntil(int64_t deadline_ns) {
  while (!Shutdown::requested()) {
    const int64_t now = steadyNowNs();
    if (now >= deadline_ns) return true;
    const int64_t wake = std::min(deadline_ns, now + kMaxSleepChunkNs);
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(wake / 1'000'000'000);
    ts.tv_nsec = static_cast<long>(wake % 1'000'000'000);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }
  return false;
}

/// Publishes the PlantReport every period from its own thread; a last one on stop().
class ReportThread {
 public:
  ReportThread(PlantCore& core, PlantNode& node, double period_s)
      : core_(core), node_(node), period_ns_(secondsToNs(period_s)) {
    thread_ = std::thread([this] { run(); });
  }
  ~ReportThread() { stop(); }
  ReportThread(const ReportThread&) = delete;
  ReportThread& operator=(const ReportThread&) = delete;

  void stop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
  }

 private:
  void run() {
    uint64_t index = 0;
    int64_t next = steadyNowNs() + period_ns_;
    while (true) {
      bool stopping = false;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        stopping = cv_.wait_until(lock, toTimePoint(next), [this] { return stop_; });
      }
      node_.publishReport(index++, core_.takeReport());
      if (stopping) break;
      next += period_ns_;
      const int64_t now = steadyNowNs();
      if (next <= now) next = now + period_ns_;  // fell behind: no burst of reports
    }
  }

  PlantCore& core_;
  PlantNode& node_;
  const int64_t period_ns_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

enum class WaitResult { kAnswered, kTimeout, kShutdown };

/// Waits for the answer to the open cycle, republishing its state every resend_ns (the state was
/// published once already).
WaitResult waitForAnswer(PlantCore& core, PlantNode& node, uint32_t extra_flags, int64_t timeout_ns,
                         int64_t resend_ns) {
  const int64_t start = steadyNowNs();
  const int64_t deadline = start + timeout_ns;
  int64_t next_resend = start + resend_ns;
  while (true) {
    if (core.hasAnswer()) return WaitResult::kAnswered;
    if (Shutdown::requested()) return WaitResult::kShutdown;
    int64_t now = steadyNowNs();
    if (now >= deadline) return WaitResult::kTimeout;
    if (now >= next_resend) {
      node.publishState(core.state(), extra_flags);
      core.noteResend();
      next_resend = std::max(next_resend + resend_ns, now + 1);
    }
    now = steadyNowNs();
    const int64_t wake = std::min({deadline, next_resend, now + kShutdownPollNs});
    if (core.waitForAnswer(toTimePoint(wake))) return WaitResult::kAnswered;
  }
}

class Loop {
 public:
  Loop(const config::SystemConfig& cfg, PlantCore& core, PlantNode& node)
      : cfg_(cfg),
        core_(core),
        node_(node),
        period_ns_(std::max<int64_t>(1, secondsToNs(cfg.loop.dt_s))),
        steps_(static_cast<uint64_t>(cfg.plant.steps)) {}

  RunResult run() {
    RunResult result;
    // The first control: state 0 is republished every 10 ms until it is answered.
    node_.publishState(core_.state());
    const WaitResult first =
        waitForAnswer(core_, node_, 0, secondsToNs(cfg_.plant.start_timeout_s), kStartResendNs);
    if (first == WaitResult::kTimeout) {
      std::ostringstream m;
      m << "no control answering state 0 arrived on DDS domain " << node_.domainId()
        << " within plant.start_timeout_s = " << cfg_.plant.start_timeout_s
        << " s (is quad_controller running for vehicle " << cfg_.vehicle_id << " on this domain?"
        << node_.aloneHint() << ")";
      result.outcome = RunOutcome::kStartTimeout;
      result.message = m.str();
      return result;
    }
    result.loop_ran = true;
    if (first == WaitResult::kShutdown) {
      result.outcome = RunOutcome::kInterrupted;
    } else {
      spdlog::info("first control received; {} loop starts", lockstep() ? "lockstep" : "real-time");
      result = lockstep() ? runLockstep() : runRealtime();
      result.loop_ran = true;
    }
    const bool took_final = core_.finish();
    const bool final_published =
        result.outcome == RunOutcome::kCompleted && !(lockstep() && !took_final);
    if (!final_published) node_.publishState(core_.state(), contract::kStateFinal);
    return result;
  }

 private:
  bool lockstep() const { return cfg_.plant.mode == config::PlantMode::kLockstep; }
  bool isFinal(uint64_t seq) const { return steps_ > 0 && seq >= steps_; }

  /// After a step: true (result set, error logged once) if the core refused the state.
  bool terminated(RunResult* result) {
    const std::optional<TerminalState>& t = core_.terminal();
    if (!t) return false;
    result->outcome = RunOutcome::kStateEnvelope;
    result->message = "terminal safe state: " + terminalReason(*t) + " with input u = [" +
                      std::to_string(t->u(0)) + ", " + std::to_string(t->u(1)) + ", " +
                      std::to_string(t->u(2)) + ", " + std::to_string(t->u(3)) +
                      "]; the state was not published, the loop stopped and state " +
                      std::to_string(core_.state().seq) + " (the last valid one) is final";
    return true;  // main prints the message
  }

  void logStep(const StepEvents& ev) {
    if (ev.failsafe_entered) {
      spdlog::warn(
          "failsafe entered at seq {} (no valid control for {} periods): hover thrust "
          "m*g = {} N, zero torques",
          ev.seq, ev.missing_run, core_.failsafeInput()(0));
    }
    if (ev.failsafe_left) {
      spdlog::info("failsafe left at seq {} ({} control again after {} failsafe periods)", ev.seq,
                   ev.applied_late ? "late but fresh" : "on-time", ev.failsafe_run);
    }
    if (!ev.on_time && !ev.applied_late && !ev.failsafe_entered) {
      uint64_t suppressed = 0;
      if (missing_warn_.allow(steadyNowNs(), &suppressed)) {
        spdlog::warn(
            "no control for state {} in time: {} ({} consecutive; {} more missing "
            "controls not logged)",
            ev.seq,
            core_.counters().failsafe_active
                ? std::string("failsafe input")
                : "holding the input answering state " + std::to_string(ev.held_answered_seq),
            ev.missing_run, suppressed);
      }
    }
  }

  RunResult runRealtime() {
    RunResult result;
    // The kernel may defer a sleeping thread's wake-up by its timer slack to batch timers, which
    // adds to the wake-up lateness of every cycle (docs/benchmarks.md), so ask for none.
    if (const std::string error = services::setCurrentThreadTimerSlack(1); !error.empty()) {
      spdlog::warn("cannot set the loop thread's timer slack to 1 ns: {}", error);
    }
    services::applyFifoPriority(cfg_.plant.loop_thread_priority, "plant.loop_thread_priority",
                                "loop thread");
    // Normal scheduling again on every way out of the loop: what this thread does next (the
    // final state, the trajectory file: about 0.3 s for 40 000 rows) must not hold the other
    // threads of its CPU, the controller's among them when both share one.
    struct NormalSchedulingOnExit {
      bool raised;
      ~NormalSchedulingOnExit() {
        if (raised) services::setCurrentThreadNormalScheduling();
      }
    } normal_on_exit{cfg_.plant.loop_thread_priority > 0};
    PeriodicSchedule schedule(cfg_.loop.dt_s * 1e9, steadyNowNs());
    int64_t wake_lateness = 0;
    while (true) {
      // Boundary of cycle n: step with its input, then publish state n+1.
      logStep(core_.step());
      if (terminated(&result)) return result;
      const bool final = isFinal(core_.state().seq);
      node_.publishState(core_.state(), final ? contract::kStateFinal : 0u);
      const int64_t published = steadyNowNs();
      core_.statePublished(published, services::currentThreadRunQueueWaitNs(), wake_lateness);
      if (final) break;
      const int64_t next = schedule.next();
      if (!sleepUntil(next)) {
        result.outcome = RunOutcome::kInterrupted;
        return result;
      }
      const int64_t now = steadyNowNs();
      wake_lateness = now - next;
      if (wake_lateness > period_ns_) {
        // Woke more than one period late: count it and restart the schedule from now rather
        // than stepping several times in a burst.
        core_.noteOverrun();
        uint64_t suppressed = 0;
        if (overrun_warn_.allow(now, &suppressed)) {
          spdlog::warn("overrun at seq {}: woke {:.3f} ms late ({} more overruns not logged)",
                       core_.state().seq, static_cast<double>(wake_lateness) * 1e-6, suppressed);
        }
        schedule.restartAt(now);
      }
    }
    result.outcome = RunOutcome::kCompleted;
    return result;
  }

  RunResult runLockstep() {
    RunResult result;
    const int64_t timeout_ns = secondsToNs(cfg_.plant.lockstep_timeout_s);
    const int64_t resend_ns = std::max<int64_t>(1, secondsToNs(cfg_.plant.lockstep_resend_s));
    PeriodicSchedule schedule(cfg_.loop.dt_s * 1e9, steadyNowNs());
    while (!isFinal(core_.state().seq)) {
      logStep(core_.step());
      if (terminated(&result)) return result;
      if (cfg_.plant.lockstep_paced) {
        if (!sleepUntil(schedule.current())) {
          result.outcome = RunOutcome::kInterrupted;
          return result;
        }
        const int64_t now = steadyNowNs();
        // Behind: hold the rate, never catch up.
        if (now - schedule.current() > period_ns_) schedule.restartAt(now);
        schedule.next();
      }
      const uint32_t flags = isFinal(core_.state().seq) ? contract::kStateFinal : 0u;
      node_.publishState(core_.state(), flags);
      const WaitResult w = waitForAnswer(core_, node_, flags, timeout_ns, resend_ns);
      if (w == WaitResult::kShutdown) {
        result.outcome = RunOutcome::kInterrupted;
        return result;
      }
      if (w == WaitResult::kTimeout) {
        std::ostringstream m;
        m << "lockstep: no control answering state " << core_.state().seq << " arrived on DDS "
          << "domain " << node_.domainId()
          << " within plant.lockstep_timeout_s = " << cfg_.plant.lockstep_timeout_s << " s";
        result.outcome = RunOutcome::kLockstepTimeout;
        result.message = m.str();
        return result;
      }
    }
    result.outcome = RunOutcome::kCompleted;
    return result;
  }

  const config::SystemConfig& cfg_;
  PlantCore& core_;
  PlantNode& node_;
  const int64_t period_ns_;
  const uint64_t steps_;
  services::RateLimiter missing_warn_;
  services::RateLimiter overrun_warn_;
};

}  // namespace

RunResult runPlant(const config::SystemConfig& cfg, PlantCore& core, PlantNode& node) {
  ReportThread reports(core, node, cfg.plant.report_period_s);
  Loop loop(cfg, core, node);
  RunResult result = loop.run();
  reports.stop();
  node.flushReports(0.5);
  return result;
}

}  // namespace quad::plant
