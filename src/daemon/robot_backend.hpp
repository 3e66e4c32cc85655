// The robot the loop drives, behind one interface: the hardware (Linux I2C,
// a serial port) or the simulated robot (the register-level fakes on a
// virtual clock). The loop calls the same hooks on either and never asks
// which it has; fault injection exists only in the simulated one.
#pragma once

#include "config.hpp"
#include "control_protocol.hpp"

#include "corvid/clock.hpp"
#include "corvid/control_step.hpp"
#include "corvid/drivers/sabertooth_link.hpp"
#include "corvid/drivers/srf02.hpp"

#include <spdlog/logger.h>
#include <nlohmann/json.hpp>

#include <array>
#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

namespace corvid {

class RobotBackend {
 public:
  virtual ~RobotBackend() = default;

  virtual Clock& clock() = 0;
  virtual SonarArray& sonars() = 0;
  virtual MotorDriver& motors() = 0;

  // The loop's thread, once, just before its first step: a simulation's
  // virtual time is paced against the wall clock from here, not from when
  // the backend was made (the start-up in between is no step's lateness).
  virtual void loop_starting() {}
  // The loop's thread, before each step: simulated faults and pacing; on the
  // hardware nothing.
  virtual void before_step() = 0;
  // The loop's thread, after each step: the devices' state for status (a
  // try-lock: a status request may see it one step stale, the loop never
  // waits).
  virtual void after_step(const StepResult& last) = 0;
  // How late a step starting now is against `deadline_ns` (on clock()), on
  // the clock a user would time it with; nullopt when nothing paces the
  // loop (a simulation as fast as possible).
  virtual std::optional<std::int64_t> lateness_ns(std::int64_t deadline_ns) const = 0;

  // A thread's body: brings lost links back (reopen, restart) until
  // `stopping`; returns at once when the backend needs no such thread.
  virtual void supervise(const std::atomic<bool>& stopping) = 0;
  // Wakes supervise() to see `stopping`.
  virtual void wake_supervisor() = 0;

  // The socket thread.
  virtual nlohmann::json devices_json() = 0;
  // Empty when the fault was queued for the next step boundary, else why
  // it cannot be.
  virtual std::string inject(const FaultSpec& fault) = 0;
  // "" on the hardware, " (simulated robot)" otherwise: for READY's status.
  virtual const char* description() const = 0;
  // After the loop ended and the tracks were stopped.
  virtual void log_shutdown() {}
};

// What the simulated backend needs beyond the configuration.
struct SimulatedRobotOptions {
  std::string world_path;
  double time_scale = 1.0;  // 0 = as fast as possible
  std::uint64_t seed = 1;
  // Drive the motor driver configured in [devices.serial] instead of the
  // simulated one (bench-testing a real Sabertooth; the robot stands still).
  bool real_motor_driver = false;
  // A held bus blocks each transfer kOmapI2cTimeoutMs, as the Overo's
  // adapter does, instead of devices.i2c.timeout_ms.
  bool omap_i2c = false;
  // True while the log writer is far behind: at full speed the simulated
  // loop waits for it rather than outrun it.
  std::function<bool()> writer_behind;
  // The simulated trainer crash, and the trainer holding the model gate for
  // this many ms.
  std::function<void()> crash_trainer;
  std::function<void(int)> stall_trainer_gate;
};

// Both back ends' common part: the sonar array on a bus and the Sabertooth
// on a supervised serial link, and their state for status.
class DeviceStack {
 public:
  // `supervisor_reports` is called on the thread that runs link.supervise().
  DeviceStack(I2cBus& bus, SerialPort& port, const DaemonConfig& config, ReportSink loop_reports,
              ReportSink supervisor_reports, std::shared_ptr<spdlog::logger> log);
  // Start-up, on the main thread: probe the sonars (logged) and bring the
  // link up once (the supervisor retries later if that fails).
  void start(std::int64_t now_ms);
  void publish(const StepResult& last);
  nlohmann::json json();

  Srf02Array sonars;
  SabertoothLink link;

 private:
  struct Snapshot {
    std::array<SonarReading, kSensorCount> sonars{};
    bool bus_down = false;
    std::uint64_t bus_reopens = 0;
  };
  I2cBus& bus_;
  std::shared_ptr<spdlog::logger> log_;
  std::mutex mutex_;
  Snapshot snapshot_;
};

// nullptr when the devices cannot be set up at all (logged).
std::unique_ptr<RobotBackend> make_hardware_backend(const DaemonConfig& config, ReportSink loop_reports,
                                                    std::shared_ptr<spdlog::logger> log);
std::unique_ptr<RobotBackend> make_simulated_backend(const DaemonConfig& config, SimulatedRobotOptions options,
                                                     ReportSink loop_reports, std::shared_ptr<spdlog::logger> log);
// Reports straight into the log: for threads that may block on it.
ReportSink logger_sink(std::shared_ptr<spdlog::logger> log);
// The serial port [devices.serial] names: a socket ("unix:...") or a tty.
std::unique_ptr<SerialPort> make_serial_port(const SerialConfig& config);

}  // namespace corvid
