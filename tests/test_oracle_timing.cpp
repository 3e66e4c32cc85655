// The oracle against the simulator itself: its prediction of a step is what
// the noise-free simulated robot then reads, through the real drivers and
// the control step, timed as the devices are. And the held-action planner
// the oracle can use beside the tree.
#include "sim_support.hpp"

#include "corvid/control_step.hpp"
#include "corvid/drivers/sabertooth.hpp"
#include "corvid/drivers/srf02.hpp"
#include "corvid/planner.hpp"
#include "corvid/sim/oracle.hpp"
#include "corvid/sim/robot.hpp"
#include "corvid/sim/world.hpp"
#include "test_paths.hpp"

#include <cmath>
#include <string>
#include <vector>

using namespace corvid;
using namespace corvid::sim;
using namespace corvid::test;

namespace {

constexpr std::int64_t kPeriodNs = 300'000'000;

struct Steps final : StepRecorder {
  void record(const StepResult& r) override { results.push_back(r); }
  std::vector<StepResult> results;
};

// The experiment's robot: the real SRF02 and Sabertooth drivers on the
// simulator's devices, the shared control step, a 0.3 s period.
struct Robot {
  SimulatedCorvid sim;
  Srf02Array sonars;
  Sabertooth tracks;
  SabertoothMotorDriver motors{tracks};
  ControlStep step;
  Robot(const World& world, const SimConfig& config)
      : sim(world, config, 5),
        sonars(sim.i2c(), Srf02ArrayConfig{}),
        tracks(sim.serial(), SabertoothConfig{}),
        step(sonars, motors, sim.clock(), PlannerParams{}, 11) {
    sim.serial().open();
    REQUIRE(tracks.start().ok());
  }
  void tick(const PlanSource& source, const StepCommand& command, StepRecorder& recorder) {
    const std::int64_t start = sim.clock().now_ns();
    step.run(source, command, &recorder);
    sim.clock().sleep_until_ns(start + kPeriodNs);
  }
};

}  // namespace

TEST_CASE("the oracle's prediction of a step is what the noise-free simulator reads at the next step") {
  auto world = load_world(std::string(corvid::test::source_dir()) + "/worlds/thesis-arena.toml");
  REQUIRE(world.ok());
  SimConfig config;
  config.sonar = clean();
  Robot robot(*world, config);
  Rng rng(3);
  REQUIRE(robot.sim.robot().set_pose(robot.sim.robot().random_free_pose(rng)));
  const OracleEngine oracle(robot.sim.robot(), robot.sonars.config(), robot.tracks.config(), kPeriodNs);
  const OraclePlanSource source(oracle);
  Steps steps;
  // Random actions (governed), with goal-driven stretches in between, so
  // the robot accelerates, brakes and turns on the spot.
  constexpr int kSteps = 400;
  for (int s = 0; s < kSteps; ++s) {
    StepCommand command;
    command.mode = (s / 50) % 2 == 0 ? ControlMode::explore : ControlMode::evaluate;
    command.goal = kAllGoals[static_cast<std::size_t>((s / 100) % kGoalCount)];
    if (s % 100 == 0) {
      // From somewhere else now and then: the whole room, not one corner.
      robot.step.stop();
      robot.sim.clock().sleep_until_ns(robot.sim.clock().now_ns() + kPeriodNs);
      REQUIRE(robot.sim.robot().set_pose(robot.sim.robot().random_free_pose(rng)));
      robot.step.reset();
    }
    robot.tick(source, command, steps);
  }
  REQUIRE(steps.results.size() == static_cast<std::size_t>(kSteps));
  int compared = 0, moved = 0, changed = 0;
  for (std::size_t k = 0; k + 1 < steps.results.size(); ++k) {
    if ((k + 1) % 100 == 0) continue;  // the robot is put elsewhere before the next step
    const StepResult& now = steps.results[k];
    const Frame& next = steps.results[k + 1].record.frame;
    // The prediction is for the command the plan chose; a step whose
    // command the control step changed afterwards drove something else.
    const auto chosen = static_cast<std::size_t>(static_cast<int>(now.plan.action));
    if (!now.drive_ok || now.plan.motors.forward != now.plan.candidates[chosen].forward ||
        now.plan.motors.turn != now.plan.candidates[chosen].turn) {
      continue;
    }
    ++compared;
    moved += stands_still(now.plan.motors, robot.tracks.config()) ? 0 : 1;
    changed += (next.distances_m - now.record.frame.distances_m).cwiseAbs().maxCoeff() >= 0.01F ? 1 : 0;
    for (int i = 0; i < kSensorCount; ++i) {
      INFO("step " << k << ", sonar " << i);
      // To the centimetre the driver reports.
      CHECK(std::lround(now.plan.predicted_next_m(i) * 100.0F) == std::lround(next.distances_m(i) * 100.0F));
    }
  }
  // Most steps compared, many of them with the tracks powered (183 of 394
  // when written), and many seeing the room change: a prediction of "no
  // change" would not pass.
  CHECK(compared > kSteps * 9 / 10);
  CHECK(moved > compared * 2 / 5);
  CHECK(changed > compared / 5);
}

TEST_CASE("the oracle reads each group when it fires, under the command as the Sabertooth outputs it") {
  const World w = room(5.0);
  SimConfig config;
  config.sonar = clean();
  SimulatedCorvid sim(w, config, 1);
  REQUIRE(sim.robot().set_pose({1.2, 2.5, kPi}));  // facing the west wall, about 1 m away
  const Srf02ArrayConfig sonars;
  const StepTiming timing(kPeriodNs, sonars);
  // Two groups of 70 ms: the command 140 ms into a step; the next step's
  // groups fire 160 and 230 ms after it.
  CHECK(timing.command_ns() == 140'000'000);
  CHECK(timing.command_to_group_ns(0) == 160'000'000);
  CHECK(timing.command_to_group_ns(1) == 230'000'000);
  const OracleEngine oracle(sim.robot(), sonars, SabertoothConfig{}, kPeriodNs);
  Motion next;
  const Distances d = oracle.next_readings(sim.robot().motion(), {0.3F, 0.0F}, next);
  // 0.3 goes out as 38/127 of full power; full speed 0.4 m/s, acceleration
  // 1.0/s in 10 ms ticks: tick i moves 0.4 x 0.01 x 0.01 i until the speed
  // reaches 38/127 at tick 30. 16 ticks: 0.544 cm; 23: 1.104 cm; the next
  // command, 30 ticks on: 0.4 x 0.01 x (0.01 x (1 + ... + 29) + 38/127).
  const double speed = 38.0 / 127.0;
  CHECK(next.forward == Approx(speed).margin(1e-9));
  CHECK(next.pose.x == Approx(1.2 - 0.004 * (4.35 + speed)).margin(1e-9));
  // Sonar 0 (front, group 0) from 0.544 cm nearer, sonar 3 (back, group 1)
  // from 1.104 cm farther.
  CHECK(d(0) == reported_m(sim.robot().true_range_at({1.2 - 0.00544, 2.5, kPi}, 0), sonars));
  CHECK(d(3) == reported_m(sim.robot().true_range_at({1.2 - 0.01104, 2.5, kPi}, 3), sonars));
  // Not where the robot is at the next command (the wall 1.86 cm nearer).
  CHECK(d(0) != reported_m(sim.robot().true_range_at(next.pose, 0), sonars));
}

TEST_CASE("held actions: each action held for the steps, scored as a path") {
  // A model whose front distance follows the forward speed: every action
  // has its own outcome at each level.
  auto predict = [](const ModelInput& x) {
    ModelOutput y = ModelOutput::Zero();
    y(0) = -x(kInputSize - 2) * 3.0F + x(kInputSize - 1);
    y(4) = x(kInputSize - 2) * 2.0F;
    return y;
  };
  const detail::FunctionEngine<decltype(predict)> engine{predict};
  PlannerParams params;
  params.safety.enabled = false;
  Frame last;
  last.distances_m = Distances::Constant(1.5F);
  last.motors = {0.3F, 0.0F};
  Rng rng(1);
  const Clearance room = clearance(last.distances_m, last.status, params.safety);
  for (Goal goal : kAllGoals) {
    params.depth = 1;
    const Plan one = Planner(params).plan_engine(engine, last, last, room, goal, 0.0F, rng);
    const Plan held_one = Planner(params).plan_held(engine, last, last, room, goal, 1, 0.0F, rng);
    CHECK(held_one.action_totals == one.action_totals);
    params.depth = 3;
    const Plan tree = Planner(params).plan_engine(engine, last, last, room, goal, 0.0F, rng);
    const Plan held = Planner(params).plan_held(engine, last, last, room, goal, 3, 0.0F, rng);
    CHECK(held.leaves == 5);
    CHECK(held.passes == 15);
    for (std::size_t a = 0; a < kActionCount; ++a) {
      // The held path is one of the tree's: never better than its best.
      CHECK(held.action_totals[a] <= tree.action_totals[a] + 1e-5F);
      CHECK(held.predicted_m[a] == tree.predicted_m[a]);
    }
  }
  // Accelerating three times from 0.3 (0.6, 0.9, 1.0): the front distance
  // falls by 3 x forward each step, 10 cm units: 1.5 - 0.18, - 0.27, - 0.3.
  params.depth = 1;
  const Plan held = Planner(params).plan_held(engine, last, last, room, Goal::hold_distance, 3, 0.0F, rng);
  const auto accelerate = static_cast<std::size_t>(static_cast<int>(Action::accelerate));
  // hold distance: -|min distance - 1| per level, weights 1, 2, 3; the
  // minimum is the front sonar: 1.32, 1.05, 0.75 m.
  CHECK(held.action_totals[accelerate] == Approx(-(0.32 + 2.0 * 0.05 + 3.0 * 0.25)).margin(1e-4));
}
