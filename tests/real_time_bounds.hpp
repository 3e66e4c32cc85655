// What a test may claim about real time in the build it runs in. Natively,
// the robot's own bounds. Under a sanitizer the loop's own code runs
// slower (AddressSanitizer about 2x, ThreadSanitizer 5 to 15x), so the
// bounds widen by a stated factor and are still asserted; under an
// emulator (qemu-arm) timing is the emulator's, and nothing is asserted.
// Either way the test prints which bounds it judged by, so that a reader
// of the test log sees a widened or skipped check.
#pragma once

#include "daemon_harness.hpp"

#include <chrono>
#include <cstdint>
#include <iostream>
#include <string>

namespace corvid::test {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAddressSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kAddressSanitized = true;
#else
constexpr bool kAddressSanitized = false;
#endif
#else
constexpr bool kAddressSanitized = false;
#endif

struct RealTimeBounds {
  bool asserted;
  const char* build;
  // A step's start against its deadline, 99th percentile: 20 ms natively,
  // a fifteenth of the robot's 300 ms period.
  std::int64_t jitter_p99_us;
  // SIGTERM to exit, the stop written: under a second natively.
  std::chrono::milliseconds sigterm_exit;
  // Steps that may end after their deadline on the wall clock, as a share
  // of all steps: none natively (the loop runs SCHED_FIFO as root). A
  // sanitizer's slowed step against a scaled period (15 ms at time scale
  // 20) misses now and then while training takes the other core.
  double wall_overrun_share;
  // The largest start lateness over a simulated daemon's first steps: 2 ms
  // natively, where a start paced from before the start-up measured 4-6 ms
  // (test_daemon).
  std::int64_t first_steps_jitter_us;
};

inline RealTimeBounds real_time_bounds() {
  // Said once per test binary: which bounds its timing checks use.
  static const RealTimeBounds bounds = [] {
    RealTimeBounds b{true, "native", 20000, std::chrono::milliseconds(1000), 0.0, 2000};
    if (under_emulator()) {
      b = {false, "under an emulator", 0, std::chrono::milliseconds(0), 1.0, 0};
    } else if (kSanitized) {
      b = {true,      "under a sanitizer (bounds x3, 2 % of steps late)",
           3 * 20000, std::chrono::milliseconds(3000),
           0.02,      3 * 2000};
    }
    std::cout << "real-time checks: " << b.build << (b.asserted ? "" : ": NOT ASSERTED") << "\n";
    return b;
  }();
  return bounds;
}

// The loop kept its period: no step ended after its deadline on the wall
// clock (under --sim the loop's own clock moves only when the loop does, so
// its overrun count cannot see a starved loop; status has both).
inline void check_kept_period(const json& status) {
  if (!real_time_bounds().asserted) return;
  INFO("real-time bounds: " << real_time_bounds().build);
  // The bounds are the robot's, whose loop runs SCHED_FIFO: granted only to
  // root or CAP_SYS_NICE. Without it a pass is luck and a failure chance.
  const std::string realtime = status["loop"].value("realtime", std::string{});
  INFO("the loop: " << realtime << " (these bounds need SCHED_FIFO: run the suite as root or with CAP_SYS_NICE)");
  REQUIRE(realtime.find("SCHED_FIFO") != std::string::npos);
  REQUIRE(realtime.find("not permitted") == std::string::npos);
  const auto steps = status["steps"].get<std::int64_t>();
  const auto late = status["loop"]["wall_overruns"].get<std::int64_t>();
  INFO(late << " of " << steps << " steps late on the wall clock");
  CHECK(static_cast<double>(late) <= real_time_bounds().wall_overrun_share * static_cast<double>(steps));
  CHECK(status["loop"]["overruns"].get<std::int64_t>() == 0);
}

}  // namespace corvid::test
