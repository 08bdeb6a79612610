#include "services/lab/realtime/child_process.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <thread>

extern char** environ;  // NOLINT: POSIX, declared by no standard header

namespace quad::lab {

namespace {

int decodeStatus(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

std::string errnoText(int err) {
  return std::strerror(err);
}

/// posix_spawn's attribute and file-action objects, destroyed on every path.
struct SpawnSetup {
  posix_spawnattr_t attr{};
  posix_spawn_file_actions_t actions{};
  bool attr_ok = false, actions_ok = false;
  ~SpawnSetup() {
    if (actions_ok) posix_spawn_file_actions_destroy(&actions);
    if (attr_ok) posix_spawnattr_destroy(&attr);
  }
};

void check(int rc, const std::string& what) {
  if (rc != 0) throw std::runtime_error(what + ": " + errnoText(rc));
}

}  // namespace

ChildProcess::ChildProcess(const std::vector<std::string>& argv, const std::string& stdout_path,
                           const std::string& stderr_path) {
  if (argv.empty()) throw std::invalid_argument("ChildProcess: argv is empty");
  const std::string& exe = argv[0];
  struct stat st {};
  if (::stat(exe.c_str(), &st) != 0 || !S_ISREG(st.st_mode) || ::access(exe.c_str(), X_OK) != 0) {
    throw std::runtime_error(exe + ": not an executable file (build it, or check bin_dir)");
  }
  // Created here, so that a path that cannot be written is named (a failed file action in the
  // child would only show as its exit status 127).
  for (const std::string* path : {&stdout_path, &stderr_path}) {
    const int fd = ::open(path->c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw std::runtime_error("cannot create " + *path + ": " + errnoText(errno));
    ::close(fd);
  }
  SpawnSetup s;
  const std::string spawn = "posix_spawn " + exe;
  check(posix_spawnattr_init(&s.attr), spawn);
  s.attr_ok = true;
  check(posix_spawn_file_actions_init(&s.actions), spawn);
  s.actions_ok = true;
  // Own process group; default SIGINT/SIGTERM; nothing blocked (the caller's mask is inherited
  // otherwise, and a service that cannot get SIGTERM cannot be stopped cleanly).
  sigset_t none, defaults;
  sigemptyset(&none);
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGTERM);
  sigaddset(&defaults, SIGPIPE);
  check(posix_spawnattr_setpgroup(&s.attr, 0), spawn);
  check(posix_spawnattr_setsigmask(&s.attr, &none), spawn);
  check(posix_spawnattr_setsigdefault(&s.attr, &defaults), spawn);
  check(posix_spawnattr_setflags(
            &s.attr, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF),
        spawn);
  check(posix_spawn_file_actions_addopen(&s.actions, 0, "/dev/null", O_RDONLY, 0), spawn);
  check(posix_spawn_file_actions_addopen(&s.actions, 1, stdout_path.c_str(),
                                         O_WRONLY | O_CREAT | O_TRUNC, 0644),
        spawn + " (stdout " + stdout_path + ")");
  check(posix_spawn_file_actions_addopen(&s.actions, 2, stderr_path.c_str(),
                                         O_WRONLY | O_CREAT | O_TRUNC, 0644),
        spawn + " (stderr " + stderr_path + ")");
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  check(posix_spawn(&pid, exe.c_str(), &s.actions, &s.attr, args.data(), environ), spawn);
  pid_ = pid;
}

ChildProcess::~ChildProcess() {
  if (pid_ > 0 && !status_) stop(std::chrono::milliseconds(1000));
}

bool ChildProcess::reap(bool block) {
  if (status_) return true;
  int status = 0;
  while (true) {
    const pid_t r = ::waitpid(pid_, &status, block ? 0 : WNOHANG);
    if (r == pid_) {
      status_ = decodeStatus(status);
      return true;
    }
    if (r == 0) return false;
    if (errno == EINTR) continue;
    status_ = -1;  // ECHILD: reaped elsewhere (a SIGCHLD handler); the status is lost
    return true;
  }
}

std::optional<int> ChildProcess::waitUntil(std::chrono::steady_clock::time_point deadline) {
  while (!reap(false)) {
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return status_;
}

void ChildProcess::signalGroup(int sig) {
  if (pid_ > 0 && !status_) ::kill(-pid_, sig);
}

int ChildProcess::stop(std::chrono::milliseconds grace) {
  signalGroup(SIGTERM);
  if (!waitUntil(std::chrono::steady_clock::now() + grace)) {
    signalGroup(SIGKILL);
    reap(true);
  }
  return *status_;
}

}  // namespace quad::lab
