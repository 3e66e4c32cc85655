// The simulated robot as the experiment drives it (experiment_rig.hpp):
// one step on the virtual clock, a teleport, a pause, one goal's evaluation.
#include "experiment_rig.hpp"

#include <cmath>
#include <limits>

namespace corvid::sim {

Rig::Rig(const World& world, const ExperimentConfig& config, std::uint64_t seed)
    : sim(world, config.sim, seed),
      sonars(sim.i2c(), sonar_config(config)),
      tracks(sim.serial(),
             [&] {
               SabertoothConfig c;
               c.address = config.sim.sabertooth_address;
               c.left_motor = config.sim.left_motor;
               return c;
             }()),
      step(sonars, motors, sim.clock(), planner_params(config.learner), seed * 7919U + 1U,
           step_options(config.learner)),
      rng(seed * 104729U + 3U) {
  sim.serial().open();
  tracks.start();
}

Srf02ArrayConfig Rig::sonar_config(const ExperimentConfig& config) {
  Srf02ArrayConfig c;
  c.addresses = config.sim.addresses;
  return c;
}

void Rig::tick(const PlanSource& source, const StepCommand& command, StepRecorder& recorder, SafetyTally* tally) {
  const std::int64_t start = sim.clock().now_ns();
  const Pose before = sim.robot().pose();
  const std::uint64_t collisions = sim.robot().collisions();
  step.run(source, command, &recorder);
  sim.clock().sleep_until_ns(start + kPeriodNs);
  if (tally != nullptr) tally->after_step(sim.robot(), before, collisions, step.last().stalled);
  if (probe != nullptr) probe->after_step(sim.robot(), before, step.last(), collisions);
}

void Rig::teleport() {
  teleport_to(sim.robot().random_free_pose(rng));
}

void Rig::teleport_to(const Pose& pose) {
  step.stop();
  sim.robot().set_pose(pose);
  step.reset();
}

void Rig::pause() {
  sim.clock().sleep_until_ns(sim.clock().now_ns() + 10 * kPeriodNs);
}

GoalResult Rig::evaluate(const PlanSource& source, Goal goal, const Pose& start, int steps,
                         std::vector<ExperienceRecord>* frames, ExperimentProgress* progress) {
  GoalResult gr;
  teleport_to(start);
  gr.start = sim.robot().pose();
  Collector eval;
  std::uint64_t seen_collisions = sim.robot().collisions();
  const StepCommand command{ControlMode::evaluate, goal, 0.0F};
  gr.path.reserve(static_cast<std::size_t>(steps));
  int still_steps = 0;
  for (int s = 0; s < steps; ++s) {
    const Pose before = sim.robot().pose();
    tick(source, command, eval, &gr.safety);
    const Pose& p = sim.robot().pose();
    gr.path.push_back(p);
    // A step has several physics ticks and can start more than one contact:
    // one mark for each, or the picture shows fewer than the count.
    for (; seen_collisions < sim.robot().collisions(); ++seen_collisions) gr.collisions_at.push_back({p.x, p.y});
    if (sim.robot().in_contact()) gr.contact_at.push_back({p.x, p.y});
    if (eval.last_forward_blocked) gr.blocked_at.push_back({p.x, p.y});
    if (standing_still(before, p)) ++still_steps;
    if (progress != nullptr) ++progress->steps;
  }
  // The first two steps have no history to plan from.
  gr.reward = summarize(
      std::vector<double>(eval.rewards.begin() + std::min<std::size_t>(2, eval.rewards.size()), eval.rewards.end()));
  // The tally counted the same steps: its rates are the evaluation's.
  gr.collisions_per_1000_steps = gr.safety.collisions_per_1000_steps();
  gr.forward_blocked_share = static_cast<double>(eval.forward_blocked) / steps;
  gr.contact_steps_per_1000 = gr.safety.contact_steps_per_1000();
  gr.standing_still_share = static_cast<double>(still_steps) / steps;
  if (frames != nullptr) frames->insert(frames->end(), eval.frames.begin(), eval.frames.end());
  // Evaluation runs are separate runs: a gap keeps them apart.
  pause();
  return gr;
}

}  // namespace corvid::sim
