// The yardsticks: the oracle that knows the world, and the survey of what
// standing still earns.
#include "sim_support.hpp"

#include "corvid/drivers/sabertooth.hpp"
#include "corvid/sim/experiment.hpp"
#include "corvid/sim/oracle.hpp"
#include "corvid/sim/robot.hpp"
#include "corvid/sim/survey.hpp"
#include "corvid/sim/world.hpp"

#include <cmath>
#include <iostream>

using namespace corvid;
using namespace corvid::sim;
using namespace corvid::test;

TEST_CASE("the oracle predicts what the simulated robot then reads") {
  const World w = room(5.0);
  SimConfig config;
  config.sonar = clean();
  SimulatedCorvid sim(w, config, 1);
  REQUIRE(sim.robot().set_pose({1.2, 2.5, kPi}));  // facing the west wall, about 1 m away
  const Srf02ArrayConfig sonars;
  const OracleEngine oracle(sim.robot(), sonars, SabertoothConfig{}, 300'000'000);
  Frame last;
  last.distances_m = reported_readings(sim.robot(), sim.robot().pose(), sonars);
  CHECK(last.distances_m(0) == Approx(1.05F).margin(0.011F));
  OracleEngine::State next;
  const ModelOutput out = oracle.outcome(oracle.context(History{last, last, last}, oracle.root()), {0.3F, 0.0F}, next);
  // Full speed 0.4 m/s, acceleration 1.0/s: the speed ramps to 0.3 (as
  // the Sabertooth outputs it, 38/127) within the step, in the simulator's
  // 10 ms ticks: about 1.86 cm towards the wall by the next command. (The
  // readings come from where each group fires: test_oracle_timing.)
  CHECK(next.pose.x == Approx(1.2 - 0.0186).margin(1e-5));
  CHECK(next.forward == Approx(38.0 / 127.0).margin(1e-9));
  CHECK(out(0) <= 0.0F);  // nearer the west wall
  CHECK(out(3) >= 0.0F);  // and farther from the east one
  // The same command on the real simulator: the prediction comes true.
  sim.serial().open();
  Sabertooth tracks(sim.serial(), SabertoothConfig{});
  REQUIRE(tracks.start().ok());
  REQUIRE(tracks.drive({0.3F, 0.0F}).ok());
  const std::int64_t start = sim.clock().now_ns();
  sim.clock().sleep_until_ns(start + 300'000'000);
  CHECK(sim.robot().pose().x == Approx(next.pose.x).margin(1e-4));
  // A change beyond 10 cm is predicted as it is (in the model's units),
  // or clamped like a model's output when asked to.
  Frame far = last;
  far.distances_m(0) = 3.0F;
  const ModelOutput exact = oracle.outcome(oracle.context(History{far, far, far}, oracle.root()), {0.0F, 0.0F}, next);
  Motion then;
  CHECK(exact(0) == Approx((oracle.next_readings(oracle.root(), {0.0F, 0.0F}, then)(0) - 3.0F) / 0.1F));
  CHECK(exact(0) < -19.0F);
  const OracleEngine clamped_oracle(sim.robot(), sonars, SabertoothConfig{}, 300'000'000, true);
  const ModelOutput clamped =
      clamped_oracle.outcome(clamped_oracle.context(History{far, far, far}, clamped_oracle.root()), {0.0F, 0.0F}, next);
  CHECK(clamped(0) == -1.0F);
}

TEST_CASE("survey: each goal's reward over standing poses within its range, the no-echo share, the untrained robot's") {
  const Distribution d = distribution({5.0, 1.0, 4.0, 2.0, 3.0, 6.0, 7.0, 8.0, 9.0, 10.0});
  CHECK(d.mean == Approx(5.5));
  CHECK(d.p10 == 1.0);
  CHECK(d.p50 == 5.0);
  CHECK(d.p90 == 9.0);
  CHECK(d.max == 10.0);
  SurveyConfig config;
  config.poses = 500;
  config.untrained_models = 1;
  config.untrained_steps = 200;
  const World w = room(5.0);
  const SurveyResult s = survey_world(w, config);
  CHECK(s.poses == 500);
  // A bare 5 m room: the hold reward of -|min d - 1| ranges up to the
  // centre (min d about 2.35: -1.35) and is best near a wall.
  const Distribution& hold = s.reward[0];
  CHECK(hold.p10 <= hold.p50);
  CHECK(hold.p50 <= hold.p90);
  CHECK(hold.max <= 0.0);
  CHECK(hold.max > -0.05);
  CHECK(hold.mean > -1.4);
  CHECK(s.no_echo_share > 0.0);
  CHECK(s.no_echo_share < 0.2);
  // Maximize distances, sum of sqrt(d): between eight readings at the
  // minimum range and eight at the SRF02's 6 m.
  const Distribution& far = s.reward[1];
  CHECK(far.p10 <= far.p50);
  CHECK(far.p50 <= far.p90);
  CHECK(far.mean > 8.0 * std::sqrt(0.15));
  CHECK(far.max <= 8.0 * std::sqrt(6.0));
  // Keep forward distance, -|d0 - 0.8| - |d7 - 0.8|: at most 0, and some
  // of 500 poses face a wall at about 0.8 m.
  const Distribution& forward = s.reward[2];
  CHECK(forward.p10 <= forward.p50);
  CHECK(forward.p50 <= forward.p90);
  CHECK(forward.max <= 0.0);
  CHECK(forward.max > -0.3);
  std::cout << "survey: hold " << hold.mean << " / " << hold.max << ", far " << far.mean << " / " << far.max
            << ", forward " << forward.mean << " / " << forward.max << ", untrained " << s.untrained_reward[0] << " "
            << s.untrained_reward[1] << " " << s.untrained_reward[2] << "\n";
  // The untrained robot's mean reward lies in each goal's range.
  CHECK(s.untrained_reward[0] <= 0.0);
  CHECK(s.untrained_reward[0] > -1.5);
  CHECK(s.untrained_reward[1] > 8.0 * std::sqrt(0.15));
  CHECK(s.untrained_reward[1] <= 8.0 * std::sqrt(6.0));
  CHECK(s.untrained_reward[2] <= 0.0);
  CHECK(s.untrained_reward[2] > -2.0 * (6.0 - 0.8));
  // Deterministic for a seed.
  CHECK(survey_world(w, config).reward[1].mean == s.reward[1].mean);
}
