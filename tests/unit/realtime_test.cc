// setCurrentThreadFifoPriority: 0 is a no-op, out-of-range priorities are refused with the
// range, and a valid one either takes effect on the calling thread only or says why not.
#include "common/realtime.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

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
// and a thread that only sleeps adds (almost) none while it sleeps.
TEST(Realtime, RunQueueWaitIsMonotonicAndSleepingAddsNone) {
  const int64_t a = currentThreadRunQueueWaitNs();
  if (a < 0) GTEST_SKIP() << "no /proc/thread-self/schedstat on this kernel";
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const int64_t b = currentThreadRunQueueWaitNs();
  EXPECT_GE(b, a);
  EXPECT_LT(b - a, 50'000'000) << "a sleeping thread is not runnable";
  // Each thread reads its own: a new thread starts near zero.
  int64_t other = -2;
  std::thread([&] { other = currentThreadRunQueueWaitNs(); }).join();
  EXPECT_GE(other, 0);
}

}  // namespace
}  // namespace quad::services
