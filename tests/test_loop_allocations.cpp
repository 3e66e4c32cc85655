// The loop's heap budget is zero: over healthy steps and over the start and
// the end of each fault, with the drivers' reports going through the
// daemon's report queue and the motor link brought back by a supervisor on
// another thread, as in corvidd. The counter sees every malloc, calloc,
// realloc and free of this thread, whichever library makes it.
#include "alloc_counter.hpp"
#include "step_rig.hpp"
#include "suspect_reports.hpp"

#include "corvid/drivers/i2c_bus.hpp"
#include "corvid/obstacle_memory.hpp"

#include <catch2/catch.hpp>

#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

using namespace corvid;

namespace {

struct LoopRig : test::StepRig {
  explicit LoopRig(const StepOptions& options = {}) : test::StepRig(options) {
    supervise_before_steps = false;
    for (int i = 0; i < 5; ++i) run();
    taken();
  }
  // Heap calls of this thread over `steps` steps.
  std::size_t count_over(int steps) {
    test::AllocationCounter counter;
    for (int i = 0; i < steps; ++i) run();
    return counter.count();
  }
};

}  // namespace

TEST_CASE("the allocation counter sees this thread's heap calls") {
  test::AllocationCounter counter;
  volatile std::size_t n = 100;
  std::vector<int> v(n);
  CHECK(v.data() != nullptr);
  CHECK(counter.count() >= 1);
}

TEST_CASE("the control step makes no heap call when healthy, nor when a fault starts or ends") {
  LoopRig rig;
  const std::size_t healthy = rig.count_over(50);
  CHECK(healthy == 0);

  rig.bus.chip(0x70)->nack = true;
  const std::size_t nack_start = rig.count_over(10);
  CHECK_THAT(rig.taken(), Catch::Contains("sonar 0 failed after 3 attempts") && Catch::Contains("errno"));
  rig.bus.chip(0x70)->nack = false;
  const std::size_t nack_end = rig.count_over(20);
  CHECK_THAT(rig.taken(), Catch::Contains("sonar 0 (0x70 on") && Catch::Contains("answers again (after"));

  rig.bus.set_stuck(true);
  const std::size_t bus_down = rig.count_over(10);
  CHECK(rig.step.last().halted);
  CHECK_THAT(rig.taken(), Catch::Contains("no sonar has answered"));
  rig.bus.set_stuck(false);
  const std::size_t bus_back = rig.count_over(80);
  CHECK_FALSE(rig.step.last().halted);
  CHECK_THAT(rig.taken(), Catch::Contains("sonars answering again"));

  // Unplugged: the first write fails and hands the link to the supervisor;
  // the loop then neither writes nor reopens.
  rig.serial.set_unplugged(true);
  const std::size_t serial_gone = rig.count_over(10);
  CHECK_FALSE(rig.step.last().drive_ok);
  CHECK_FALSE(rig.link.up());
  CHECK(rig.link.write_errors() == 1);
  CHECK_THAT(rig.taken(), Catch::Contains("motor driver on sim-sabertooth: write failed"));
  // The supervisor's attempts while it is gone, on their own thread.
  CHECK_FALSE(rig.supervise_elsewhere());
  const std::size_t serial_still_gone = rig.count_over(10);
  CHECK_FALSE(rig.step.last().drive_ok);
  rig.serial.set_unplugged(false);
  for (int i = 0; i < 100 && !rig.supervise_elsewhere(); ++i) rig.clock.advance_ms(100);
  REQUIRE(rig.link.up());
  const std::size_t serial_back = rig.count_over(40);
  CHECK(rig.step.last().drive_ok);
  CHECK(rig.link.connections() == 2);

  // The figures of the report: heap calls per phase.
  WARN("heap calls: healthy 50 steps " << healthy << "; sonar NACK start " << nack_start << ", end " << nack_end
                                       << "; bus down " << bus_down << ", back " << bus_back << "; serial unplugged "
                                       << serial_gone << ", still gone " << serial_still_gone << ", replugged "
                                       << serial_back);
  CHECK(nack_start == 0);
  CHECK(nack_end == 0);
  CHECK(bus_down == 0);
  CHECK(bus_back == 0);
  CHECK(serial_gone == 0);
  CHECK(serial_still_gone == 0);
  CHECK(serial_back == 0);
}

TEST_CASE("the control step with a three-member ensemble and a spread penalty makes no heap call") {
  LoopRig rig;
  Rng init(21);
  rig.ensemble = ForwardEnsemble(rig.model);
  rig.ensemble.add(ForwardModel::random(8, init));
  rig.ensemble.add(ForwardModel::random(8, init));
  PlannerParams risk;
  risk.spread_penalty = 1.0F;
  REQUIRE(rig.step.set_planner(risk));
  for (int i = 0; i < 3; ++i) rig.run();  // the first steps on it build no history
  const std::size_t calls = rig.count_over(50);
  CHECK(calls == 0);
  // It planned on the ensemble: three members disagree, one model does not.
  const Plan& plan = rig.step.last().plan;
  CHECK(plan.spread_m[0] > 0.0F);
  CHECK_FALSE(plan.model_failed);
}

TEST_CASE("taking a reload's settings at a step boundary makes no heap call") {
  // What Daemon::take_settings does in the loop: the planner's and the
  // Sabertooth's new values, then steps under them.
  LoopRig rig;
  PlannerParams next;
  next.depth = 1;
  next.safety.stop_margin_m = 0.4F;
  next.safety.no_echo_hold_s = 1.0F;
  next.actions.forward_acceleration = 0.5F;
  std::size_t calls = 0;
  {
    test::AllocationCounter counter;
    CHECK(rig.step.set_planner(next));
    StepOptions options;
    options.exploration.kind = ExplorationKind::babble;
    options.fault_detection.enabled = true;
    rig.step.set_options(options);
    CHECK(rig.link.set_power_limits(0.05F, 0.3F));
    calls = counter.count();
  }
  CHECK(calls == 0);
  CHECK(rig.count_over(10) == 0);
  CHECK(rig.step.planner().params().depth == 1);
  CHECK(rig.step.explorer().params().kind == ExplorationKind::babble);
  CHECK(rig.step.fault_monitor().params().enabled);
  CHECK(rig.link.max_power() == 0.3F);
  // Out-of-range values are refused and change nothing, without the
  // Planner's constructor (which throws) ever seeing them.
  next.depth = kMaxPlanDepth + 1;
  CHECK_FALSE(rig.step.set_planner(next));
  CHECK(rig.step.planner().params().depth == 1);
  next.depth = 2;
  for (float bad : {-0.5F, std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    next.spread_penalty = bad;
    std::size_t refused_calls = 0;
    {
      test::AllocationCounter counter;
      CHECK_FALSE(rig.step.set_planner(next));
      refused_calls = counter.count();
    }
    CHECK(refused_calls == 0);
    CHECK(rig.step.planner().params().depth == 1);
  }
  next.spread_penalty = 0.0F;
  next.level_weights[1] = -1.0F;
  CHECK_FALSE(rig.step.set_planner(next));
  next.level_weights[1] = 2.0F;
  // So are what the Planner's constructor would throw for: the loop never
  // gets to construct one with them.
  next.depth = 2;
  next.level_weights[3] = -1.0F;
  CHECK_THROWS_AS(Planner(next), std::invalid_argument);
  CHECK_FALSE(rig.step.set_planner(next));
  next.level_weights[3] = 4.0F;
  next.spread_penalty = std::numeric_limits<float>::quiet_NaN();
  CHECK_THROWS_AS(Planner(next), std::invalid_argument);
  CHECK_FALSE(rig.step.set_planner(next));
  CHECK(rig.step.planner().params().depth == 1);
  CHECK_FALSE(rig.link.set_power_limits(0.05F, 1.5F));
  CHECK(rig.link.max_power() == 0.3F);
}

TEST_CASE("reopening a Linux I2C bus, which the loop does when no sonar answers, makes no heap call") {
  // Both failure paths a loop can meet: the device node gone (open fails),
  // and a node that is no I2C adapter (I2C_FUNCS fails).
  for (const char* path : {"/dev/i2c-corvid-does-not-exist", "/dev/null"}) {
    INFO(path);
    LinuxI2cBus bus(path);
    test::AllocationCounter counter;
    const I2cResult r = bus.reopen();
    const std::size_t calls = counter.count();
    CHECK_FALSE(r.ok());
    CHECK(calls == 0);
  }
}

TEST_CASE("with fault detection and progress exploration on, steps and a suspicion's start and end make no heap call") {
  StepOptions options;
  options.fault_detection.enabled = true;
  options.fault_detection.warmup_steps = 20;
  options.exploration.kind = ExplorationKind::progress;
  LoopRig rig(options);
  const test::KnowsTheRoom truth(rig.model);
  rig.source = &truth;
  SuspectReports suspects(rig.reports.sink());
  bool started = false, ended = false;
  std::size_t calls = 0;
  {
    test::AllocationCounter counter;
    for (int s = 0; s < 400; ++s) {
      // 40 cm long from step 50 to 150: suspect, then cleared.
      if (s == 50) rig.bus.chip(0x72)->offset_cm = 40.0;
      if (s == 150) rig.bus.chip(0x72)->offset_cm = 0.0;
      rig.run();
      suspects.update(rig.step.fault_monitor());
      started = started || suspects.mask() != 0;
      ended = ended || (started && suspects.mask() == 0);
    }
    calls = counter.count();
  }
  CHECK(started);
  CHECK(ended);
  CHECK(calls == 0);
  CHECK_THAT(rig.taken(), Catch::Contains("sonar 2 suspect:") && Catch::Contains("sonar 2 no longer suspect"));
}

TEST_CASE("the memory makes no heap call, full or not") {
  SafetyParams p;
  p.memory_points = 32;  // soon full: the farthest gives way
  ObstacleMemory m;
  Frame f;
  f.distances_m = Distances::Constant(0.8F);
  m.update(f, {}, 0.0F, p);
  test::AllocationCounter counter;
  // Turning on the spot in a round room: each echo's points land between
  // the last ones, which no sonar hears past.
  for (int step = 0; step < 100; ++step) {
    m.update(f, {0.0F, 0.5F}, 0.3F, p);
    (void)m.limit({3.0F, 3.0F}, p);
  }
  CHECK(counter.count() == 0);
  CHECK(m.size() == p.memory_points);  // it did fill up
}
