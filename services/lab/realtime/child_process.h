#pragma once

// One service process of a real-time run: started with posix_spawn in a process group of its
// own (so that a signal reaches whatever it runs), stdin from /dev/null, stdout and stderr to
// files, the caller's environment, SIGINT/SIGTERM at their default action and no signal blocked
// (whatever the caller blocks). Every wait is bounded; the destructor stops a child still
// running (SIGTERM to its group, 1 s, then SIGKILL) and reaps it, so an exception never leaves a
// process behind. A caller killed outright (SIGKILL) does leave its children running.
//
// Exit statuses are shell-style: the exit code, or 128 + the signal that killed the child.
// Linux/POSIX. Not thread-safe: one object, one thread.

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace quad::lab {

class ChildProcess {
 public:
  /// Starts argv[0] (a path) with arguments argv[1..].
  /// @throws std::invalid_argument for an empty argv; std::runtime_error naming the program if
  ///         it is not an executable file, an output file cannot be opened or posix_spawn fails.
  ChildProcess(const std::vector<std::string>& argv, const std::string& stdout_path,
               const std::string& stderr_path);
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess();

  /// Waits until the child exits or `deadline` passes; its status, or nullopt if still running.
  std::optional<int> waitUntil(std::chrono::steady_clock::time_point deadline);
  /// Sends `sig` to the child's process group (nothing once it has been reaped).
  void signalGroup(int sig);
  /// SIGTERM to the group, up to `grace` for the child to exit, then SIGKILL; its status.
  int stop(std::chrono::milliseconds grace);
  /// The status once the child has been reaped.
  const std::optional<int>& status() const { return status_; }
  pid_t pid() const { return pid_; }

 private:
  bool reap(bool block);

  pid_t pid_ = -1;
  std::optional<int> status_;
};

}  // namespace quad::lab
