// The limit of the architecture: an engine the planner can use in place of
// the forward model, which predicts each candidate's next readings from the
// simulator's true state - the pose and speeds the kinematics would reach,
// and noise-free ray casts from there - instead of from the sensorimotor
// history. Everything else is the learned robot's: the same 25 leaves, the
// same safety governor and rewards. By default its predictions are exact,
// not limited to the model's output range of +-10 cm a step: an echo that
// appears or vanishes is predicted too, so what it reaches is the best the
// planner could do with a perfect forward model. With `clamped`, it is
// limited like the model (which, measured, loses more to the clamp's
// myopia than it gains: see bench/README.md).
#pragma once

#include "corvid/control_step.hpp"
#include "corvid/drivers/srf02.hpp"
#include "corvid/sim/robot.hpp"

namespace corvid::sim {

// What the sonars of `robot` would report from `pose` without noise: no
// echo as the driver reports it (its maximum range), nearer than the
// minimum as the minimum, in centimetre steps.
Distances reported_readings(const SimRobot& robot, const Pose& pose, const Srf02ArrayConfig& sonars);
// One noise-free range as the driver would report it.
float reported_m(std::optional<double> range_m, const Srf02ArrayConfig& sonars);

class OracleEngine {
 public:
  // The true state behind a node of the tree.
  using State = Motion;
  struct Context {
    Motion motion;
    Distances last_m;  // the node's distances, which the output is a change from
  };

  // `period_s`: the time from one reading of the sonars to the next.
  OracleEngine(const SimRobot& robot, const Srf02ArrayConfig& sonars, double period_s, bool clamped = false);

  // A node's children share nothing but their frames and true states.
  struct Shared {};

  State root() const { return robot_.motion(); }
  Context context(const Frame& previous, const Frame& last, const State& state) const;
  Shared shared(const Frame&) const { return {}; }
  Context context(const Shared&, const Frame& last, const State& state) const;
  ModelOutput outcome(const Context& context, MotorState candidate, State& next) const;

 private:
  const SimRobot& robot_;
  Srf02ArrayConfig sonars_;
  double period_s_;
  bool clamped_;
};

// The oracle as a source of plans for the control step.
class OraclePlanSource final : public PlanSource {
 public:
  explicit OraclePlanSource(const OracleEngine& engine) : engine_(engine) {}
  Plan plan(const Planner& planner, const Frame& previous, const Frame& last, const Clearance& room, Goal goal,
            float epsilon, Rng& rng) const override;

 private:
  const OracleEngine& engine_;
};

}  // namespace corvid::sim
