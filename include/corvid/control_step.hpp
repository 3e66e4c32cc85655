// One control step, written once: the daemon runs it on the monotonic clock,
// the experiment runner on the simulator's virtual clock.
//
//   for each firing group: trigger, wait the ranging time, collect
//   -> frame (distances, sensor status, the motors in force meanwhile)
//   -> plan over the forward model (safety-governed candidates)
//   -> command the tracks (the keep-alive for the Sabertooth's timeout)
//   -> hand the frame and the plan to a recorder
//
// After construction it neither allocates nor throws.
#pragma once

#include "corvid/clock.hpp"
#include "corvid/driven_trail.hpp"
#include "corvid/drivers/devices.hpp"
#include "corvid/experience_log.hpp"
#include "corvid/exploration.hpp"
#include "corvid/fault_detection.hpp"
#include "corvid/free_space.hpp"
#include "corvid/obstacle_memory.hpp"
#include "corvid/planner.hpp"
#include "corvid/stall_detector.hpp"

#include <array>
#include <cstdint>

namespace corvid {

struct StepCommand {
  StepCommand() = default;
  StepCommand(ControlMode m, Goal g, float e, MotorState by_hand = {})
      : mode(m), goal(g), epsilon(e), manual(by_hand) {}
  ControlMode mode = ControlMode::explore;
  Goal goal = Goal::hold_distance;
  float epsilon = 0.0F;  // exploration probability in goal-directed modes
  MotorState manual;     // ControlMode::manual: what the person asks for, before the governor
};

struct StepResult {
  ExperienceRecord record;  // the frame and what was decided on it
  Plan plan;
  float reward = 0.0F;  // of the measured distances under the goal
  // No usable sonar, or the tracks did not get the command: stopped
  // whatever the mode.
  bool halted = false;
  bool drive_ok = true;  // the motor driver got this step's command
  // What the tracks run on after this step: the plan's motors when the
  // driver got them; after a failed write the last command it did get,
  // until the driver's timeout has stopped them. The next frame records it.
  MotorState applied;
  // The room the governor allowed this step (this frame's readings and the
  // obstacle memory), and what the memory held.
  Clearance room{0.0F, 0.0F, 0.0F, 0.0F};
  MemorySnapshot memory;
  std::int64_t started_ns = 0;
  std::int64_t finished_ns = 0;
  std::uint64_t step = 0;  // 1 for the step's first run, counting on
  // Steps in a row, this one included, on which the robot was asked to
  // drive (not paused, not halted) and did not advance (it stood, or
  // turned on the spot), with the governor allowing no advance: boxed in,
  // whatever the planner wants. 0 otherwise.
  std::uint64_t blocked_steps = 0;
  // The step overrode the plan to back out over the driven trail
  // (SafetyParams::escape_after_s), or to pull away from a stall.
  bool escaping = false;
  // The direction the tracks were found stalled in (stall_detector.hpp),
  // refused until the robot has moved the other way or turned: +1
  // forward, -1 backing, 0 none.
  int stalled = 0;
};

// Chooses a step's plan: the forward model on the robot; in experiments
// also the simulator's oracle. Must not allocate, block or throw.
class PlanSource {
 public:
  virtual ~PlanSource() = default;
  virtual Plan plan(const Planner& planner, const History& history, const Clearance& room, Goal goal, float epsilon,
                    Rng& rng) const = 0;
};

// A learned model as a source of plans: one forward model (the thesis's)
// or an ensemble (its mean, the spread penalty), through the Planner's
// overload for it. Holds a reference: the model outlives the step's run.
template <typename Model>
class LearnedPlanSource final : public PlanSource {
 public:
  explicit LearnedPlanSource(const Model& model) : model_(model) {}
  Plan plan(const Planner& planner, const History& history, const Clearance& room, Goal goal, float epsilon,
            Rng& rng) const override {
    return planner.plan(model_, history, room, goal, epsilon, rng);
  }

 private:
  const Model& model_;
};
using ModelPlanSource = LearnedPlanSource<ForwardModel>;
using EnsemblePlanSource = LearnedPlanSource<ForwardEnsemble>;

// What the step does beyond planning: how it explores, and whether it
// watches the model's residuals for sensor faults.
struct StepOptions {
  ExplorationParams exploration;
  FaultDetectionParams fault_detection;
};

// Receives every step's result; must not block (the daemon queues it).
class StepRecorder {
 public:
  virtual ~StepRecorder() = default;
  virtual void record(const StepResult& result) = 0;
};

class ControlStep {
 public:
  // A sonar repeating its exact reading (centimetre resolution) for this
  // many steps while the robot is driven is taken to be stuck: a chip that
  // latched a value, or a transducer covered by debris. Echo noise changes
  // a real reading every few steps; 10 steps is 3 s of motion.
  static constexpr int kStuckSteps = 10;
  // Steps count towards it only while at least this many other sonars
  // changed their reading: a robot that does not move is not evidence.
  static constexpr int kStuckWitnesses = 2;

  ControlStep(SonarArray& sonars, MotorDriver& tracks, Clock& clock, const PlannerParams& planner, std::uint64_t seed,
              const StepOptions& options = {});

  // Runs one step with `model`; returns when the tracks have been commanded.
  const StepResult& run(const ForwardModel& model, const StepCommand& command, StepRecorder* recorder);
  // With an ensemble: one member plans as `model` does, more on their mean
  // less the planner's spread penalty.
  const StepResult& run(const ForwardEnsemble& models, const StepCommand& command, StepRecorder* recorder);
  // The same with any source of plans.
  const StepResult& run(const PlanSource& source, const StepCommand& command, StepRecorder* recorder);

  // Forget the history (after the robot was moved, or a long pause), and
  // treat the tracks as stopped.
  void reset();
  // A new model predicts differently: its residuals need a new baseline.
  void model_changed() { monitor_.reset(); }
  // Forget what the governor remembers of the room (held echoes, the
  // obstacle memory, the driven trail): the readings of the next frame
  // are all it knows. Done at every paused step, since the robot may be
  // carried or freed by hand while paused, and on an operator's command
  // (corvidctl forget) for a robot held by points nothing can clear.
  void forget_surroundings();
  // Stop the tracks now (shutdown, pause, error paths); false when the
  // command did not reach the driver.
  bool stop();

  // New planner settings (a reload), from the next step on; false and
  // ignored when planner_params_error refuses them. Allocation-free.
  bool set_planner(const PlannerParams& params);

  // New exploration and fault-detection settings (a reload), from the next
  // step on. An explorer or monitor whose parameters changed starts afresh
  // (its statistics belong to the old ones: the monitor's warm-up begins
  // again); one left alike keeps its state. Allocation-free.
  void set_options(const StepOptions& options);
  StepOptions options() const { return {explorer_.params(), monitor_.params()}; }

  const Planner& planner() const { return planner_; }
  const ResidualMonitor& fault_monitor() const { return monitor_; }
  const Explorer& explorer() const { return explorer_; }
  // What the governor remembers of the last frames' echoes.
  const ObstacleMemory& memory() const { return memory_; }
  const StepResult& last() const { return result_; }
  std::uint64_t steps() const { return steps_; }

 private:
  void mark_stuck_sonars(Frame& frame);
  // Takes the frame's evidence of a stall and lets a stalled direction go
  // once the robot has moved away.
  void watch_for_stall(const Frame& frame, float dt_s, const SafetyParams& safety);

  SonarArray& sonars_;
  MotorDriver& tracks_;
  Clock& clock_;
  Planner planner_;
  Rng rng_;
  // The two frames before this step's: a model with three frames of
  // history reads both (the first plans see the first frame twice).
  Frame before_;
  Frame previous_;
  bool have_previous_ = false;
  // What the planner ramps from: this step's command, zero once one failed
  // (speeds ramp up again from standstill after the link comes back).
  MotorState commanded_;
  // The last command that reached the driver, and when: the tracks run on
  // it, coasting through failed writes, until the driver's timeout.
  MotorState applied_;
  std::int64_t applied_ns_ = 0;
  EchoHold echo_hold_;
  ObstacleMemory memory_;
  DrivenTrail trail_;
  FreeSpace free_space_;
  Explorer explorer_;
  ResidualMonitor monitor_;
  // The last step's prediction of this step's frame, for the residuals.
  bool have_prediction_ = false;
  Distances predicted_m_ = Distances::Zero();
  int predicted_region_ = -1;
  // Steps each sonar has repeated its reading while the tracks were driven.
  std::array<int, kSensorCount> unchanged_steps_{};
  std::uint64_t blocked_steps_ = 0;
  float blocked_s_ = 0.0F;
  StallDetector stall_;
  int stalled_ = 0;
  bool stall_found_ = false;  // on this frame
  float stalled_s_ = 0.0F;
  float unstalled_m_ = 0.0F;  // moved away since (metres, commanded)
  float unstalled_rad_ = 0.0F;
  // What is left of the escape under way (metres), and its way: -1 backing
  // out of a deadlock or off a stall driving forward, +1 forward off one
  // backing.
  float escape_left_m_ = 0.0F;
  int escape_dir_ = -1;
  StepResult result_;
  std::uint64_t steps_ = 0;
};

}  // namespace corvid
