#pragma once

// The injection stage of one direction of the loop (docs/architecture.md, Latency injection): the
// receiving process pushes every sample it takes from DDS into it instead of handling it; the
// stage decides the sample's fate with impair::Impairment (lost, or held until its release time
// in a bounded impair::DelayLine) and hands it to `deliver` on its own release thread at that
// time. A process whose direction has no injection configured makes no stage and never calls
// into this code (the loop's own code path, unchanged).
//
// Threads: push() from any one thread (the DDS listener); `deliver` runs on the release thread
// only, outside the stage's lock; report() from any thread. After stop() push() drops samples
// (counted as stopped) and `deliver` is no longer called.

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <utility>

#include "common/impair/delay_line.h"
#include "common/impair/impairment.h"
#include "common/stats/histogram.h"
#include "services/runtime/clock.h"
#include "services/runtime/summary.h"

namespace quad::services {

/// What a stage did since it started.
struct InjectionReport {
  uint64_t samples = 0;    ///< pushed (before stop())
  uint64_t losses = 0;     ///< dropped by the loss model
  uint64_t overflows = 0;  ///< dropped because the delay line was full (max_queue)
  uint64_t delivered = 0;
  uint64_t reordered = 0;  ///< delivered after a sample that arrived after them
  uint64_t pending = 0;    ///< held when the stage stopped, never delivered
  /// Arrival to delivery [ns], measured on the steady clock (the drawn delay plus the release
  /// thread's wake-up lateness).
  stats::Summary delay;
  /// Delivery minus release time [ns]: how late the release thread woke.
  stats::Summary lateness;
};

/// Keys injected_direction, injected_configured (text), injected_configured_delay_{p50,p90,p99}_ms
/// (the configured distribution's quantiles), injected_samples, injected_losses,
/// injected_loss_rate, injected_overflows, injected_reordered, injected_pending,
/// injected_delay_{p50,p90,p99,max,mean}_ms and injected_release_lateness_p99_ms (measured).
void addInjectionSummary(const std::string& direction, const impair::ImpairmentConfig& c,
                         const InjectionReport& r, KeyValueSummary* out);

/// One line describing the configuration ("delay 2 ms + uniform [0, 1] ms; loss none; order
/// release_time; max_queue 4096").
std::string describeInjection(const impair::ImpairmentConfig& c);

/// Sets the calling thread's timer slack to 1 ns (warns on failure): the release thread's
/// wake-ups are the injected delay's resolution.
void prepareReleaseThread(const std::string& name);

template <typename T>
class InjectionStage {
 public:
  using Deliver = std::function<void(const T&)>;

  /// Starts the release thread. @throws std::invalid_argument for a config out of range.
  InjectionStage(const impair::ImpairmentConfig& c, uint64_t seed, uint64_t stream,
                 std::string name, Deliver deliver)
      : impairment_(c, seed, stream),
        line_(c.max_queue),
        name_(std::move(name)),
        deliver_(std::move(deliver)) {
    thread_ = std::thread([this] { run(); });
  }
  ~InjectionStage() { stop(); }
  InjectionStage(const InjectionStage&) = delete;
  InjectionStage& operator=(const InjectionStage&) = delete;

  /// A sample taken from DDS now: lost, dropped (full line) or held until its release time.
  void push(const T& item) {
    const int64_t now = steadyNowNs();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stop_) return;
      ++samples_;
      const impair::Decision d = impairment_.next(now);
      if (d.lost) {
        ++losses_;
        return;
      }
      if (!line_.push(d.release_ns, Held{item, now, d.release_ns})) {
        ++overflows_;
        return;
      }
    }
    cv_.notify_one();
  }

  /// Stops and joins the release thread; samples still held are counted as pending. Idempotent.
  void stop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_.notify_one();
    if (thread_.joinable()) thread_.join();
  }

  InjectionReport report() const {
    std::lock_guard<std::mutex> lock(mutex_);
    InjectionReport r;
    r.samples = samples_;
    r.losses = losses_;
    r.overflows = overflows_;
    r.delivered = delivered_;
    r.reordered = reordered_;
    r.pending = line_.size();
    r.delay = stats::summarize(delay_);
    r.lateness = stats::summarize(lateness_);
    return r;
  }

  const impair::ImpairmentConfig& config() const { return impairment_.config(); }

 private:
  struct Held {
    T item;
    int64_t arrival_ns = 0;
    int64_t release_ns = 0;
  };

  void run() {
    prepareReleaseThread(name_);
    std::unique_lock<std::mutex> lock(mutex_);
    while (!stop_) {
      if (line_.empty()) {
        cv_.wait(lock);
        continue;
      }
      const int64_t release = line_.nextRelease();
      if (steadyNowNs() < release) {
        cv_.wait_until(lock,
                       std::chrono::steady_clock::time_point(std::chrono::nanoseconds(release)));
        continue;
      }
      line_.pop(&out_);
      lock.unlock();
      const int64_t delivered_at = steadyNowNs();
      deliver_(out_.item);
      lock.lock();
      ++delivered_;
      if (out_.arrival_ns < newest_arrival_ns_) ++reordered_;
      newest_arrival_ns_ = std::max(newest_arrival_ns_, out_.arrival_ns);
      delay_.record(delivered_at - out_.arrival_ns);
      lateness_.record(delivered_at - out_.release_ns);
    }
  }

  impair::Impairment impairment_;  // under mutex_
  impair::DelayLine<Held> line_;   // under mutex_
  const std::string name_;
  const Deliver deliver_;
  Held out_;  // release thread
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  uint64_t samples_ = 0, losses_ = 0, overflows_ = 0, delivered_ = 0, reordered_ = 0;
  int64_t newest_arrival_ns_ = 0;
  stats::LatencyHistogram delay_;
  stats::LatencyHistogram lateness_;
  std::thread thread_;  // last: starts after every member above exists
};

}  // namespace quad::services
