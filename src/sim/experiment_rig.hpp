// The simulated robot as the experiment drives it: the real SRF02 and
// Sabertooth drivers on the simulator's register-level devices, the shared
// control step, a 0.3 s period on the virtual clock. Private to the
// experiment runner and the survey.
#pragma once

#include "collision_probe.hpp"
#include "corvid/control_step.hpp"
#include "corvid/drivers/sabertooth.hpp"
#include "corvid/drivers/srf02.hpp"
#include "corvid/experience_log.hpp"
#include "corvid/sim/experiment.hpp"

#include <vector>

namespace corvid::sim {

inline constexpr std::int64_t kPeriodNs = 300'000'000;
inline constexpr double kPeriod_s = 0.3;

// Seeds of a seed's independent random streams: the protocol's own robot,
// the oracle's twin, the test log, the generalisation log, the homing and
// the teaching trials never share one, so adding or removing one part changes none of the others.
enum class Stream : std::uint64_t {
  test_log = 1,
  generalization_log = 2,
  oracle = 3,
  oracle_rows = 4,
  generalization_selection = 5,
  homing = 6,
  homing_oracle = 7,
  teaching = 8,
};
inline std::uint64_t stream_seed(std::uint64_t seed, Stream s) {
  return seed * 1'000'003U + static_cast<std::uint64_t>(s) * 7'777'777U + 11U;
}

// Collects a step's records, and logs them.
class Collector final : public StepRecorder {
 public:
  explicit Collector(ExperienceLogWriter* log = nullptr) : log_(log) {}
  void record(const StepResult& r) override {
    frames.push_back(r.record);
    rewards.push_back(static_cast<double>(r.reward));
    forward_blocked += r.plan.forward_blocked ? 1 : 0;
    last_forward_blocked = r.plan.forward_blocked;
    if (log_ != nullptr) log_->append(r.record);
  }
  std::vector<ExperienceRecord> frames;
  std::vector<double> rewards;
  int forward_blocked = 0;
  bool last_forward_blocked = false;

 private:
  ExperienceLogWriter* log_;
};

struct Rig {
  SimulatedCorvid sim;
  Srf02Array sonars;
  Sabertooth tracks;
  SabertoothMotorDriver motors{tracks};
  ControlStep step;
  Rng rng;
  CollisionProbe* probe = nullptr;  // told of every evaluation step, if set

  Rig(const World& world, const ExperimentConfig& config, std::uint64_t seed);
  static Srf02ArrayConfig sonar_config(const ExperimentConfig& config);
  // One 0.3 s step on the virtual clock, period kept as the daemon keeps it;
  // counted in `tally` when one is given.
  void tick(const PlanSource& source, const StepCommand& command, StepRecorder& recorder, SafetyTally* tally = nullptr);
  void tick(const ForwardModel& model, const StepCommand& command, StepRecorder& recorder,
            SafetyTally* tally = nullptr) {
    tick(ModelPlanSource(model), command, recorder, tally);
  }
  // One goal's evaluation from `start`: rewards, collisions (and where),
  // forward-blocked steps, the true path; its frames appended to `frames`.
  GoalResult evaluate(const PlanSource& source, Goal goal, const Pose& start, int steps,
                      std::vector<ExperienceRecord>* frames, ExperimentProgress* progress);
  // The robot stopped and put somewhere else; the control step forgets.
  void teleport();
  void teleport_to(const Pose& pose);
  // Time passes with the robot standing: the data filter then starts a
  // new run, as it would after a pause on the real robot.
  void pause();
};

}  // namespace corvid::sim
