// What the control step needs of its devices, and nothing more: the front
// end (ControlStep) talks to these, the back ends are the real drivers, a
// daemon's link supervision around them, or a simulation (ArduPilot's
// AP_RangeFinder keeps the same split).
#pragma once

#include "corvid/types.hpp"

#include <cstddef>
#include <cstdint>

namespace corvid {

// Sonars fired in groups whose cones do not overlap: for each group,
// fire_group(), wait ranging_ms() on the caller's clock, collect_group();
// then end_cycle() once.
class SonarArray {
 public:
  virtual ~SonarArray() = default;
  virtual std::size_t group_count() const = 0;
  virtual int ranging_ms() const = 0;
  virtual void fire_group(std::size_t group) = 0;
  virtual void collect_group(std::size_t group) = 0;
  virtual void end_cycle() = 0;
  virtual void fill_frame(Frame& frame) const = 0;
  // No sonar answers: the bus itself is gone or held.
  virtual bool bus_down() const = 0;
};

class MotorDriver {
 public:
  virtual ~MotorDriver() = default;
  // True when the command reached the motor driver. False: it did not (the
  // link is down, the write failed) and the tracks are stopped or about to
  // be, by the driver's own serial timeout. Bounded by one write timeout.
  virtual bool drive(MotorState motors) = 0;
  virtual bool stop() = 0;
  // How long after the last command the driver stops the tracks by itself
  // (the Sabertooth's serial timeout); 0 when it never does.
  virtual std::int64_t command_timeout_ms() const = 0;

  // Power below `deadband` is sent as zero, a command of 1 as `max_power`
  // (fractions of full power): a reload changes them at a step boundary.
  // False (nothing changes) for values the driver refuses. The loop's
  // thread only; no heap.
  virtual bool set_power_limits(float deadband, float max_power) = 0;
  // What drive() applies now (or from the next command on).
  virtual float deadband() const = 0;
  virtual float max_power() const = 0;
  // True when drive(motors) would give neither track any power (below the
  // deadband, rounded to zero): the robot stands still, whatever the
  // command says. Under the limits drive() applies next; no heap.
  virtual bool stands_still(MotorState motors) const = 0;
};

}  // namespace corvid
