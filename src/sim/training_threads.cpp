#include "corvid/sim/training_threads.hpp"

#include <algorithm>
#include <atomic>
#include <ctime>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace corvid::sim {

double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double run_on_threads(int threads, int count, const std::function<void(int)>& run) {
  std::atomic<int> taken{0};
  std::mutex mutex;
  std::exception_ptr failure;
  double helper_cpu_seconds = 0.0;
  const auto work = [&] {
    try {
      for (int k = taken++; k < count; k = taken++) run(count - 1 - k);
    } catch (...) {
      taken = count;
      const std::lock_guard<std::mutex> lock(mutex);
      if (!failure) failure = std::current_exception();
    }
  };
  std::vector<std::thread> helpers;
  const int extra = std::clamp(threads, 1, std::max(count, 1)) - 1;
  helpers.reserve(static_cast<std::size_t>(extra));
  for (int t = 0; t < extra; ++t) {
    helpers.emplace_back([&] {
      const double start = thread_cpu_seconds();
      work();
      const std::lock_guard<std::mutex> lock(mutex);
      helper_cpu_seconds += thread_cpu_seconds() - start;
    });
  }
  work();
  for (std::thread& h : helpers) h.join();
  if (failure) std::rethrow_exception(failure);
  return helper_cpu_seconds;
}

}  // namespace corvid::sim
