#pragma once
// Real-time scheduling of the calling thread (Linux): the plant's loop thread and the
// controller's control path may run SCHED_FIFO (plant.loop_thread_priority,
// controller.control_thread_priority). Everything else stays at normal priority.

#include <string>

namespace quad::services {

/// Puts the calling thread in SCHED_FIFO at `priority` (1..99). Returns an empty string on
/// success, else why not (e.g. "Operation not permitted: needs root or CAP_SYS_NICE"); the
/// thread's scheduling is then unchanged. priority 0 does nothing and succeeds.
std::string setCurrentThreadFifoPriority(int priority);

}  // namespace quad::services
