// setCurrentThreadFifoPriority: 0 is a no-op, out-of-range priorities are refused with the
// range, and a valid one either takes effect on the calling thread only or says why not;
// setCurrentThreadNormalScheduling undoes it. The process's CPU affinity covers every thread,
// those running and those started later, and refuses a CPU the process is not offered without
// changing anything.
#include "services/runtime/realtime.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "common/config/config_error.h"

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

TEST(Realtime, NormalSchedulingUndoesAFifoPriority) {
  std::string raised, lowered;
  int policy_after = -1, priority_after = -1;
  std::thread t([&] {
    raised = setCurrentThreadFifoPriority(5);
    lowered = setCurrentThreadNormalScheduling();
    sched_param p{};
    pthread_getschedparam(pthread_self(), &policy_after, &p);
    priority_after = p.sched_priority;
  });
  t.join();
  if (!raised.empty()) GTEST_SKIP() << "cannot run SCHED_FIFO here: " << raised;
  EXPECT_EQ(lowered, "");
  EXPECT_EQ(policy_after, SCHED_OTHER);
  EXPECT_EQ(priority_after, 0);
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

std::vector<int> cpusOfThisThread() {
  cpu_set_t set;
  CPU_ZERO(&set);
  EXPECT_EQ(pthread_getaffinity_np(pthread_self(), sizeof set, &set), 0);
  std::vector<int> out;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
    if (CPU_ISSET(cpu, &set)) out.push_back(cpu);
  }
  return out;
}

// Gives the test's own thread its CPUs back (the only thread left when a test ends).
struct RestoreCpus {
  cpu_set_t set;
  RestoreCpus() { sched_getaffinity(0, sizeof set, &set); }
  ~RestoreCpus() { sched_setaffinity(0, sizeof set, &set); }
};

TEST(CpuAffinity, CpuListsAreWrittenInTheKernelsForm) {
  EXPECT_EQ(formatCpuList({}), "none");
  EXPECT_EQ(formatCpuList({1}), "1");
  EXPECT_EQ(formatCpuList({0, 1}), "0-1");
  EXPECT_EQ(formatCpuList({0, 2, 3, 4, 7, 9, 10}), "0,2-4,7,9-10");
}

TEST(CpuAffinity, AvailableCpusAreThoseOfTheCallingThread) {
  const std::vector<int> cpus = availableCpus();
  ASSERT_FALSE(cpus.empty());
  EXPECT_EQ(cpus, cpusOfThisThread());
  EXPECT_TRUE(std::is_sorted(cpus.begin(), cpus.end()));
}

TEST(CpuAffinity, AnEmptyListChangesNothing) {
  const std::vector<int> before = cpusOfThisThread();
  EXPECT_EQ(setProcessCpuAffinity({}), "");
  EXPECT_EQ(cpusOfThisThread(), before);
}

TEST(CpuAffinity, ACpuNotAvailableIsRefusedNamingItAndTheAvailableOnesChangingNothing) {
  const std::vector<int> before = availableCpus();
  const std::string available = formatCpuList(before);
  EXPECT_EQ(setProcessCpuAffinity({before.front(), 1023}),
            "CPU 1023 is not available to this process; available: " + available);
  EXPECT_EQ(setProcessCpuAffinity({4000, -1}),
            "CPUs -1,4000 are not available to this process; available: " + available);
  EXPECT_EQ(cpusOfThisThread(), before);
}

// GIVEN a thread already running WHEN the process is restricted to one CPU THEN that thread, the
// caller, and a thread started afterwards all run on that CPU only.
TEST(CpuAffinity, EveryThreadRunningAndStartedLaterRunsOnTheChosenCpus) {
  RestoreCpus restore;
  const int last = availableCpus().back();
  std::atomic<bool> pinned{false}, done{false};
  std::vector<int> seen_by_old_thread;
  std::thread old_thread([&] {
    while (!pinned) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    seen_by_old_thread = cpusOfThisThread();
    done = true;
  });
  ASSERT_EQ(setProcessCpuAffinity({last}), "");
  pinned = true;
  old_thread.join();
  EXPECT_TRUE(done);
  EXPECT_EQ(seen_by_old_thread, std::vector<int>{last});
  EXPECT_EQ(cpusOfThisThread(), std::vector<int>{last});
  std::vector<int> seen_by_new_thread;
  std::thread new_thread([&] { seen_by_new_thread = cpusOfThisThread(); });
  new_thread.join();
  EXPECT_EQ(seen_by_new_thread, std::vector<int>{last});
}

TEST(CpuAffinity, AFailureIsAConfigErrorNamingTheSourceAndTheField) {
  const std::string available = formatCpuList(availableCpus());
  try {
    applyProcessCpuAffinity({1023}, "plant.cpu_affinity", "sys.pb.txt");
    FAIL() << "no ConfigError";
  } catch (const config::ConfigError& e) {
    const std::string expected =
        "sys.pb.txt: plant.cpu_affinity = [1023]: CPU 1023 is not available to this process; "
        "available: " + available;
    EXPECT_EQ(std::string(e.what()), expected);
  }
  EXPECT_NO_THROW(applyProcessCpuAffinity({}, "plant.cpu_affinity", "sys.pb.txt"));
}

}  // namespace
}  // namespace quad::services
