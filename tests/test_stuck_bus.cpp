// A bus held low on the Overo: omap-i2c blocks each transfer a fixed second
// (kOmapI2cTimeoutMs) whatever I2C_TIMEOUT asks and then says EBUSY, so the
// sonar array gives up a cycle at its first held or slow transfer and
// probes once a cycle until the bus answers in time; the step stays near
// one second and systemd's watchdog stays fed.
#include "daemon_harness.hpp"
#include "robot_backend.hpp"
#include "sabertooth_golden.hpp"
#include "step_rig.hpp"
#include "test_support.hpp"

#include "corvid/drivers/srf02.hpp"
#include "corvid/sim/fake_srf02_bus.hpp"

#include <spdlog/sinks/null_sink.h>
#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <optional>

using namespace corvid;
using corvid::test::StepRig;

namespace {

constexpr std::int64_t kMs = 1'000'000;

bool moving(const MotorState& m) {
  return m.forward != 0.0F || m.turn != 0.0F;
}

// The sonars alone, on the fake with omap-i2c's fixed block.
struct ArrayRig {
  ManualClock clock;
  sim::FakeSrf02Bus bus{clock};
  Srf02Array array;
  explicit ArrayRig(int block_ms)
      : array(
            [&]() -> I2cBus& {
              for (int i = 0; i < kSensorCount; ++i) bus.add(static_cast<std::uint8_t>(0x70 + i), 100.0);
              return bus;
            }(),
            Srf02ArrayConfig{}) {
    // Asks for 10 ms; the adapter ignores it.
    bus.set_adapter_timeout(&clock, 10);
    bus.set_fixed_adapter_block(&clock, block_ms);
  }
  // One cycle; the transfers it made.
  std::size_t cycle() {
    bus.clear_transfers();
    for (std::size_t g = 0; g < array.group_count(); ++g) {
      array.fire_group(g);
      clock.advance_ms(srf02::kDefaultRangingMs);
      array.collect_group(g);
    }
    array.end_cycle();
    return bus.transfers().size();
  }
};

}  // namespace

TEST_CASE(
    "the fake's omap-i2c block ignores the adapter timeout asked for and ends in EBUSY, as the mainline driver's") {
  ArrayRig rig(250);
  rig.bus.set_stuck(true);
  const std::int64_t before = rig.clock.now_ns();
  std::uint8_t command[2] = {srf02::kCommandRegister, srf02::kRangeCentimetres};
  const I2cResult r = rig.bus.write(0x70, command, 2);
  CHECK(r.error == EBUSY);
  CHECK(r.elapsed_ns == 250 * kMs);
  CHECK(rig.clock.now_ns() - before == 250 * kMs);
  STATIC_REQUIRE(kOmapI2cTimeoutMs == 1000);
}

TEST_CASE("a held bus ends the cycle's transfers whether the adapter says EBUSY or ETIMEDOUT") {
  for (const int error : {EBUSY, ETIMEDOUT}) {
    INFO("errno " << error);
    ArrayRig rig(50);
    rig.bus.set_fixed_adapter_block(&rig.clock, 50, error);
    CHECK(rig.cycle() == 16);
    rig.bus.set_stuck(true);
    CHECK(rig.cycle() == 1);
    CHECK(rig.array.bus_stuck());
    CHECK(rig.array.bus_timeouts() == 1);
  }
}

TEST_CASE("a transfer that succeeds but takes longer than the bound ends the cycle and marks the bus suspect") {
  ArrayRig rig(50);
  // Under the bound: every sonar read as usual.
  rig.bus.set_slow_transfers(&rig.clock, static_cast<int>(kSlowI2cTransferNs / kMs) - 10);
  CHECK(rig.cycle() == 16);
  CHECK_FALSE(rig.array.bus_stuck());
  // Over it: the first trigger went through, late; nothing else is tried.
  rig.bus.set_slow_transfers(&rig.clock, static_cast<int>(kSlowI2cTransferNs / kMs) + 10);
  CHECK(rig.cycle() == 1);
  CHECK(rig.array.bus_stuck());
  CHECK(rig.array.bus_timeouts() == 1);
  // Still slow: one probe a cycle. In time again: the same cycle reads all.
  CHECK(rig.cycle() == 1);
  rig.bus.set_slow_transfers(&rig.clock, 0);
  CHECK(rig.cycle() == 1 + 16);
  CHECK_FALSE(rig.array.bus_stuck());
}

TEST_CASE("a timed-out transfer ends the cycle's transfers; a held bus is probed once a cycle until it answers") {
  ArrayRig rig(50);
  CHECK(rig.cycle() == 16);  // eight triggers, eight reads
  rig.bus.set_stuck(true);
  // The first trigger times out; nothing else is tried.
  CHECK(rig.cycle() == 1);
  CHECK(rig.array.bus_stuck());
  for (int p = 0; p < kSensorCount; ++p) CHECK(rig.array.reading(p).status == SensorStatus::bus_error);
  // Held: one probe a cycle, through the bus-down report and the reopens.
  for (int i = 0; i < 10; ++i) CHECK(rig.cycle() == 1);
  CHECK(rig.array.bus_down());
  CHECK(rig.array.bus_timeouts() == 11);
  rig.bus.set_stuck(false);
  // The probe answers and the same cycle reads every sonar.
  CHECK(rig.cycle() == 1 + 16);
  CHECK_FALSE(rig.array.bus_stuck());
  CHECK_FALSE(rig.array.bus_down());
  for (int p = 0; p < kSensorCount; ++p) CHECK(rig.array.reading(p).status == SensorStatus::ok);
}

TEST_CASE("start-up probing stops at the first timeout") {
  ArrayRig rig(50);
  rig.bus.set_stuck(true);
  const auto found = rig.array.probe();
  CHECK(rig.bus.transfers().size() == 1);
  CHECK(std::none_of(found.begin(), found.end(), [](const ProbeResult& r) { return r.answered; }));
  CHECK(rig.array.bus_stuck());
}

// The bus as DeviceStack sees it, noting what the Sabertooth had been sent
// when the first transfer began.
class StartOrderBus final : public I2cBus {
 public:
  StartOrderBus(I2cBus& bus, const test::RecordingPort& port) : bus_(bus), port_(port) {}
  I2cResult write(std::uint8_t a, const std::uint8_t* d, std::size_t n) override { return note(bus_.write(a, d, n)); }
  I2cResult read(std::uint8_t a, std::uint8_t* d, std::size_t n) override { return note(bus_.read(a, d, n)); }
  I2cResult write_read(std::uint8_t a, const std::uint8_t* t, std::size_t tn, std::uint8_t* r,
                       std::size_t rn) override {
    return note(bus_.write_read(a, t, tn, r, rn));
  }
  I2cResult reopen() override { return bus_.reopen(); }
  const std::string& name() const override { return bus_.name(); }
  // The port's bytes when the first transfer started; nullopt before one.
  std::optional<test::Bytes> sent_before_first;

 private:
  I2cResult note(I2cResult r) {
    if (!sent_before_first) sent_before_first = port_.bytes;
    return r;
  }
  I2cBus& bus_;
  const test::RecordingPort& port_;
};

TEST_CASE("start-up stops the tracks before its first transfer on a held bus") {
  ManualClock clock;
  sim::FakeSrf02Bus fake{clock};
  for (int i = 0; i < kSensorCount; ++i) fake.add(static_cast<std::uint8_t>(0x70 + i), 100.0);
  fake.set_fixed_adapter_block(&clock);
  fake.set_stuck(true);
  test::RecordingPort port;
  StartOrderBus bus(fake, port);
  const auto config = parse_config(test::shipped_config(), "shipped");
  REQUIRE(config);
  auto log = std::make_shared<spdlog::logger>("start_order", std::make_shared<spdlog::sinks::null_sink_mt>());
  DeviceStack devices(
      bus, port, *config, [](Severity, const char*) {}, [](Severity, const char*) {}, log);
  const std::int64_t before_ns = clock.now_ns();
  devices.start(clock.now_ms());
  REQUIRE(bus.sent_before_first);
  // The link's start-up (its serial timeout), then the stop, all written
  // before the probe met the held bus.
  const test::Bytes expected = [] {
    test::Bytes b = test::expect("serial_timeout_1s");
    const test::Bytes stop = test::expect("stop");
    b.insert(b.end(), stop.begin(), stop.end());
    return b;
  }();
  CHECK(*bus.sent_before_first == expected);
  // The probe gave up at its first held transfer: one second, not eight.
  CHECK(fake.transfers().size() == 1);
  CHECK(clock.now_ns() - before_ns == kOmapI2cTimeoutMs * kMs);
}

TEST_CASE("with omap-i2c's real one-second block the longest step stays under the watchdog's interval") {
  StepRig rig;
  rig.bus.set_fixed_adapter_block(&rig.clock);  // kOmapI2cTimeoutMs
  for (int i = 0; i < 20 && !moving(rig.step.last().plan.motors); ++i) rig.run();
  REQUIRE(moving(rig.step.last().plan.motors));
  rig.bus.set_stuck(true);
  std::int64_t longest_ns = 0;
  for (int i = 0; i < 30; ++i) {
    const StepResult& r = rig.run();
    longest_ns = std::max(longest_ns, r.finished_ns - r.started_ns);
    CHECK(r.halted);
    CHECK_FALSE(moving(r.plan.motors));
    // The tracks themselves: what the simulated Sabertooth outputs.
    CHECK(rig.serial.motor1() == 0.0F);
    CHECK(rig.serial.motor2() == 0.0F);
  }
  // One blocked transfer and the two ranging waits; not eight seconds.
  CHECK(longest_ns >= kOmapI2cTimeoutMs * kMs);
  CHECK(longest_ns <= (kOmapI2cTimeoutMs + 2 * srf02::kDefaultRangingMs + 10) * kMs);
  WARN("longest step on a held bus with omap-i2c's 1 s block: " << longest_ns / 1000 << " us");
  rig.bus.set_stuck(false);
  for (int i = 0; i < 5; ++i) rig.run();
  CHECK_FALSE(rig.step.last().halted);
}

TEST_CASE("corvidd on a held bus with omap-i2c's one-second block keeps systemd's watchdog fed, tracks stopped") {
  using namespace corvid::test;
  const auto dir = scratch_dir("stuck_bus_watchdog");
  // WatchdogSec=5 as the unit sets it; real time, so the block is a real second.
  SimDaemon d(dir, replace(shipped_config(), "mode = \"curriculum\"", "mode = \"explore\""), {"--omap-i2c"},
              {"WATCHDOG_USEC=5000000"}, "1");
  d.status_when([](const json& j) { return j["devices"]["simulated_robot"]["motor_outputs"][0] != 0.0; });
  REQUIRE(d.ask(R"({"request":"fault","device":"bus","fault":"stuck"})")["ok"] == true);
  const auto stuck_at = std::chrono::steady_clock::now();
  // Eight seconds held: unbounded, the first stuck step alone would take
  // eight of omap-i2c's seconds and systemd would kill the daemon at five.
  const auto until = stuck_at + std::chrono::seconds(8);
  d.notify.messages.clear();
  while (std::chrono::steady_clock::now() < until) {
    d.notify.wait_for("\n-never-",
                      std::chrono::duration_cast<std::chrono::milliseconds>(until - std::chrono::steady_clock::now()));
  }
  auto last = stuck_at;
  std::chrono::steady_clock::duration longest_gap{};
  int feeds = 0;
  for (const auto& m : d.notify.messages) {
    if (m.text.find("WATCHDOG=1") == std::string::npos) continue;
    longest_gap = std::max(longest_gap, m.at - last);
    last = m.at;
    ++feeds;
  }
  longest_gap = std::max(longest_gap, until - last);
  const json s = d.status();
  REQUIRE(s["ok"] == true);
  CHECK(s["last_step"]["halted"] == true);
  CHECK(s["devices"]["simulated_robot"]["motor_outputs"][0] == 0.0);
  CHECK(s["devices"]["simulated_robot"]["motor_outputs"][1] == 0.0);
  CHECK(feeds >= 2);
  CHECK(longest_gap < std::chrono::seconds(5));
  const auto longest_step_us = s["loop"]["duration_us"]["max"].get<std::int64_t>();
  CHECK(longest_step_us <= (kOmapI2cTimeoutMs + 2 * srf02::kDefaultRangingMs + 50) * 1000);
  WARN("held bus, omap-i2c block: longest step "
       << longest_step_us << " us; " << feeds << " watchdog feeds in 8 s, longest gap "
       << std::chrono::duration_cast<std::chrono::milliseconds>(longest_gap).count() << " ms (WatchdogSec=5)");
  CHECK(d.stop() == 0);
}
