#include "realtime.hpp"

#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <cerrno>
#include <cstddef>
#include <cstring>

namespace corvid {

void set_thread_stack_bytes(std::size_t bytes) {
  pthread_attr_t attributes;
  pthread_attr_init(&attributes);
  pthread_attr_setstacksize(&attributes, bytes);
  pthread_setattr_default_np(&attributes);
  pthread_attr_destroy(&attributes);
}

void small_thread_stacks() {
  // With memory locked, every thread's whole stack and every malloc arena
  // is resident: glibc's defaults (8 MiB stacks, an arena per thread) would
  // pin ~100 MiB of a 256 MiB board (one thread made before this call, the
  // signal thread's, was 8 MiB of corvidd's 23 MiB). None of our threads
  // recurses, and only the loop (which never allocates) is time-critical,
  // so small stacks and one arena cost nothing.
  set_thread_stack_bytes(kThreadStackBytes);
  mallopt(M_ARENA_MAX, 1);
  // A training's pair matrices (megabytes each for learning.max_frames =
  // 20000) are mapped on their own and unmapped when freed. glibc's
  // default threshold moves up to the size of what was freed, after which
  // they come from the heap, which fragments and, locked, keeps every page
  // it ever grew: 18 MiB resident after a training of 20000 pairs instead
  // of the 14 MiB before it (bench/README.md). A fixed value keeps it put
  // (the loop never allocates).
  mallopt(M_MMAP_THRESHOLD, 128 * 1024);
}

RealtimeSetup enter_realtime(bool lock_memory, int priority) {
  std::string refused;
  if (lock_memory && ::mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    refused += std::string("mlockall refused (") + std::strerror(errno) + "); ";
  }
  if (priority > 0) {
    sched_param p{};
    p.sched_priority = priority;
    if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) != 0) {
      refused += "SCHED_FIFO " + std::to_string(priority) + " not permitted; running at normal priority";
    }
  }
  if (!refused.empty()) return {false, refused};
  return {true, (priority > 0 ? "SCHED_FIFO " + std::to_string(priority) : std::string("normal priority")) +
                    (lock_memory ? ", memory locked" : ", memory not locked")};
}

}  // namespace corvid
