// wakeup_latency: how late this machine wakes a thread that sleeps to an absolute deadline on
// CLOCK_MONOTONIC every period, which is what the plant's real-time loop does. The machine's own
// floor under the plant's overruns and the DDS deadline misses of deploy/bench_latency.sh: a
// wake-up later than the deadline (5 periods by default) is a deadline miss no middleware
// setting can remove.
//
// Each wake-up later than the deadline is also split by its cause, from the thread's run-queue
// wait in /proc/thread-self/schedstat (read before and after every sleep):
//   - queued: the thread waited on the run queue for at least half of its lateness, i.e. the
//     timer fired in time but this guest's scheduler ran something else first (CPU contention
//     inside the guest: other threads, ours or not);
//   - timer late: it waited less, i.e. the thread was not even runnable until late, so the
//     timer interrupt itself came late. On an idle CPU (halted, interrupts enabled) that means
//     the virtual CPU was not run by the host: no priority or affinity inside the guest helps.
//
// Prints key=value lines (wakeups, lateness_p50/p99/max_us, later_than_1_period,
// later_than_deadline and its queued / timer_late split, "n/a" without schedstat); --help for
// the flags.
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "services/runtime/clock.h"
#include "services/runtime/realtime.h"
#include "services/runtime/startup.h"
#include "services/runtime/summary.h"

namespace {

using quad::services::steadyNowNs;
using quad::services::UsageError;

constexpr const char* kUsage =
    R"(usage: wakeup_latency [--seconds S] [--period-us P] [--deadline-periods D] [--slack-ns N]

Sleeps to an absolute CLOCK_MONOTONIC deadline every period, as the plant's real-time loop
does, and prints how late it woke as key=value lines.

  --seconds S            run length [s], in (0, 3600] (default 10)
  --period-us P          period [us], in [50, 1000000] (default 1000)
  --deadline-periods D   a wake-up later than D periods is a deadline miss, in [1, 1000]
                         (default 5)
  --slack-ns N           timer slack [ns], in [1, 1000000] (default 1, the plant's)
  -h, --help             this text
)";

double option(const std::string& flag, const std::string& text, double fallback, double lo,
              double hi) {
  if (text.empty()) return fallback;
  std::ostringstream rule;
  rule << "a number in [" << lo << ", " << hi << "]";
  return quad::services::parseNumber(flag, text, lo, hi, rule.str());
}

int run(int argc, char** argv) {
  quad::services::Startup startup("wakeup_latency", kUsage, {false, false, nullptr});
  std::string seconds_text, period_text, deadline_text, slack_text;
  startup.args().option("--seconds", &seconds_text);
  startup.args().option("--period-us", &period_text);
  startup.args().option("--deadline-periods", &deadline_text);
  startup.args().option("--slack-ns", &slack_text);
  startup.parse(argc, argv);
  const double seconds = option("--seconds", seconds_text, 10, 1e-3, 3600);
  const double period_us = option("--period-us", period_text, 1000, 50, 1e6);
  const double deadline_periods = option("--deadline-periods", deadline_text, 5, 1, 1000);
  const double slack_ns = option("--slack-ns", slack_text, 1, 1, 1e6);
  if (const std::string error =
          quad::services::setCurrentThreadTimerSlack(static_cast<unsigned long>(slack_ns));
      !error.empty()) {
    throw std::runtime_error("cannot set the timer slack: " + error);
  }
  const int64_t period = static_cast<int64_t>(period_us * 1e3);
  const auto n = static_cast<std::size_t>(seconds * 1e6 / period_us);
  if (n == 0) throw UsageError("--seconds must cover at least one --period-us");
  using quad::services::currentThreadRunQueueWaitNs;
  const double deadline_ns = deadline_periods * static_cast<double>(period);
  bool have_schedstat = currentThreadRunQueueWaitNs() >= 0;
  long queued = 0, timer_late = 0;
  std::vector<int64_t> late;
  late.reserve(n);
  int64_t next = steadyNowNs();
  for (std::size_t i = 0; i < n; ++i) {
    next += period;
    const timespec ts{static_cast<time_t>(next / 1'000'000'000),
                      static_cast<long>(next % 1'000'000'000)};
    const int64_t waited_before = currentThreadRunQueueWaitNs();
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    const int64_t l = steadyNowNs() - next;
    const int64_t waited_after = currentThreadRunQueueWaitNs();
    late.push_back(l);
    if (static_cast<double>(l) > deadline_ns) {
      if (waited_before < 0 || waited_after < 0) {
        have_schedstat = false;
      } else if (2 * (waited_after - waited_before) >= l) {
        ++queued;
      } else {
        ++timer_late;
      }
    }
    if (l > period) next = steadyNowNs();  // behind: hold the rate, as the plant does
  }
  std::sort(late.begin(), late.end());
  const auto count_over = [&](double limit_ns) {
    return std::count_if(late.begin(), late.end(),
                         [&](int64_t l) { return static_cast<double>(l) > limit_ns; });
  };
  const auto us = [](int64_t ns) { return static_cast<double>(ns) * 1e-3; };
  quad::services::KeyValueSummary kv;
  kv.count("wakeups", late.size())
      .fixed("timer_slack_ns", slack_ns, 0)
      .fixed("lateness_p50_us", us(late[late.size() / 2]), 1)
      .fixed("lateness_p99_us", us(late[late.size() * 99 / 100]), 1)
      .fixed("lateness_max_us", us(late.back()), 1)
      .count("later_than_1_period", static_cast<uint64_t>(count_over(static_cast<double>(period))))
      .count("later_than_deadline", static_cast<uint64_t>(count_over(deadline_ns)));
  if (have_schedstat) {
    kv.count("later_than_deadline_queued", static_cast<uint64_t>(queued))
        .count("later_than_deadline_timer_late", static_cast<uint64_t>(timer_late));
  } else {
    kv.text("later_than_deadline_queued", "n/a").text("later_than_deadline_timer_late", "n/a");
  }
  kv.print(stdout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return quad::services::runMain(
      "wakeup_latency", [&] { return run(argc, argv); }, quad::services::Signals::kDefault);
}
