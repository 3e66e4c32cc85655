// The process's real-time set-up, done once at start-up from the thread
// that becomes the control loop: small thread stacks and one malloc arena
// (so that locking memory stays affordable), then mlockall and SCHED_FIFO.
// Refusals are not fatal: the loop runs anyway and status says how.
#pragma once

#include <cstddef>
#include <string>

namespace corvid {

// Locked, every thread's whole stack is resident. The trainer's Eigen keeps
// temporaries of up to 128 KiB on its stack (EIGEN_STACK_ALLOCATION_LIMIT)
// and used 224 KiB through a training of 20000 pairs; the other threads
// used 8-20 KiB (measured with only touched pages resident), but a model
// load on the control-requests thread verifies it through the same Eigen
// code, so they keep room for one such temporary.
inline constexpr std::size_t kThreadStackBytes = 256 * 1024;
inline constexpr std::size_t kTrainerStackBytes = 512 * 1024;

// Before any thread is started, on the main thread: kThreadStackBytes for
// every thread made from here on, one malloc arena.
void small_thread_stacks();
// The stack size of threads made from here on.
void set_thread_stack_bytes(std::size_t bytes);

struct RealtimeSetup {
  bool ok = true;
  std::string note;  // what was granted, or what was refused
};
// For the calling thread (SCHED_FIFO) and the whole process (mlockall).
RealtimeSetup enter_realtime(bool lock_memory, int priority);

}  // namespace corvid
