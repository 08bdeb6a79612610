#include "services/runtime/realtime.h"

#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace quad::services {

namespace {

// /proc/thread-self/schedstat of the calling thread, opened at its first use, closed at exit.
struct SchedstatFile {
  int fd = ::open("/proc/thread-self/schedstat", O_RDONLY | O_CLOEXEC);
  ~SchedstatFile() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

int64_t currentThreadRunQueueWaitNs() {
  thread_local SchedstatFile file;
  if (file.fd < 0) return -1;
  char buf[96];
  const ssize_t n = ::pread(file.fd, buf, sizeof buf - 1, 0);
  if (n <= 0) return -1;
  buf[n] = '\0';
  long long on_cpu = 0, waited = 0;
  // A kernel that does not collect the figures prints zeros: a running thread has on_cpu > 0.
  if (std::sscanf(buf, "%lld %lld", &on_cpu, &waited) != 2 || on_cpu <= 0 || waited < 0) {
    return -1;
  }
  return static_cast<int64_t>(waited);
}

std::string setCurrentThreadFifoPriority(int priority) {
  if (priority == 0) return {};
  const int lo = sched_get_priority_min(SCHED_FIFO);
  const int hi = sched_get_priority_max(SCHED_FIFO);
  if (priority < lo || priority > hi) {
    return "SCHED_FIFO priority " + std::to_string(priority) + " outside [" + std::to_string(lo) +
           ", " + std::to_string(hi) + "]";
  }
  sched_param param{};
  param.sched_priority = priority;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  if (rc == 0) return {};
  std::string why = std::strerror(rc);
  if (rc == EPERM) {
    why += ": needs root, CAP_SYS_NICE or an RLIMIT_RTPRIO of at least the priority";
  }
  return why;
}

std::string setCurrentThreadTimerSlack(unsigned long slack_ns) {
  if (::prctl(PR_SET_TIMERSLACK, slack_ns, 0UL, 0UL, 0UL) == 0) return {};
  return std::strerror(errno);
}

void applyFifoPriority(int priority, const char* config_key, const char* thread) {
  if (priority == 0) return;
  const std::string error = setCurrentThreadFifoPriority(priority);
  if (error.empty()) {
    spdlog::info("{} runs SCHED_FIFO at priority {}", thread, priority);
  } else {
    spdlog::warn("{} = {}: cannot run the {} SCHED_FIFO ({}); it runs at normal priority",
                 config_key, priority, thread, error);
  }
}

void applyFifoPriorityOncePerThread(int priority, const char* config_key, const char* thread) {
  if (priority == 0) return;
  thread_local bool applied = false;
  if (applied) return;
  applied = true;
  applyFifoPriority(priority, config_key, thread);
}

}  // namespace quad::services
