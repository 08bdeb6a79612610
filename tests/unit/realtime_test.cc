// setCurrentThreadFifoPriority: 0 is a no-op, out-of-range priorities are refused with the
// range, and a valid one either takes effect on the calling thread only or says why not.
#include "common/realtime.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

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

}  // namespace
}  // namespace quad::services
