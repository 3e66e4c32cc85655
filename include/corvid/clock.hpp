// Time as an interface: the daemon runs the control step on the monotonic
// clock, the simulator and the tests on a virtual one, with the same code.
#pragma once

#include <cstdint>

namespace corvid {

class Clock {
 public:
  virtual ~Clock() = default;
  // Monotonic nanoseconds; the origin is the clock's own.
  virtual std::int64_t now_ns() const = 0;
  // Blocks (or, for a virtual clock, advances) until `deadline_ns`.
  virtual void sleep_until_ns(std::int64_t deadline_ns) = 0;

  std::int64_t now_ms() const { return now_ns() / 1000000; }
};

// A clock that only moves when told to: tests and the simulator.
class ManualClock final : public Clock {
 public:
  explicit ManualClock(std::int64_t start_ns = 0) : now_(start_ns) {}
  std::int64_t now_ns() const override { return now_; }
  void sleep_until_ns(std::int64_t deadline_ns) override {
    if (deadline_ns > now_) now_ = deadline_ns;
  }
  void advance_ns(std::int64_t ns) { now_ += ns; }
  void advance_ms(std::int64_t ms) { now_ += ms * 1000000; }

 private:
  std::int64_t now_;
};

// CLOCK_MONOTONIC with absolute-deadline sleeps (clock_nanosleep).
class MonotonicClock final : public Clock {
 public:
  std::int64_t now_ns() const override;
  void sleep_until_ns(std::int64_t deadline_ns) override;
};

}  // namespace corvid
