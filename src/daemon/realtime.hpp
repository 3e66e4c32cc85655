// The process's real-time set-up, done once at start-up from the thread
// that becomes the control loop: small thread stacks and one malloc arena
// (so that locking memory stays affordable), then mlockall and SCHED_FIFO.
// Refusals are not fatal: the loop runs anyway and status says how.
#pragma once

#include <string>

namespace corvid {

// Before any thread is started.
void small_thread_stacks();

struct RealtimeSetup {
  bool ok = true;
  std::string note;  // what was granted, or what was refused
};
// For the calling thread (SCHED_FIFO) and the whole process (mlockall).
RealtimeSetup enter_realtime(bool lock_memory, int priority);

}  // namespace corvid
