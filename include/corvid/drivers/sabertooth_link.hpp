// The Sabertooth on a serial link that can vanish (a USB-serial adapter
// unplugged, a cable shaken loose), split between two threads so the
// control loop never opens a port, autobauds or sleeps:
//
//   loop:       drive() writes only while the link is up; a failed write
//               hands the link back and returns false (the step records
//               stopped tracks, the Sabertooth's serial timeout stops them)
//   supervisor: supervise() closes a failed port, reopens it with backoff,
//               runs Sabertooth::start() (autobaud, 0.5 s wait, serial
//               timeout) and hands the ready link to the loop
//
// One atomic flag says who owns the port and the Sabertooth: the loop while
// it is up, the supervisor while it is down. Each side touches them only
// while it owns them, so neither locks and the loop never waits.
#pragma once

#include "corvid/drivers/devices.hpp"
#include "corvid/drivers/report.hpp"
#include "corvid/drivers/sabertooth.hpp"
#include "corvid/drivers/serial_port.hpp"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace corvid {

// Reopen attempts: the first after `initial_ms`, each wait doubling to `max_ms`.
struct LinkBackoff {
  std::int64_t initial_ms = 100;
  std::int64_t max_ms = 5000;
};

class SabertoothLink final : public MotorDriver {
 public:
  // `loop_sink` receives the loop's reports, `supervisor_sink` the
  // supervisor's (each sink is called from one thread only).
  SabertoothLink(SerialPort& port, const SabertoothConfig& config, ReportSink loop_sink, ReportSink supervisor_sink,
                 LinkBackoff backoff = LinkBackoff{});
  SabertoothLink(const SabertoothLink&) = delete;
  SabertoothLink& operator=(const SabertoothLink&) = delete;

  // The loop's side (MotorDriver). Never opens, starts, allocates or waits
  // beyond one write timeout.
  bool drive(MotorState motors) override;
  // Zero to both motors and a drain: for shutdown, not for the loop.
  bool stop() override;
  std::int64_t command_timeout_ms() const override { return tracks_.command_timeout_ms(); }
  // Checked now, handed to the Sabertooth by the next drive() the loop
  // makes while it owns it (the supervisor may own it meanwhile).
  bool set_power_limits(float deadband, float max_power) override;
  float deadband() const override { return deadband_; }
  float max_power() const override { return max_power_; }
  bool stands_still(MotorState motors) const override;

  // The supervisor's side. When the link is down and `now_ms` has reached
  // the backoff, one attempt: open, start, hand over. Returns true when the
  // link is up. May block (the 0.5 s after an autobaud) and allocate.
  bool supervise(std::int64_t now_ms);
  // Runs supervise() on the monotonic clock until `stopping`, waking when
  // the loop hands the link back or the backoff ends: a thread's body.
  void run_supervisor(const std::atomic<bool>& stopping);
  // Wakes run_supervisor() (to see `stopping`).
  void wake() { wake_.notify_all(); }

  // Any thread.
  bool up() const { return up_.load(std::memory_order_acquire); }
  // How many times the link came up.
  std::uint64_t connections() const { return connections_.load(std::memory_order_relaxed); }
  std::uint64_t reconnect_attempts() const { return attempts_.load(std::memory_order_relaxed); }
  std::uint64_t write_errors() const { return write_errors_.load(std::memory_order_relaxed); }
  const std::string& port_name() const { return port_.name(); }

 private:
  SerialPort& port_;
  Sabertooth tracks_;  // reports nothing itself: the link reports for it
  ReportSink loop_sink_;
  ReportSink supervisor_sink_;
  LinkBackoff backoff_;

  std::atomic<bool> up_{false};
  std::atomic<std::uint64_t> connections_{0};
  std::atomic<std::uint64_t> attempts_{0};
  std::atomic<std::uint64_t> write_errors_{0};
  Condition write_failed_;  // the loop's
  float deadband_;          // the loop's: the limits in force from the next drive on
  float max_power_;
  bool limits_pending_ = false;

  // The supervisor's.
  Condition open_failed_;
  bool ever_up_ = false;
  std::int64_t delay_ms_;
  std::int64_t next_attempt_ms_ = 0;
  std::mutex wake_mutex_;
  std::condition_variable wake_;
};

}  // namespace corvid
