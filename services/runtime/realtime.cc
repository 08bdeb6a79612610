#include "services/runtime/realtime.h"

#include <dirent.h>
#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <set>

#include "common/config/config_error.h"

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

std::string setCurrentThreadNormalScheduling() {
  sched_param param{};
  param.sched_priority = 0;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_OTHER, &param);
  return rc == 0 ? std::string() : std::strerror(rc);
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

std::vector<int> availableCpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::vector<int> out;
  if (sched_getaffinity(0, sizeof set, &set) != 0) return out;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
    if (CPU_ISSET(cpu, &set)) out.push_back(cpu);
  }
  return out;
}

std::string formatCpuList(const std::vector<int>& cpus) {
  if (cpus.empty()) return "none";
  std::string out;
  for (std::size_t i = 0; i < cpus.size();) {
    std::size_t j = i;
    while (j + 1 < cpus.size() && cpus[j + 1] == cpus[j] + 1) ++j;
    if (!out.empty()) out += ',';
    out += std::to_string(cpus[i]);
    if (j > i) out += '-' + std::to_string(cpus[j]);
    i = j + 1;
  }
  return out;
}

namespace {

// The thread ids of this process now (/proc/self/task), or an error message.
std::string listThreads(std::set<pid_t>* tids) {
  DIR* dir = ::opendir("/proc/self/task");
  if (dir == nullptr) return std::string("cannot list /proc/self/task: ") + std::strerror(errno);
  while (const dirent* entry = ::readdir(dir)) {
    char* end = nullptr;
    const long tid = std::strtol(entry->d_name, &end, 10);
    if (end != entry->d_name && *end == '\0' && tid > 0) tids->insert(static_cast<pid_t>(tid));
  }
  ::closedir(dir);
  return {};
}

}  // namespace

std::string setProcessCpuAffinity(const std::vector<int>& cpus) {
  if (cpus.empty()) return {};
  const std::vector<int> available = availableCpus();
  std::vector<int> missing;
  cpu_set_t set;
  CPU_ZERO(&set);
  for (const int cpu : cpus) {
    const bool offered = cpu >= 0 && cpu < CPU_SETSIZE &&
                         std::binary_search(available.begin(), available.end(), cpu);
    if (offered) {
      CPU_SET(cpu, &set);
    } else {
      missing.push_back(cpu);
    }
  }
  if (!missing.empty()) {
    std::sort(missing.begin(), missing.end());
    return std::string(missing.size() == 1 ? "CPU " : "CPUs ") + formatCpuList(missing) +
           (missing.size() == 1 ? " is" : " are") +
           " not available to this process; available: " + formatCpuList(available);
  }
  // A pass sets every thread not yet set; a thread started during a pass by one not yet set may
  // carry the old affinity, so list again until a pass finds nothing new (bounded: a process
  // that keeps starting threads at start-up is a bug this reports).
  std::set<pid_t> done;
  constexpr int kMaxPasses = 16;
  for (int pass = 0; pass < kMaxPasses; ++pass) {
    std::set<pid_t> tids;
    if (std::string error = listThreads(&tids); !error.empty()) return error;
    bool found_new = false;
    for (const pid_t tid : tids) {
      if (done.count(tid) != 0) continue;
      found_new = true;
      if (sched_setaffinity(tid, sizeof set, &set) != 0 && errno != ESRCH) {  // ESRCH: it ended
        return "sched_setaffinity of thread " + std::to_string(tid) + ": " + std::strerror(errno);
      }
      done.insert(tid);
    }
    if (!found_new) return {};
  }
  return "threads kept starting while their CPUs were set (" + std::to_string(kMaxPasses) +
         " passes)";
}

void applyProcessCpuAffinity(const std::vector<int>& cpus, const std::string& config_key,
                             const std::string& source) {
  if (cpus.empty()) return;
  const std::string error = setProcessCpuAffinity(cpus);
  if (!error.empty()) {
    throw config::ConfigError(source + ": " + config_key + " = [" + formatCpuList(cpus) +
                              "]: " + error);
  }
  spdlog::info("every thread runs on {} {} ({})", cpus.size() == 1 ? "CPU" : "CPUs",
               formatCpuList(cpus), config_key);
}

}  // namespace quad::services
