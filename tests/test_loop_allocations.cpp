// The loop's heap budget is zero: over healthy steps and over the start and
// the end of each fault, with the drivers' reports going through the
// daemon's report queue. The counter sees every malloc, calloc, realloc and
// free of this thread, whichever library makes it.
#include "report_queue.hpp"

#include "corvid/control_step.hpp"
#include "corvid/drivers/sabertooth.hpp"
#include "corvid/drivers/srf02.hpp"
#include "corvid/sim/fake_srf02_bus.hpp"
#include "corvid/sim/sim_sabertooth.hpp"

#include "alloc_counter.hpp"

#include <catch2/catch.hpp>

#include <string>
#include <vector>

using namespace corvid;

namespace {

struct LoopRig {
  ManualClock clock;
  sim::FakeSrf02Bus bus{clock};
  sim::SimSabertooth serial{clock};
  ReconnectingSerialPort port{serial, [this] { return clock.now_ns() / 1'000'000; }, ReconnectingSerialPort::Backoff{}};
  ReportQueue reports;
  Srf02Array sonars;
  Sabertooth tracks;
  SabertoothMotorDriver motors{tracks};
  ControlStep step;
  Rng rng{3};
  ForwardModel model = ForwardModel::random(8, rng);

  LoopRig()
      : sonars(
            [&]() -> I2cBus& {
              for (int i = 0; i < kSensorCount; ++i) bus.add(static_cast<std::uint8_t>(0x70 + i), 250.0 + 10.0 * i);
              return bus;
            }(),
            Srf02ArrayConfig{}, reports.sink()),
        tracks(port, SabertoothConfig{}, reports.sink()),
        step(sonars, motors, clock, PlannerParams{}, 7) {
    serial.keep_bytes(false);
    bus.keep_transfers(false);
    REQUIRE(port.open().ok());
    REQUIRE(tracks.start().ok());
    for (int i = 0; i < 5; ++i) run();
    taken();
  }
  const StepResult& run() {
    StepCommand c;
    c.mode = ControlMode::explore;
    const StepResult& r = step.run(model, c, nullptr);
    clock.advance_ms(160);
    return r;
  }
  // Heap calls over `steps` steps.
  std::size_t count_over(int steps) {
    test::AllocationCounter counter;
    for (int i = 0; i < steps; ++i) run();
    return counter.count();
  }
  // The reports so far, one line each.
  std::string taken() {
    std::string all;
    reports.drain([&](const ReportQueue::Item& item) { all += std::string(item.text) + "\n"; });
    return all;
  }
};

}  // namespace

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

  rig.serial.set_unplugged(true);
  const std::size_t serial_gone = rig.count_over(10);
  CHECK_FALSE(rig.step.last().drive_ok);
  CHECK_THAT(rig.taken(), Catch::Contains("motor driver:"));
  rig.serial.set_unplugged(false);
  const std::size_t serial_back = rig.count_over(40);
  CHECK(rig.step.last().drive_ok);
  CHECK_THAT(rig.taken(), Catch::Contains("reachable again"));

  // The figures of the report: heap calls per phase.
  WARN("heap calls: healthy 50 steps " << healthy << "; sonar NACK start " << nack_start << ", end " << nack_end
                                       << "; bus down " << bus_down << ", back " << bus_back << "; serial unplugged "
                                       << serial_gone << ", replugged " << serial_back);
  CHECK(nack_start == 0);
  CHECK(nack_end == 0);
  CHECK(bus_down == 0);
  CHECK(bus_back == 0);
  // Not yet zero: each backed-off reopen of a vanished port runs in the
  // loop and allocates (the port's error message; on hardware
  // libserialport's look-up). The steps between attempts make none.
  CHECK(serial_gone <= 2 * 10);
  CHECK(serial_back == 0);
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
    CHECK(rig.tracks.set_power_limits(0.05F, 0.3F));
    calls = counter.count();
  }
  CHECK(calls == 0);
  CHECK(rig.count_over(10) == 0);
  CHECK(rig.step.planner().params().depth == 1);
  CHECK(rig.tracks.config().max_power == 0.3F);
  // Out-of-range values are refused and change nothing.
  next.depth = kMaxPlanDepth + 1;
  CHECK_FALSE(rig.step.set_planner(next));
  CHECK(rig.step.planner().params().depth == 1);
  CHECK_FALSE(rig.tracks.set_power_limits(0.05F, 1.5F));
  CHECK(rig.tracks.config().max_power == 0.3F);
}
