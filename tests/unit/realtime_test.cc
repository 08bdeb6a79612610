// setCurrentThreadFifoPriority: 0 is a no-op, out-of-range priorities are refused with the
// range, and a valid one either takes effect on the calling thread only or says why not.
#include "services/runtime/realtime.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <chrono>
#include <thread>

namespace quad::services {
namespace {

using ::testing::HasSubstr;

int policyOfThisThread() {
  int policy = -1;
  sched_param p{};
  EXPECT_EQ(pthread_getschedparam(pthread_self(), &policy, &p), 0);
  return policy;
}

TEST(Realtime, ZeroLeavesTheThreadAlone) {
  EXPECT_EQ(setCurrentThreadFifoPriority(0), "");
  EXPECT_EQ(policyOfThisThread(), SCHED_OTHER);
}

TEST(Realtime, OutOfRangePrioritiesAreRefusedWithTheRange) {
  EXPECT_THAT(setCurrentThreadFifoPriority(100), HasSubstr("outside [1, 99]"));
  EXPECT_THAT(setCurrentThreadFifoPriority(-1), HasSubstr("outside [1, 99]"));
  EXPECT_EQ(policyOfThisThread(), SCHED_OTHER);
}

TEST(Realtime, AValidPriorityAppliesToTheCallingThreadOnlyOrSaysWhyNot) {
  std::string error;
  int policy_inside = -1, priority_inside = -1;
  std::thread t([&] {
    error = setCurrentThreadFifoPriority(5);
    sched_param p{};
    pthread_getschedparam(pthread_self(), &policy_inside, &p);
    priority_inside = p.sched_priority;
  });
  t.join();
  if (error.empty()) {
    EXPECT_EQ(policy_inside, SCHED_FIFO);
    EXPECT_EQ(priority_inside, 5);
  } else {
    EXPECT_THAT(error, HasSubstr("needs root"));
    EXPECT_EQ(policy_inside, SCHED_OTHER);
  }
  EXPECT_EQ(policyOfThisThread(), SCHED_OTHER);  // the test's own thread is untouched
}

// The run-queue wait of this thread is readable here (Linux with schedstat), never decreases,
// and grows by no more than the time that passed.
TEST(Realtime, RunQueueWaitIsMonotonicAndBoundedByTheTimePassed) {
  const auto t0 = std::chrono::steady_clock::now();
  const int64_t a = currentThreadRunQueueWaitNs();
  if (a < 0) GTEST_SKIP() << "no /proc/thread-self/schedstat figures on this kernel";
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const int64_t b = currentThreadRunQueueWaitNs();
  const auto elapsed = std::chrono::steady_clock::now() - t0;
  EXPECT_GE(b, a);
  EXPECT_LE(b - a, std::chrono::duration_cast<std::chrono::nanoseconds>(elapsed).count());
}

// Two threads that spin on one CPU for 100 ms take turns: each waits on the run queue while the
// other runs, so their waits add up to a good part of the time (CFS gives each about half).
TEST(Realtime, RunQueueWaitGrowsForThreadsThatShareACpu) {
  if (currentThreadRunQueueWaitNs() < 0) GTEST_SKIP() << "no schedstat figures on this kernel";
  std::atomic<int> pinned{0};
  std::atomic<bool> go{false}, pin_failed{false};
  int64_t waited[2] = {0, 0};
  auto spin = [&](int i) {
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(0, &one);
    if (pthread_setaffinity_np(pthread_self(), sizeof one, &one) != 0) pin_failed = true;
    ++pinned;
    while (!go) std::this_thread::yield();
    const int64_t before = currentThreadRunQueueWaitNs();
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(100);
    while (std::chrono::steady_clock::now() < end) {
    }
    waited[i] = currentThreadRunQueueWaitNs() - before;
  };
  std::thread t0(spin, 0), t1(spin, 1);
  while (pinned < 2) std::this_thread::yield();
  go = true;
  t0.join();
  t1.join();
  if (pin_failed) GTEST_SKIP() << "cannot pin threads to CPU 0";
  EXPECT_GT(waited[0] + waited[1], 20'000'000) << waited[0] << " + " << waited[1] << " ns";
}

}  // namespace
}  // namespace quad::services
