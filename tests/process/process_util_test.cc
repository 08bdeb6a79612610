// Tests of the child-process helpers that the process-level tests are built on: exit codes,
// signal deaths, bounded waits that kill on timeout (the whole process group), environment
// passing, output capture, and that no child outlives its ChildProcess.
#include "process_util.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <cerrno>
#include <chrono>
#include <filesystem>
#include <string>
#include <system_error>
#include <thread>

namespace quad::testing {
namespace {

using std::chrono::milliseconds;
using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

/// True once `pid` no longer exists or is a zombie (a reparented grandchild may stay a zombie
/// until init reaps it); polls for up to 2 s.
bool processGone(pid_t pid) {
  const auto deadline = Clock::now() + std::chrono::seconds(2);
  while (Clock::now() < deadline) {
    if (::kill(pid, 0) != 0 && errno == ESRCH) return true;
    const std::string stat = readFile("/proc/" + std::to_string(pid) + "/stat");
    const auto paren = stat.rfind(')');
    if (paren != std::string::npos && paren + 2 < stat.size() && stat[paren + 2] == 'Z') {
      return true;
    }
    std::this_thread::sleep_for(milliseconds(10));
  }
  return false;
}

pid_t readPid(const std::string& path) {
  EXPECT_TRUE(waitForFileContains(path, "\n", milliseconds(3000))) << path;
  return static_cast<pid_t>(std::stol(readFile(path)));
}

TEST(RunToCompletion, ReportsTheExitCode) {
  EXPECT_EQ(runToCompletion({"/bin/sh", "-c", "exit 3"}).exit_code, 3);
  EXPECT_EQ(runToCompletion({"/bin/sh", "-c", "exit 0"}).exit_code, 0);
  const RunResult r = runToCompletion({"/bin/sh", "-c", "exit 255"});
  EXPECT_EQ(r.exit_code, 255);
  EXPECT_FALSE(r.timed_out);
}

TEST(RunToCompletion, ReportsDeathBySignalAs128PlusSignal) {
  EXPECT_EQ(runToCompletion({"/bin/sh", "-c", "kill -9 $$"}).exit_code, 128 + SIGKILL);
  EXPECT_EQ(runToCompletion({"/bin/sh", "-c", "kill -TERM $$"}).exit_code, 128 + SIGTERM);
}

TEST(RunToCompletion, KillsTheChildOnTimeout) {
  const ScopedTempDir tmp("process_util_test_");
  const std::string& dir = tmp.path();
  const auto t0 = Clock::now();
  // `exec` so that the pid written is the one of sleep itself, whatever the shell does.
  const RunResult r = runToCompletion({"/bin/sh", "-c", "echo $$ > " + dir + "/pid; exec sleep 5"},
                                      {}, milliseconds(200));
  const auto elapsed = Clock::now() - t0;
  EXPECT_TRUE(r.timed_out);
  EXPECT_EQ(r.exit_code, 128 + SIGKILL);
  EXPECT_GE(elapsed, milliseconds(200));
  EXPECT_LT(elapsed, milliseconds(2000));
  EXPECT_TRUE(processGone(readPid(dir + "/pid")));
}

TEST(RunToCompletion, TimeoutAlsoKillsGrandchildren) {
  const ScopedTempDir tmp("process_util_test_");
  const std::string& dir = tmp.path();
  // The shell waits on a background sleep: killing only the shell would orphan the sleep.
  const RunResult r = runToCompletion(
      {"/bin/sh", "-c", "sleep 5 & echo $! > " + dir + "/pid; wait"}, {}, milliseconds(300));
  EXPECT_TRUE(r.timed_out);
  EXPECT_TRUE(processGone(readPid(dir + "/pid")));
}

TEST(RunToCompletion, PassesAndOverridesEnvironmentVariables) {
  const RunResult r =
      runToCompletion({"/bin/sh", "-c", "echo \"$QUAD_A|$QUAD_B|$HOME\""},
                      {{"QUAD_A", "one two"}, {"QUAD_B", "x=y"}, {"HOME", "/nowhere"}});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out, "one two|x=y|/nowhere\n");
  // Everything else is inherited from the test.
  ::setenv("QUAD_PROCESS_UTIL_INHERITED", "yes", 1);
  EXPECT_EQ(runToCompletion({"/bin/sh", "-c", "echo $QUAD_PROCESS_UTIL_INHERITED"}).out, "yes\n");
  ::unsetenv("QUAD_PROCESS_UTIL_INHERITED");
}

TEST(RunToCompletion, CapturesStdoutAndStderrSeparately) {
  const RunResult r =
      runToCompletion({"/bin/sh", "-c", "printf 'line 1\\nline 2\\n'; echo oops >&2; exit 1"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.out, "line 1\nline 2\n");
  EXPECT_EQ(r.err, "oops\n");
}

TEST(RunToCompletion, LooksUpBareNamesInPath) {
  const RunResult r = runToCompletion({"sh", "-c", "echo found"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out, "found\n");
}

TEST(ChildProcess, ThrowsWhenTheProgramCannotBeExecuted) {
  ChildProcess child;
  try {
    child.start({"/nonexistent/program"});
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot execute /nonexistent/program"));
  }
  EXPECT_THROW(child.start({"quad_no_such_program_in_path"}), std::runtime_error);
  EXPECT_THROW(child.start({}), std::invalid_argument);
}

TEST(ChildProcess, SignalAndWaitReportTheSignal) {
  ChildProcess child;
  child.start({"/bin/sleep", "30"});
  EXPECT_GT(child.pid(), 0);
  EXPECT_TRUE(child.running());
  EXPECT_EQ(child.waitFor(milliseconds(50)), std::nullopt);
  child.signal(SIGKILL);
  EXPECT_EQ(child.waitFor(milliseconds(3000)), 128 + SIGKILL);
  EXPECT_FALSE(child.running());
  EXPECT_EQ(child.waitFor(milliseconds(0)), 128 + SIGKILL);  // remembered once reaped
  child.signal(SIGTERM);                                     // no-op after reaping
}

TEST(ChildProcess, GracefulStopWithSigint) {
  const ScopedTempDir tmp("process_util_test_");
  const std::string& dir = tmp.path();
  ChildProcess child;
  child.start(
      {"/bin/sh", "-c", "trap 'echo bye; exit 0' INT; echo ready; while :; do sleep 0.05; done"},
      {}, dir + "/out");
  ASSERT_TRUE(waitForFileContains(dir + "/out", "ready", milliseconds(3000)));
  child.signal(SIGINT);
  EXPECT_EQ(child.waitFor(milliseconds(3000)), 0);
  EXPECT_EQ(readFile(dir + "/out"), "ready\nbye\n");
}

TEST(ChildProcess, StartRefusesWhileRunningAndRestartsAfterExit) {
  ChildProcess child;
  child.start({"/bin/sleep", "30"});
  EXPECT_THROW(child.start({"/bin/true"}), std::logic_error);
  EXPECT_EQ(child.killAndWait(), 128 + SIGKILL);
  child.start({"/bin/sh", "-c", "exit 7"});
  EXPECT_EQ(child.waitFor(milliseconds(3000)), 7);
}

TEST(ChildProcess, DestructorKillsAndReapsARunningChild) {
  pid_t pid = -1;
  {
    ChildProcess child;
    child.start({"/bin/sleep", "30"});
    pid = child.pid();
    ASSERT_TRUE(child.running());
  }
  // Reaped, not a zombie: the pid no longer exists at all.
  EXPECT_EQ(::kill(pid, 0), -1);
  EXPECT_EQ(errno, ESRCH);
}

TEST(ChildProcess, MovedFromObjectNoLongerOwnsTheChild) {
  ChildProcess a;
  a.start({"/bin/sleep", "30"});
  const pid_t pid = a.pid();
  ChildProcess b(std::move(a));
  EXPECT_EQ(a.pid(), -1);  // NOLINT(bugprone-use-after-move): checking the moved-from state
  EXPECT_FALSE(a.running());
  EXPECT_EQ(b.pid(), pid);
  EXPECT_TRUE(b.running());
}

TEST(WaitForFileContains, SeesTextWrittenLaterAndGivesUpAtTheDeadline) {
  const ScopedTempDir tmp("process_util_test_");
  const std::string& dir = tmp.path();
  const std::string file = dir + "/log";
  ChildProcess child;
  child.start({"/bin/sh", "-c", "sleep 0.2; echo 'service ready'; sleep 30"}, {}, file);
  EXPECT_FALSE(waitForFileContains(file, "service ready", milliseconds(50)));
  EXPECT_TRUE(waitForFileContains(file, "service ready", milliseconds(3000)));
  const auto t0 = Clock::now();
  EXPECT_FALSE(waitForFileContains(file, "never printed", milliseconds(100)));
  EXPECT_LT(Clock::now() - t0, milliseconds(1000));
  EXPECT_FALSE(waitForFileContains(dir + "/missing", "x", milliseconds(30)));
}

TEST(MakeTempDir, CreatesAFreshDirectoryUnderTmp) {
  const ScopedTempDir dir_a("process_util_test_"), dir_b("process_util_test_");
  const std::string& a = dir_a.path();
  EXPECT_NE(a, dir_b.path());
  EXPECT_EQ(a.rfind("/tmp/process_util_test_", 0), 0u);
  EXPECT_TRUE(std::filesystem::is_directory(a));
  EXPECT_EQ(readFile(a + "/nothing"), "");
}

}  // namespace
}  // namespace quad::testing
