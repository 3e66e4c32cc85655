#include "corvid/sim/oracle.hpp"

#include "corvid/drivers/sabertooth.hpp"
#include "corvid/encoding.hpp"

#include <cmath>

namespace corvid::sim {
float reported_m(std::optional<double> range_m, const Srf02ArrayConfig& sonars) {
  const float maximum_m = static_cast<float>(sonars.maximum_range_cm) / 100.0F;
  if (!range_m || *range_m > static_cast<double>(maximum_m)) return maximum_m;
  const float cm = std::round(static_cast<float>(*range_m) * 100.0F);
  return std::max(static_cast<float>(sonars.minimum_range_cm) / 100.0F, cm / 100.0F);
}

Distances reported_readings(const SimRobot& robot, const Pose& pose, const Srf02ArrayConfig& sonars) {
  Distances d;
  for (int i = 0; i < kSensorCount; ++i) d(i) = reported_m(robot.true_range_at(pose, i), sonars);
  return d;
}

OracleEngine::OracleEngine(const SimRobot& robot, const Srf02ArrayConfig& sonars, double period_s, bool clamped)
    : robot_(robot), sonars_(sonars), period_s_(period_s), clamped_(clamped) {}

OracleEngine::Context OracleEngine::context(const Frame&, const Frame& last, const State& state) const {
  return {state, last.distances_m};
}

OracleEngine::Context OracleEngine::context(const Shared&, const Frame& last, const State& state) const {
  return {state, last.distances_m};
}

ModelOutput OracleEngine::outcome(const Context& context, MotorState candidate, State& next) const {
  // The motor driver's mixing, undone as the simulated robot undoes it.
  const TrackPower power = track_power(candidate);
  const double want_forward = static_cast<double>(power.left + power.right) / 2.0;
  const double want_turn = static_cast<double>(power.left - power.right) / 2.0;
  // The simulator's own ticks, so the pose comes out as the simulator's
  // will. The footprint is checked once, at the end: 30 checks for each of
  // the 30 candidates would cost milliseconds a step, and a step that ends
  // in contact is what a collision means to the planner either way.
  const double tick_s = SimulatedCorvid::kTick_s;
  next = context.motion;
  for (double t = 0.0; t < period_s_ - 1e-9; t += tick_s) {
    next = robot_.kinematics(next, want_forward, want_turn, std::min(tick_s, period_s_ - t), false);
  }
  if (!robot_.footprint_free(next.pose)) next = {context.motion.pose, 0.0, 0.0, true};
  const Distances reading = reported_readings(robot_, next.pose, sonars_);
  if (clamped_) return encode_target(context.last_m, reading);
  // Unclamped, in the model's units: the planner's decoding adds it back.
  return (reading - context.last_m) / kOutputChangeScale_m;
}

Plan OraclePlanSource::plan(const Planner& planner, const Frame& previous, const Frame& last, const Clearance& room,
                            Goal goal, float epsilon, Rng& rng) const {
  return planner.plan_engine(engine_, previous, last, room, goal, epsilon, rng);
}

}  // namespace corvid::sim
