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
// usage: wakeup_latency [--seconds S] [--period-us P] [--deadline-periods D] [--slack-ns N]
//   defaults: 10 s, 1000 us, 5 periods, timer slack 1 ns (the plant's; the kernel default is
//   50000 ns). Prints key=value lines: wakeups, timer_slack_ns, lateness_p50_us,
//   lateness_p99_us, lateness_max_us, later_than_1_period, later_than_deadline,
//   later_than_deadline_queued, later_than_deadline_timer_late (the last two "n/a" when the
//   kernel has no schedstat).
#include <sys/prctl.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "services/runtime/clock.h"
#include "services/runtime/realtime.h"

namespace {

using quad::services::steadyNowNs;

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr,
               "wakeup_latency: %s\nusage: wakeup_latency [--seconds S in (0, 3600]] "
               "[--period-us P in [50, 1000000]] [--deadline-periods D in [1, 1000]] "
               "[--slack-ns N in [1, 1000000]]\n",
               why);
  std::exit(2);
}

double parse(const char* flag, const char* text, double lo, double hi) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text, &end);
  if (errno != 0 || end == text || *end != '\0' || !(v >= lo && v <= hi)) {
    usage((std::string(flag) + " " + text + ": out of range or not a number").c_str());
  }
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 10, period_us = 1000, deadline_periods = 5, slack_ns = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::printf("usage: wakeup_latency [--seconds S] [--period-us P] [--deadline-periods D] "
                  "[--slack-ns N]\n(defaults 10 s, 1000 us, 5, 1 ns)\n");
      return 0;
    }
    if (i + 1 >= argc) usage(("missing value after " + a).c_str());
    const char* v = argv[++i];
    if (a == "--seconds") seconds = parse("--seconds", v, 1e-3, 3600);
    else if (a == "--period-us") period_us = parse("--period-us", v, 50, 1e6);
    else if (a == "--deadline-periods") deadline_periods = parse("--deadline-periods", v, 1, 1000);
    else if (a == "--slack-ns") slack_ns = parse("--slack-ns", v, 1, 1e6);
    else usage(("unknown argument '" + a + "'").c_str());
  }
  if (prctl(PR_SET_TIMERSLACK, static_cast<unsigned long>(slack_ns), 0UL, 0UL, 0UL) != 0) {
    std::fprintf(stderr, "wakeup_latency: cannot set the timer slack: %s\n", std::strerror(errno));
    return 1;
  }
  const int64_t period = static_cast<int64_t>(period_us * 1e3);
  const auto n = static_cast<std::size_t>(seconds * 1e6 / period_us);
  if (n == 0) usage("--seconds must cover at least one --period-us");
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
  std::printf("wakeups=%zu\n", late.size());
  std::printf("timer_slack_ns=%.0f\n", slack_ns);
  std::printf("lateness_p50_us=%.1f\n", static_cast<double>(late[late.size() / 2]) * 1e-3);
  std::printf("lateness_p99_us=%.1f\n",
              static_cast<double>(late[late.size() * 99 / 100]) * 1e-3);
  std::printf("lateness_max_us=%.1f\n", static_cast<double>(late.back()) * 1e-3);
  std::printf("later_than_1_period=%ld\n",
              static_cast<long>(count_over(static_cast<double>(period))));
  std::printf("later_than_deadline=%ld\n", static_cast<long>(count_over(deadline_ns)));
  if (have_schedstat) {
    std::printf("later_than_deadline_queued=%ld\n", queued);
    std::printf("later_than_deadline_timer_late=%ld\n", timer_late);
  } else {
    std::printf("later_than_deadline_queued=n/a\nlater_than_deadline_timer_late=n/a\n");
  }
  return 0;
}
