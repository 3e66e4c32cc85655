// The limit of the architecture: an engine the planner can use in place of
// the forward model, which predicts each candidate's next readings from the
// simulator's true state - the pose and speeds the kinematics would reach,
// and noise-free ray casts from there - instead of from the sensorimotor
// history. Everything else is the learned robot's: the same leaves, the
// same safety governor and rewards. By default its predictions are exact,
// not limited to the model's output range of +-10 cm a step: an echo that
// appears or vanishes is predicted too, so what it reaches is the best the
// planner could do with a perfect forward model. With `clamped`, it is
// limited like the model (which, measured, loses more to the clamp's
// myopia than it gains: see bench/README.md).
//
// Exact means timed as the devices are: a step of the control loop reads
// each sonar group when it fires, and commands the tracks only after the
// last group's ranging (ControlStep::run). So the oracle predicts group g's
// next reading from the pose the robot will have when that group fires in
// the next step, the candidate driving the tracks since the command, as the
// Sabertooth will output it (whole 1/127 steps).
#pragma once

#include "corvid/control_step.hpp"
#include "corvid/drivers/sabertooth.hpp"
#include "corvid/drivers/srf02.hpp"
#include "corvid/sim/robot.hpp"

#include <array>
#include <cstdint>

namespace corvid::sim {

// What the sonars of `robot` would report from `pose` without noise: no
// echo as the driver reports it (its maximum range), nearer than the
// minimum as the minimum, in centimetre steps.
Distances reported_readings(const SimRobot& robot, const Pose& pose, const Srf02ArrayConfig& sonars);
// One noise-free range as the driver would report it: rounded as the
// simulated chip rounds, limited as the driver limits.
float reported_m(std::optional<double> range_m, const Srf02ArrayConfig& sonars);

// When the devices act within one step of the control loop: group g fires
// g rangings after the step starts, the tracks are commanded after the last
// group's ranging, and the next step starts one period after this one.
struct StepTiming {
  std::int64_t period_ns = 0;
  std::int64_t ranging_ns = 0;
  int groups = 0;
  StepTiming(std::int64_t period, const Srf02ArrayConfig& sonars)
      : period_ns(period),
        ranging_ns(static_cast<std::int64_t>(sonars.ranging_ms) * 1'000'000),
        groups(static_cast<int>(sonars.groups.size())) {}
  std::int64_t command_ns() const { return groups * ranging_ns; }
  // From a step's command to group g's firing in the next step.
  std::int64_t command_to_group_ns(int g) const { return period_ns - command_ns() + g * ranging_ns; }
};

class OracleEngine {
 public:
  // The true state behind a node of the tree: the robot's motion when the
  // node's command goes out.
  using State = Motion;
  struct Context {
    Motion motion;
    Distances last_m;  // the node's distances, which the output is a change from
  };

  // `period_ns`: the control loop's period; `tracks`: the motor driver's
  // settings (deadband, maximum power), which shape what the tracks get.
  OracleEngine(const SimRobot& robot, const Srf02ArrayConfig& sonars, const SabertoothConfig& tracks,
               std::int64_t period_ns, bool clamped = false);

  // A node's children share nothing but their frames and true states.
  struct Shared {};

  State root() const { return robot_.motion(); }
  Context context(const History& history, const State& state) const;
  Shared shared(const Frame&, const Frame&) const { return {}; }
  Context context(const Shared&, const Frame& last, const State& state) const;
  ModelOutput outcome(const Context& context, MotorState candidate, State& next) const;

  // The noise-free readings the next step will report, each group read
  // when it fires, and the motion at the next command: `candidate` sent
  // now, from `now`.
  Distances next_readings(const Motion& now, MotorState candidate, Motion& at_next_command) const;

 private:
  // The simulator's ticks from `from` for `span_ns` under the tracks'
  // powers; the footprint checked at every tick only when `collide`.
  Motion drive(Motion from, double want_forward, double want_turn, std::int64_t span_ns, bool collide) const;
  // Each group's readings where it fires, and the motion at the next
  // command. With `clear` given, the footprint is checked at those poses
  // instead of every tick, and `clear` says whether it was free there.
  Distances readings_while(const Motion& now, double want_forward, double want_turn, Motion& end, bool collide,
                           bool* clear) const;

  const SimRobot& robot_;
  Srf02ArrayConfig sonars_;
  SabertoothConfig tracks_;
  StepTiming timing_;
  bool clamped_;
};

// The oracle as a source of plans for the control step: the planner's tree,
// or with `held_steps` > 0 each of the five actions held for that many
// steps (Planner::plan_held).
class OraclePlanSource final : public PlanSource {
 public:
  explicit OraclePlanSource(const OracleEngine& engine, int held_steps = 0)
      : engine_(engine), held_steps_(held_steps) {}
  Plan plan(const Planner& planner, const History& history, const Clearance& room, Goal goal, float epsilon,
            Rng& rng) const override;

 private:
  const OracleEngine& engine_;
  int held_steps_;
};

}  // namespace corvid::sim
