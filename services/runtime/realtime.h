#pragma once
// Real-time scheduling of the calling thread (Linux): the plant's loop thread and the
// controller's control path may run SCHED_FIFO (plant.loop_thread_priority,
// controller.control_thread_priority). Everything else stays at normal priority.

#include <cstdint>
#include <string>

namespace quad::services {

/// Time the calling thread has spent runnable but waiting for a CPU since it started [ns]
/// (run_delay, the second field of /proc/thread-self/schedstat), or -1 if the kernel does not
/// provide it. The difference of two readings over a late wake-up tells its cause: CPU
/// contention inside this OS (the thread waited on the run queue) or a timer that itself fired
/// late (the thread was not runnable: an interrupt held off, or a virtual CPU the host did not
/// run). Reads a file kept open per thread: a system call, no allocation after the first.
int64_t currentThreadRunQueueWaitNs();

/// Puts the calling thread in SCHED_FIFO at `priority` (1..99). Returns an empty string on
/// success, else why not (e.g. "Operation not permitted: needs root or CAP_SYS_NICE"); the
/// thread's scheduling is then unchanged. priority 0 does nothing and succeeds.
std::string setCurrentThreadFifoPriority(int priority);

/// Sets the calling thread's timer slack (how long the kernel may defer its timer wake-ups to
/// batch them; the default is 50 us) to `slack_ns` >= 1 [ns]. Returns an empty string on
/// success, else why not.
std::string setCurrentThreadTimerSlack(unsigned long slack_ns);

/// setCurrentThreadFifoPriority(priority) with the outcome logged: info "<thread> runs
/// SCHED_FIFO at priority P", or a warning naming `config_key` and why the thread stays at
/// normal priority. priority 0 does nothing and logs nothing.
void applyFifoPriority(int priority, const char* config_key, const char* thread);

/// applyFifoPriority() the first time it is called on the calling thread, nothing after: for a
/// path run by whichever thread the middleware calls it from (the controller's control path, the
/// plant's control receive thread). One flag per thread, shared by every caller on that thread.
void applyFifoPriorityOncePerThread(int priority, const char* config_key, const char* thread);

}  // namespace quad::services
