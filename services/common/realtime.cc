#include "common/realtime.h"

#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>

#include <cerrno>
#include <cstring>

namespace quad::services {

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

}  // namespace quad::services
