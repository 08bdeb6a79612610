#pragma once
// Real-time scheduling of the calling thread (Linux): the plant's loop thread and the
// controller's control path may run SCHED_FIFO (plant.loop_thread_priority,
// controller.control_thread_priority). Everything else stays at normal priority. The CPUs a
// whole process runs on (plant.cpu_affinity, controller.cpu_affinity).

#include <cstdint>
#include <string>
#include <vector>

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

/// Puts the calling thread back in normal scheduling (SCHED_OTHER, nice value unchanged), e.g.
/// when its real-time work is done: work after it (writing a trajectory file) must not hold
/// the other threads of its CPU. Returns an empty string on success, else why not.
std::string setCurrentThreadNormalScheduling();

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

/// The CPUs the calling thread may run on (sched_getaffinity), ascending; empty if the system
/// call fails.
std::vector<int> availableCpus();

/// `cpus` as a CPU list in the kernel's form ("0-1,3"); "none" for an empty list. `cpus` must be
/// ascending and distinct.
std::string formatCpuList(const std::vector<int>& cpus);

/// Restricts every thread of this process to `cpus` (ascending, distinct ids): each thread
/// listed in /proc/self/task now, and through them every thread started later (a new thread
/// inherits its creator's affinity). Listed again until a pass finds no thread it has not set,
/// so a thread started meanwhile is covered too. Call it before starting the threads whose
/// placement matters (for the services: before the DDS participant). An empty `cpus` does
/// nothing and succeeds. Returns an empty string on success, else why not; when an id is not
/// among availableCpus() (or beyond CPU_SETSIZE) it names the ids and the CPUs available and
/// changes nothing.
std::string setProcessCpuAffinity(const std::vector<int>& cpus);

/// setProcessCpuAffinity(cpus) with the outcome logged (info "every thread runs on CPU 1
/// (<config_key>)"). An empty `cpus` does nothing and logs nothing.
/// @throws config::ConfigError "<source>: <config_key> = [ids]: <why>" when it fails: a
///         configured CPU that this machine does not offer the process is a config error.
void applyProcessCpuAffinity(const std::vector<int>& cpus, const std::string& config_key,
                             const std::string& source);

}  // namespace quad::services
