#include "corvid/drivers/srf02.hpp"

#include "corvid/sim/fake_srf02_bus.hpp"

#include <catch2/catch.hpp>

#include <vector>

using namespace corvid;
using corvid::sim::FakeSrf02Bus;
using corvid::sim::I2cTransfer;

namespace {

struct Rig {
  ManualClock clock;
  FakeSrf02Bus bus{clock};
  std::vector<std::string> messages;
  Srf02Array array;

  explicit Rig(Srf02ArrayConfig config = {})
      : array(
            [&]() -> I2cBus& {
              for (int i = 0; i < kSensorCount; ++i) bus.add(static_cast<std::uint8_t>(0x70 + i), 100.0 + 10.0 * i);
              return bus;
            }(),
            config, [this](Severity, const std::string& m) { messages.push_back(m); }) {}

  // One cycle as the loop runs it: each group fired, waited on, collected.
  void cycle(int wait_ms = srf02::kDefaultRangingMs) {
    for (std::size_t g = 0; g < array.group_count(); ++g) {
      array.fire_group(g);
      clock.advance_ms(wait_ms);
      array.collect_group(g);
    }
    array.end_cycle();
    clock.advance_ms(300 - 2 * wait_ms);
  }
};

}  // namespace

TEST_CASE("ranging puts the datasheet's bytes on the bus, group by group") {
  Rig rig;
  rig.array.fire_group(0);
  REQUIRE(rig.bus.transfers().size() == 4);
  for (std::size_t i = 0; i < 4; ++i) {
    const I2cTransfer& t = rig.bus.transfers()[i];
    CHECK(t.kind == I2cTransfer::Kind::write);
    CHECK(t.address == 0x70 + 2 * i);
    CHECK(t.tx == std::vector<std::uint8_t>{0x00, 0x51});
  }
  rig.bus.clear_transfers();
  rig.clock.advance_ms(70);
  rig.array.collect_group(0);
  REQUIRE(rig.bus.transfers().size() == 4);
  for (const I2cTransfer& t : rig.bus.transfers()) {
    CHECK(t.kind == I2cTransfer::Kind::write_read);
    CHECK(t.tx == std::vector<std::uint8_t>{0x02});
    CHECK(t.rx_size == 2);
    CHECK(t.error == 0);
  }
  CHECK(rig.bus.violations().empty());
}

TEST_CASE("a full cycle reads all eight sonars, big-endian, within one step") {
  Rig rig;
  rig.bus.chip(0x73)->range_cm = 300.0;  // 0x012C
  rig.cycle();
  Frame frame;
  rig.array.fill_frame(frame);
  for (int i = 0; i < kSensorCount; ++i) {
    INFO("sensor " << i);
    CHECK(frame.status[static_cast<std::size_t>(i)] == SensorStatus::ok);
  }
  CHECK(frame.distances_m(0) == Approx(1.00F));
  CHECK(frame.distances_m(3) == Approx(3.00F));
  CHECK(frame.distances_m(7) == Approx(1.70F));
  // Two groups of 70 ms: 140 ms of the 300 ms step, and no two neighbours
  // (whose cones overlap) ranging at the same time.
  const auto& t = rig.bus.transfers();
  for (const auto& a : t) {
    for (const auto& b : t) {
      if (a.tx != std::vector<std::uint8_t>{0x00, 0x51} || b.tx != a.tx || a.address == b.address) continue;
      const int pa = a.address - 0x70, pb = b.address - 0x70;
      const bool neighbours = (pa - pb + 8) % 8 == 1 || (pb - pa + 8) % 8 == 1;
      if (neighbours) CHECK(std::llabs(a.time_ns - b.time_ns) >= FakeSrf02Bus::kRangingNs);
    }
  }
  CHECK(rig.bus.violations().empty());
}

TEST_CASE("reading before the ranging time is busy, not a value") {
  SECTION("the chip NACKs while ranging") {
    Rig rig;
    rig.array.fire_group(0);
    rig.clock.advance_ms(30);
    rig.array.collect_group(0);
    CHECK(rig.array.reading(0).status == SensorStatus::stale);
  }
  SECTION("the chip answers 0xFF while ranging") {
    Rig rig;
    rig.bus.set_busy_behaviour(FakeSrf02Bus::Busy::ones);
    rig.array.fire_group(0);
    rig.clock.advance_ms(30);
    rig.array.collect_group(0);
    CHECK(rig.array.reading(0).status == SensorStatus::stale);
    rig.array.fire_group(0);  // the chip is still busy: the trigger is NACKed
    rig.clock.advance_ms(70);
    rig.array.fire_group(0);
    rig.clock.advance_ms(70);
    rig.array.collect_group(0);
    CHECK(rig.array.reading(0).status == SensorStatus::ok);
    CHECK(rig.array.reading(0).distance_m == Approx(1.0F));
  }
}

TEST_CASE("no echo and below-minimum readings carry their status") {
  Rig rig;
  rig.bus.chip(0x70)->range_cm.reset();  // nothing within 6 m
  rig.bus.chip(0x71)->range_cm = 8.0;    // inside the ringing time
  rig.bus.chip(0x72)->range_cm = 650.0;  // beyond range
  rig.bus.chip(0x73)->no_echo = true;
  // A unit that answers an echo inside its minimum with 17-18 cm: a valid
  // reading, farther than the obstacle (issue 36's envelope).
  rig.bus.chip(0x75)->range_cm = 8.0;
  rig.bus.chip(0x75)->inside_minimum_cm = 17.5;
  rig.bus.chip(0x76)->range_cm = 40.0;
  rig.bus.chip(0x76)->inside_minimum_cm = 17.5;
  rig.cycle();
  CHECK(rig.array.reading(0).status == SensorStatus::no_echo);
  CHECK(rig.array.reading(0).distance_m == Approx(6.0F));
  CHECK(rig.array.reading(1).status == SensorStatus::below_minimum);
  CHECK(rig.array.reading(1).distance_m == Approx(0.16F));
  CHECK(rig.array.reading(2).status == SensorStatus::no_echo);
  CHECK(rig.array.reading(3).status == SensorStatus::no_echo);
  CHECK(rig.array.reading(4).status == SensorStatus::ok);
  CHECK(rig.array.reading(5).status == SensorStatus::ok);
  CHECK(rig.array.reading(5).distance_m == Approx(0.18F));
  CHECK(rig.array.reading(6).distance_m == Approx(0.40F));
}

TEST_CASE("consecutive failures mark a sonar failed; it is re-probed and comes back by itself") {
  Srf02ArrayConfig config;
  config.reprobe_every_cycles = 5;
  Rig rig(config);
  rig.cycle();
  rig.bus.chip(0x72)->nack = true;
  rig.cycle();
  CHECK(rig.array.reading(2).status == SensorStatus::stale);
  rig.cycle();
  CHECK(rig.array.reading(2).status == SensorStatus::stale);
  rig.cycle();
  CHECK(rig.array.reading(2).status == SensorStatus::failed);
  REQUIRE(rig.messages.size() == 1);
  CHECK_THAT(rig.messages[0], Catch::Contains("sonar 2 failed after 3 attempts"));
  CHECK_THAT(rig.messages[0], Catch::Contains("0x72"));

  // While failed it is only asked every 5 cycles.
  rig.bus.clear_transfers();
  for (int i = 0; i < 10; ++i) rig.cycle();
  int triggers = 0;
  for (const auto& t : rig.bus.transfers()) triggers += t.address == 0x72 ? 1 : 0;
  CHECK(triggers == 2);
  CHECK(rig.messages.size() == 1);  // reported once, not every cycle
  // The neighbours are unaffected.
  CHECK(rig.array.reading(1).status == SensorStatus::ok);

  rig.bus.chip(0x72)->nack = false;
  for (int i = 0; i < 6; ++i) rig.cycle();
  CHECK(rig.array.reading(2).status == SensorStatus::ok);
  REQUIRE(rig.messages.size() == 2);
  CHECK_THAT(rig.messages[1], Catch::Contains("sonar 2") && Catch::Contains("answers again"));
}

TEST_CASE("a sonar that disappears and comes back") {
  Rig rig;
  rig.bus.chip(0x75)->present = false;
  for (int i = 0; i < 4; ++i) rig.cycle();
  CHECK(rig.array.reading(5).status == SensorStatus::failed);
  rig.bus.chip(0x75)->present = true;
  for (int i = 0; i < 11; ++i) rig.cycle();
  CHECK(rig.array.reading(5).status == SensorStatus::ok);
}

TEST_CASE("a stuck bus is reported once and reopened with backoff, and recovers") {
  Rig rig;
  rig.cycle();
  rig.bus.set_stuck(true);
  for (int i = 0; i < 2; ++i) rig.cycle();
  CHECK(rig.bus.reopens() == 0);
  CHECK(rig.array.reading(0).status == SensorStatus::bus_error);
  rig.cycle();  // third failing cycle: reopen
  CHECK(rig.array.bus_down());
  CHECK(rig.bus.reopens() == 1);
  // Reopens at failing cycles 3, 5, 8, 13, 22: waits of 1, 2, 4, 8 cycles.
  std::vector<int> reopened_at{3};
  for (int i = 4; i <= 22; ++i) {
    const int before = rig.bus.reopens();
    rig.cycle();
    if (rig.bus.reopens() > before) reopened_at.push_back(i);
  }
  CHECK(reopened_at == std::vector<int>{3, 5, 8, 13, 22});
  int bus_messages = 0;
  for (const auto& m : rig.messages) bus_messages += m.find("no sonar has answered") != std::string::npos ? 1 : 0;
  CHECK(bus_messages == 1);
  rig.bus.set_stuck(false);
  for (int i = 0; i < 10; ++i) rig.cycle();
  CHECK_FALSE(rig.array.bus_down());
  Frame frame;
  rig.array.fill_frame(frame);
  for (int i = 0; i < kSensorCount; ++i) CHECK(frame.status[static_cast<std::size_t>(i)] == SensorStatus::ok);
}

TEST_CASE("probing reports which positions answer") {
  Rig rig;
  rig.bus.chip(0x74)->present = false;
  rig.bus.chip(0x71)->revision = 9;
  const auto probe = rig.array.probe();
  REQUIRE(probe.size() == 8);
  CHECK(probe[1].answered);
  CHECK(probe[1].revision == 9);
  CHECK_FALSE(probe[4].answered);
  CHECK(probe[4].address == 0x74);
}

TEST_CASE("the address change sequence re-addresses one chip") {
  ManualClock clock;
  FakeSrf02Bus bus(clock);
  bus.add(0x70);
  Srf02 sonar(bus, 0x70);
  REQUIRE(sonar.change_address(0x7A).ok());
  CHECK(bus.chip(0x7A) != nullptr);
  CHECK(bus.chip(0x70) == nullptr);
  std::vector<std::vector<std::uint8_t>> writes;
  for (const auto& t : bus.transfers()) writes.push_back(t.tx);
  CHECK(writes == std::vector<std::vector<std::uint8_t>>{{0, 0xA0}, {0, 0xAA}, {0, 0xA5}, {0, 0xF4}});
  CHECK(bus.violations().empty());
}

TEST_CASE("the fake is strict: unknown commands, registers and lengths are violations") {
  ManualClock clock;
  FakeSrf02Bus bus(clock);
  bus.add(0x70);
  const std::uint8_t unknown[2] = {0x00, 0x99};
  CHECK(bus.write(0x70, unknown, 2).error == EINVAL);
  const std::uint8_t readonly[2] = {0x02, 0x10};
  CHECK(bus.write(0x70, readonly, 2).error == EINVAL);
  const std::uint8_t longer[3] = {0x00, 0x51, 0x00};
  CHECK(bus.write(0x70, longer, 3).error == EINVAL);
  std::uint8_t rx[8];
  const std::uint8_t reg = 4;
  CHECK(bus.write_read(0x70, &reg, 1, rx, 3).error == EINVAL);  // past register 5
  CHECK(bus.violations().size() == 4);
  CHECK(bus.write(0x71, unknown, 2).error == ENXIO);  // nobody there
}

TEST_CASE("addresses parse in 7-bit and 8-bit notation") {
  bool eight = false;
  CHECK(parse_srf02_address("0x70", &eight) == 0x70);
  CHECK_FALSE(eight);
  CHECK(parse_srf02_address("0xE0", &eight) == 0x70);
  CHECK(eight);
  CHECK(parse_srf02_address("0xfe", &eight) == 0x7F);
  CHECK(parse_srf02_address("113") == 0x71);
  CHECK_FALSE(parse_srf02_address("0xE1"));
  CHECK_FALSE(parse_srf02_address("0x6f"));
  CHECK_FALSE(parse_srf02_address("sonar"));
}

TEST_CASE("array configuration is validated") {
  Srf02ArrayConfig c;
  CHECK(validate(c).empty());
  c.addresses[3] = 0x70;
  CHECK_THAT(validate(c), Catch::Contains("share address 0x70"));
  c = {};
  c.groups = {{0, 1, 2, 3}, {4, 5, 6}};
  CHECK_THAT(validate(c), Catch::Contains("sensor 7 is in no firing group"));
  c = {};
  c.ranging_ms = 40;
  CHECK_THAT(validate(c), Catch::Contains("below the 65 ms"));
}

TEST_CASE("LinuxI2cBus reports paths that are not I2C buses clearly") {
  LinuxI2cBus missing("/dev/i2c-does-not-exist");
  CHECK_THAT(missing.open(), Catch::Contains("/dev/i2c-does-not-exist") && Catch::Contains("no such bus"));
  CHECK_FALSE(missing.is_open());
  std::uint8_t b[2] = {0, 0x51};
  CHECK(missing.write(0x70, b, 2).error == EBADF);
  LinuxI2cBus not_i2c("/dev/null");
  CHECK_THAT(not_i2c.open(), Catch::Contains("/dev/null: not an I2C adapter"));
  CHECK_THAT(describe_i2c_error("/dev/i2c-3", 0x70, EREMOTEIO),
             Catch::Contains("/dev/i2c-3: address 0x70: Remote I/O error (errno 121)"));
}
