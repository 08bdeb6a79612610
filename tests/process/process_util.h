#pragma once

// Helpers for process-level tests: run real executables as child processes from gtest, with
// bounded waits and no orphans.
//
//  * ChildProcess starts one executable (fork + execve) with stdin from /dev/null, stdout and
//    stderr to files (or inherited), and the test's environment plus overrides. The child leads
//    its own process group and gets SIGKILL if the test process dies (PR_SET_PDEATHSIG), so
//    killing it also kills what it spawned (e.g. the command of `sh -c`).
//  * Every wait is bounded by a timeout. The destructor SIGKILLs the whole group of a child that
//    is still running and reaps it.
//  * Exit statuses are shell-style: the exit code, or 128 + signal number if a signal killed it.
//
// Linux only (prctl). Not thread-safe: use one ChildProcess from one thread.

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

extern char** environ;  // NOLINT: POSIX, declared by no standard header

namespace quad::testing {

/// Variables added to (or overriding those of) the test's environment.
using EnvVars = std::map<std::string, std::string>;

namespace detail {

inline std::string errnoMessage(const std::string& what, int err) {
  return what + ": " + std::strerror(err);
}

/// Shell-style status: exit code, or 128 + signal.
inline int decodeStatus(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

/// argv[0] as given if it contains '/', else the first executable match in `path_var`.
inline std::string resolveExecutable(const std::string& name, const std::string& path_var) {
  if (name.find('/') != std::string::npos) return name;
  std::stringstream dirs(path_var);
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const std::string candidate = (dir.empty() ? std::string(".") : dir) + "/" + name;
    struct stat st {};
    if (::stat(candidate.c_str(), &st) == 0 && S_ISREG(st.st_mode) &&
        ::access(candidate.c_str(), X_OK) == 0) {
      return candidate;
    }
  }
  throw std::runtime_error("ChildProcess: '" + name + "' not found in PATH (" + path_var + ")");
}

/// Opens `path` for the child (truncated), or returns -1 for an empty path (inherit).
inline int openOutput(const std::string& path) {
  if (path.empty()) return -1;
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(errnoMessage("ChildProcess: cannot open " + path, errno));
  return fd;
}

/// Closes the descriptors it holds when it goes out of scope.
struct FdCloser {
  std::vector<int> fds;
  ~FdCloser() {
    for (int fd : fds) {
      if (fd >= 0) ::close(fd);
    }
  }
};

}  // namespace detail

class ChildProcess {
 public:
  ChildProcess() = default;
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ChildProcess(ChildProcess&& other) noexcept { *this = std::move(other); }
  /// Kills (as the destructor does) a child this object still runs, then takes over `other`'s.
  ChildProcess& operator=(ChildProcess&& other) noexcept {
    if (this != &other) {
      killAndWait();
      pid_ = std::exchange(other.pid_, -1);
      status_ = std::exchange(other.status_, std::nullopt);
    }
    return *this;
  }
  /// SIGKILLs the child's process group if the child is still running, then reaps it.
  ~ChildProcess() { killAndWait(); }

  /// Starts argv[0] (a path, or a name looked up in PATH — the child's PATH if `env` sets it)
  /// with arguments argv[1..]. stdout/stderr go to the given files (created or truncated), or
  /// are inherited from the test when the path is empty; stdin is /dev/null.
  /// @throws std::invalid_argument if argv is empty; std::logic_error if a child is still
  ///         running; std::runtime_error if a file cannot be opened, fork fails or the program
  ///         cannot be executed (the errno of execve is reported).
  void start(const std::vector<std::string>& argv, const EnvVars& env = {},
             const std::string& stdout_path = "", const std::string& stderr_path = "") {
    if (argv.empty()) throw std::invalid_argument("ChildProcess::start: argv is empty");
    if (pid_ > 0 && !status_) throw std::logic_error("ChildProcess::start: already running");

    // Everything the child needs is prepared here: between fork and execve only
    // async-signal-safe calls are allowed (no allocation).
    std::vector<std::string> env_strings;
    for (char** e = environ; *e != nullptr; ++e) {
      const std::string entry(*e);
      if (env.count(entry.substr(0, entry.find('='))) == 0) env_strings.push_back(entry);
    }
    for (const auto& [key, value] : env) env_strings.push_back(key + "=" + value);
    const auto path_it = env.find("PATH");
    const char* parent_path = std::getenv("PATH");
    const std::string exe = detail::resolveExecutable(
        argv[0], path_it != env.end() ? path_it->second
                                      : std::string(parent_path ? parent_path : "/usr/bin:/bin"));
    std::vector<char*> argv_ptrs, env_ptrs;
    for (const auto& a : argv) argv_ptrs.push_back(const_cast<char*>(a.c_str()));
    argv_ptrs.push_back(nullptr);
    for (const auto& e : env_strings) env_ptrs.push_back(const_cast<char*>(e.c_str()));
    env_ptrs.push_back(nullptr);

    detail::FdCloser fds;
    const int in_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
    fds.fds.push_back(in_fd);
    if (in_fd < 0) throw std::runtime_error(detail::errnoMessage("open /dev/null", errno));
    const int out_fd = detail::openOutput(stdout_path);
    fds.fds.push_back(out_fd);
    const int err_fd = detail::openOutput(stderr_path);
    fds.fds.push_back(err_fd);
    // The child writes execve's errno here; the write end closes on a successful exec.
    int report[2];
    if (::pipe2(report, O_CLOEXEC) != 0) {
      throw std::runtime_error(detail::errnoMessage("pipe2", errno));
    }
    fds.fds.push_back(report[0]);
    fds.fds.push_back(report[1]);

    const pid_t parent = ::getpid();
    const pid_t pid = ::fork();
    if (pid < 0) throw std::runtime_error(detail::errnoMessage("fork", errno));
    if (pid == 0) {
      ::setpgid(0, 0);
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() != parent) ::_exit(127);  // the test died before prctl
      // dup2 clears O_CLOEXEC on the target descriptor.
      ::dup2(in_fd, STDIN_FILENO);
      if (out_fd >= 0) ::dup2(out_fd, STDOUT_FILENO);
      if (err_fd >= 0) ::dup2(err_fd, STDERR_FILENO);
      ::execve(exe.c_str(), argv_ptrs.data(), env_ptrs.data());
      const int err = errno;
      ssize_t ignored = ::write(report[1], &err, sizeof err);
      (void)ignored;
      ::_exit(127);
    }
    // Also set from the parent: no race with a kill of the group right after start().
    ::setpgid(pid, pid);
    pid_ = pid;
    status_.reset();
    ::close(report[1]);
    fds.fds.back() = -1;
    int child_errno = 0;
    ssize_t n;
    do {
      n = ::read(report[0], &child_errno, sizeof child_errno);
    } while (n < 0 && errno == EINTR);
    if (n > 0) {
      waitFor(std::chrono::milliseconds(5000));  // it is exiting with 127
      throw std::runtime_error(
          detail::errnoMessage("ChildProcess: cannot execute " + exe, child_errno));
    }
  }

  /// Process id, or -1 if never started.
  pid_t pid() const { return pid_; }

  /// True while the child has not exited (it is reaped as soon as it has).
  bool running() {
    if (pid_ <= 0 || status_) return false;
    poll();
    return !status_;
  }

  /// Sends `sig` to the child itself (not its group); no-op once it has been reaped.
  void signal(int sig) {
    if (pid_ > 0 && !status_) ::kill(pid_, sig);
  }

  /// Waits up to `timeout` for the child to exit. @return its shell-style exit status, or
  /// nullopt if it is still running at the deadline (or was never started).
  std::optional<int> waitFor(std::chrono::milliseconds timeout) {
    if (pid_ <= 0) return std::nullopt;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      poll();
      if (status_) return status_;
      const auto now = std::chrono::steady_clock::now();
      if (now >= deadline) return std::nullopt;
      std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(
          deadline - now, std::chrono::milliseconds(5)));
    }
  }

  /// SIGKILLs the child's process group (if the child is still running) and waits up to
  /// `timeout` for it. @return the exit status (137 when the kill did it), or nullopt.
  std::optional<int> killAndWait(std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    if (pid_ <= 0) return std::nullopt;
    if (status_) return status_;
    // Not reaped yet, so the pid (and group id) cannot have been reused.
    if (::kill(-pid_, SIGKILL) != 0) ::kill(pid_, SIGKILL);
    const auto status = waitFor(timeout);
    if (!status) std::fprintf(stderr, "ChildProcess: pid %d survived SIGKILL\n", pid_);
    return status;
  }

 private:
  /// Reaps the child without blocking if it has exited.
  void poll() {
    if (status_) return;  // reaped already: waitpid would now fail with ECHILD
    int status = 0;
    pid_t r;
    do {
      r = ::waitpid(pid_, &status, WNOHANG);
    } while (r < 0 && errno == EINTR);
    if (r == pid_) {
      status_ = detail::decodeStatus(status);
    } else if (r < 0) {
      status_ = -1;  // ECHILD: reaped elsewhere (e.g. SIGCHLD ignored); status unknown
    }
  }

  pid_t pid_ = -1;
  std::optional<int> status_;  // set once reaped
};

/// Whole contents of a file; empty if it cannot be read.
inline std::string readFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

/// Polls `path` every ~20 ms until it contains `needle`. @return false at the deadline.
inline bool waitForFileContains(const std::string& path, const std::string& needle,
                                std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    if (readFile(path).find(needle) != std::string::npos) return true;
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return false;
    std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(
        deadline - now, std::chrono::milliseconds(20)));
  }
}

/// Polls `pred` every ~10 ms until it holds. @return false at the deadline. For what arrives
/// over DDS after a process has exited: on a loaded machine it may take a while to be read.
template <class Pred>
bool eventually(Pred pred, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return false;
    std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(
        deadline - now, std::chrono::milliseconds(10)));
  }
  return true;
}

/// Creates a fresh directory /tmp/<prefix>XXXXXX. @throws std::runtime_error on failure.
inline std::string makeTempDir(const std::string& prefix) {
  std::string tmpl = "/tmp/" + prefix + "XXXXXX";
  if (::mkdtemp(tmpl.data()) == nullptr) {
    throw std::runtime_error(detail::errnoMessage("mkdtemp " + tmpl, errno));
  }
  return tmpl;
}

/// A makeTempDir() directory, removed with its contents when the object goes (unless keep()).
class ScopedTempDir {
 public:
  explicit ScopedTempDir(const std::string& prefix) : path_(makeTempDir(prefix)) {}
  ~ScopedTempDir() {
    if (keep_) return;
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScopedTempDir(const ScopedTempDir&) = delete;
  ScopedTempDir& operator=(const ScopedTempDir&) = delete;
  const std::string& path() const { return path_; }
  /// Leaves the directory in place (e.g. the outputs of a failed test).
  void keep() { keep_ = true; }

 private:
  std::string path_;
  bool keep_ = false;
};

struct RunResult {
  int exit_code = -1;  ///< shell-style status; after a timeout, the one of the kill (137)
  std::string out;     ///< everything written to stdout
  std::string err;     ///< everything written to stderr
  bool timed_out = false;
};

/// Runs a program to completion, capturing stdout and stderr (through temporary files, removed
/// afterwards). A child still running after `timeout` is killed with its process group.
/// @throws what ChildProcess::start() throws.
inline RunResult runToCompletion(const std::vector<std::string>& argv, const EnvVars& env = {},
                                 std::chrono::milliseconds timeout = std::chrono::seconds(30)) {
  const ScopedTempDir tmp("quad_run_");
  const std::string& dir = tmp.path();
  RunResult result;
  ChildProcess child;
  child.start(argv, env, dir + "/stdout", dir + "/stderr");
  std::optional<int> status = child.waitFor(timeout);
  if (!status) {
    result.timed_out = true;
    status = child.killAndWait();
  }
  result.exit_code = status.value_or(-1);
  result.out = readFile(dir + "/stdout");
  result.err = readFile(dir + "/stderr");
  return result;
}

/// The key=value lines of a service's summary (stdout): a key is non-empty and has no space;
/// other lines (tables, prose) are skipped.
inline std::map<std::string, std::string> parseKeyValues(const std::string& text) {
  std::map<std::string, std::string> kv;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const auto eq = line.find('=');
    if (eq == std::string::npos || eq == 0 || line.find(' ') < eq) continue;
    kv[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return kv;
}

}  // namespace quad::testing
