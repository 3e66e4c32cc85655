#include "corvid/drivers/sabertooth.hpp"
#include "corvid/drivers/sabertooth_link.hpp"

#include "corvid/sim/sim_sabertooth.hpp"
#include "sabertooth_golden.hpp"
#include "test_paths.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <limits>

using namespace corvid;
using corvid::sim::SimSabertooth;

using corvid::test::Bytes;
using corvid::test::expect;
using corvid::test::RecordingPort;

TEST_CASE("checksum: the manual's example, address 130 command 0 data 64 -> 66") {
  const Bytes e = expect("manual_example");
  CHECK(sabertooth::checksum(e[0], e[1], e[2]) == e[3]);
  CHECK(sabertooth::checksum(128, 14, 10) == 24);
}

TEST_CASE("start sets the serial timeout; autobaud comes first when configured") {
  RecordingPort port;
  port.open();
  SabertoothConfig config;
  {
    Sabertooth tracks(port, config);
    REQUIRE(tracks.start().ok());
    CHECK(port.take() == expect("serial_timeout_1s"));
  }
  port.take();  // the destructor's stop
  config.autobaud = true;
  config.external_timeout = true;
  Sabertooth tracks(port, config);
  REQUIRE(tracks.start().ok());
  CHECK(port.take() == expect("autobaud_then_timeout"));
}

TEST_CASE("motor state maps to both tracks at literal points") {
  RecordingPort port;
  port.open();
  Sabertooth tracks(port, SabertoothConfig{});
  tracks.start();
  port.take();
  REQUIRE(tracks.drive({1.0F, 0.0F}).ok());
  CHECK(port.take() == expect("full_forward"));
  tracks.drive({-1.0F, 0.0F});
  CHECK(port.take() == expect("full_reverse"));
  tracks.drive({0.0F, 0.6F});
  CHECK(port.take() == expect("turn_right_0.6"));
  CHECK(tracks.last_power().left == Approx(0.6F));
  CHECK(tracks.last_power().right == Approx(-0.6F));
  tracks.drive({0.0F, -0.6F});
  CHECK(port.take() == expect("turn_left_0.6"));
  REQUIRE(tracks.stop().ok());
  CHECK(port.take() == expect("stop"));
}

TEST_CASE("power is clamped, scaled and deadbanded; data never exceeds 127") {
  RecordingPort port;
  port.open();
  SabertoothConfig config;
  config.max_power = 0.5F;
  config.deadband = 0.05F;
  Sabertooth tracks(port, config);
  tracks.start();
  port.take();
  tracks.drive({1.0F, 0.0F});
  Bytes b = port.take();
  // After the timeout packet, the two motor packets' data bytes.
  REQUIRE(b.size() == 12);
  CHECK(b[6] == 64);  // 0.5 x 127 rounds to 64
  CHECK(b[10] == 64);
  tracks.drive({0.03F, 0.0F});
  b = port.take();
  CHECK(b[6] == 0);
  config.max_power = 1.0F;
  Sabertooth full(port, config);
  full.start();
  port.take();
  full.drive({7.0F, 3.0F});
  for (std::size_t i = 2; i < port.bytes.size(); i += 4) CHECK(port.bytes[i] <= 127);
  port.take();
  full.drive({std::numeric_limits<float>::quiet_NaN(), 0.0F});
  CHECK(port.take() == expect("drive_zero"));
}

TEST_CASE("mixed mode and simplified serial") {
  RecordingPort port;
  port.open();
  SabertoothConfig mixed;
  mixed.mixed = true;
  {
    Sabertooth tracks(port, mixed);
    tracks.start();
    port.take();
    tracks.drive({0.5F, 0.0F});
    CHECK(port.take() == expect("mixed_forward_half"));
    tracks.stop();
    CHECK(port.take() == expect("mixed_stop"));
  }
  port.take();
  SabertoothConfig simple;
  simple.protocol = SabertoothProtocol::simplified;
  Sabertooth tracks(port, simple);
  tracks.start();
  CHECK(port.take().empty());  // no timeout command in simplified serial
  tracks.drive({1.0F, 0.0F});
  CHECK(port.take() == expect("simplified_full_forward"));
  tracks.drive({-1.0F, 0.0F});
  CHECK(port.take() == expect("simplified_full_reverse"));
  tracks.stop();
  CHECK(port.take() == expect("simplified_stop"));
}

TEST_CASE("stands_still says exactly when drive() sends neither track any power, in every protocol") {
  // Literal points: full power, no deadband, 127 steps (0.5 / 127 = 0.0039).
  SabertoothConfig config;
  config.deadband = 0.0F;
  CHECK(stands_still({0.0039F, 0.0F}, config));
  CHECK_FALSE(stands_still({0.004F, 0.0F}, config));
  CHECK_FALSE(stands_still({0.0F, -0.004F}, config));
  CHECK(stands_still({std::numeric_limits<float>::quiet_NaN(), 0.0F}, config));
  config.deadband = 0.05F;
  CHECK(stands_still({0.049F, 0.0F}, config));
  CHECK_FALSE(stands_still({0.05F, 0.0F}, config));
  // Simplified serial: data 1 of 127 is level 0 of 63.
  config.protocol = SabertoothProtocol::simplified;
  config.deadband = 0.0F;
  CHECK(stands_still({1.0F / 127.0F, 0.0F}, config));
  CHECK_FALSE(stands_still({2.0F / 127.0F, 0.0F}, config));

  // Against the bytes themselves, over protocols, limits and commands.
  const float speeds[] = {0.0F, 0.001F, 0.0039F, 0.004F, 0.008F, 0.012F, 0.019F, 0.02F, 0.049F, 0.05F, 0.3F};
  for (int protocol = 0; protocol < 3; ++protocol) {
    for (float deadband : {0.0F, 0.02F, 0.05F}) {
      for (float max_power : {1.0F, 0.3F, 0.1F}) {
        SabertoothConfig c;
        c.protocol = protocol == 2 ? SabertoothProtocol::simplified : SabertoothProtocol::packetized;
        c.external_timeout = protocol == 2;
        c.mixed = protocol == 1;
        c.deadband = deadband;
        c.max_power = max_power;
        REQUIRE(validate(c).empty());
        RecordingPort port;
        port.open();
        Sabertooth tracks(port, c);
        REQUIRE(tracks.start().ok());
        for (float forward : speeds) {
          for (float turn : speeds) {
            for (float sign : {1.0F, -1.0F}) {
              port.take();
              const MotorState m{sign * forward, turn};
              REQUIRE(tracks.drive(m).ok());
              const Bytes b = port.take();
              // Simplified: two levels; packetized: the timeout packet, then
              // two packets whose data bytes are 6 and 10.
              const bool none = protocol == 2 ? b.size() == 2 && b[0] == sabertooth::kSimplifiedMotor1Stop &&
                                                    b[1] == sabertooth::kSimplifiedMotor2Stop
                                              : b.size() == 12 && b[6] == 0 && b[10] == 0;
              INFO("protocol " << protocol << " deadband " << deadband << " max_power " << max_power << " motors "
                               << m.forward << ", " << m.turn);
              CHECK(stands_still(m, c) == none);
            }
          }
        }
      }
    }
  }
}

TEST_CASE("the destructor stops the tracks") {
  RecordingPort port;
  port.open();
  {
    Sabertooth tracks(port, SabertoothConfig{});
    tracks.start();
    tracks.drive({0.6F, 0.0F});
    port.take();
  }
  CHECK(port.take() == expect("stop"));
}

TEST_CASE("configuration is validated") {
  SabertoothConfig c;
  CHECK(validate(c).empty());
  c.address = 127;
  CHECK_THAT(validate(c), Catch::Contains("outside 128..135"));
  c = {};
  c.serial_timeout_s = 0.2;
  CHECK_THAT(validate(c), Catch::Contains("must exceed the 0.3 s control step"));
}

TEST_CASE("the simulated Sabertooth ignores bad checksums and stops after its serial timeout") {
  ManualClock clock;
  SimSabertooth sim(clock);
  REQUIRE(sim.open().ok());
  Sabertooth tracks(sim, SabertoothConfig{});
  REQUIRE(tracks.start().ok());
  CHECK(sim.serial_timeout_units() == 10);
  tracks.drive({0.6F, 0.0F});
  CHECK(sim.motor1() == Approx(76.0F / 127.0F));
  CHECK(sim.motor2() == Approx(76.0F / 127.0F));

  const std::uint8_t bad[4] = {128, 0, 127, 0};  // checksum should be 127
  sim.write(bad, 4, 10);
  CHECK(sim.bad_checksums() == 1);
  CHECK(sim.motor1() == Approx(76.0F / 127.0F));

  clock.advance_ms(900);
  CHECK(sim.motor1() > 0.0F);
  clock.advance_ms(200);  // 1.1 s without a valid command
  CHECK(sim.timed_out());
  CHECK(sim.motor1() == 0.0F);
  CHECK(sim.motor2() == 0.0F);
  tracks.drive({0.3F, 0.0F});  // the keep-alive brings it back
  CHECK(sim.motor1() > 0.0F);
}

TEST_CASE("drive() never opens or starts the driver: without start() it fails and sends nothing") {
  ManualClock clock;
  SimSabertooth sim(clock);
  REQUIRE(sim.open().ok());
  Sabertooth tracks(sim, SabertoothConfig{});
  CHECK(tracks.drive({0.5F, 0.0F}).error == ENOTCONN);
  CHECK(sim.bytes().empty());
  REQUIRE(tracks.start().ok());
  CHECK(tracks.drive({0.5F, 0.0F}).ok());
  // A new connection of the port needs a new start().
  sim.close();
  REQUIRE(sim.open().ok());
  CHECK(tracks.drive({0.5F, 0.0F}).error == ENOTCONN);
}

namespace {

struct LinkRig {
  ManualClock clock;
  SimSabertooth sim{clock};
  std::vector<std::string> loop_messages, supervisor_messages;
  SabertoothLink link;
  explicit LinkRig(SabertoothConfig config = {})
      : link(
            sim, config, [&](Severity, const char* m) { loop_messages.emplace_back(m); },
            [&](Severity, const char* m) { supervisor_messages.emplace_back(m); }, {100, 800}) {}
};

}  // namespace

TEST_CASE("a vanished port: the loop stops writing, the supervisor reopens it with backoff and resends the timeout") {
  LinkRig rig;
  CHECK_FALSE(rig.link.drive({0.3F, 0.0F}));  // not up before the supervisor brought it up
  REQUIRE(rig.link.supervise(rig.clock.now_ms()));
  CHECK(rig.sim.serial_timeout_units() == 10);
  REQUIRE(rig.link.drive({0.3F, 0.0F}));

  rig.sim.set_unplugged(true);
  CHECK_FALSE(rig.link.drive({0.3F, 0.0F}));
  CHECK_FALSE(rig.link.up());
  REQUIRE(rig.loop_messages.size() == 1);
  CHECK(rig.loop_messages[0] ==
        "motor driver on sim-sabertooth: write failed: Input/output error (errno 5); the Sabertooth's serial timeout "
        "stops the tracks");
  // The loop writes nothing more until the supervisor hands the link back.
  for (int i = 0; i < 10; ++i) CHECK_FALSE(rig.link.drive({0.3F, 0.0F}));
  CHECK(rig.link.write_errors() == 1);

  // One attempt each time the window opens, the window doubling up to 800 ms.
  std::vector<std::int64_t> tries;
  for (int step = 0; step < 150; ++step) {
    const auto before = rig.link.reconnect_attempts();
    CHECK_FALSE(rig.link.supervise(rig.clock.now_ms()));
    if (rig.link.reconnect_attempts() != before) tries.push_back(rig.clock.now_ms());
    rig.clock.advance_ms(30);
  }
  REQUIRE(tries.size() >= 6);
  const std::int64_t windows[] = {100, 200, 400, 800, 800};
  for (std::size_t i = 0; i < 5; ++i) {
    INFO("attempt " << i + 1);
    CHECK(tries[i + 1] - tries[i] >= windows[i]);
    CHECK(tries[i + 1] - tries[i] < windows[i] + 30);
  }
  // Reported once, naming the port once.
  REQUIRE(rig.supervisor_messages.size() == 1);
  CHECK(rig.supervisor_messages[0] ==
        "motor driver on sim-sabertooth: No such file or directory (unplugged); retrying every 800 ms at most");
  CHECK(rig.sim.motor1() == 0.0F);  // stopped by the driver's own timeout meanwhile

  rig.sim.set_unplugged(false);
  rig.clock.advance_ms(1000);
  const std::size_t packets_before = rig.sim.packets().size();
  REQUIRE(rig.link.supervise(rig.clock.now_ms()));
  REQUIRE(rig.sim.packets().size() == packets_before + 1);
  CHECK(rig.sim.packets()[packets_before].command == sabertooth::kSerialTimeout);
  REQUIRE(rig.link.drive({0.3F, 0.0F}));
  CHECK(rig.sim.motor1() > 0.0F);
  CHECK(rig.link.connections() == 2);
  REQUIRE(rig.supervisor_messages.size() == 2);
  CHECK(rig.supervisor_messages[1] ==
        "motor driver on sim-sabertooth: connected again (after " + std::to_string(tries.size()) + " occurrences)");
}

TEST_CASE("autobaud is sent again after every reconnect: a v1 unit that browned out hears it first") {
  SabertoothConfig config;
  config.autobaud = true;
  config.external_timeout = true;
  LinkRig rig(config);
  REQUIRE(rig.link.supervise(rig.clock.now_ms()));
  REQUIRE(!rig.sim.bytes().empty());
  CHECK(rig.sim.bytes()[0] == sabertooth::kAutobaud);
  CHECK(rig.sim.autobauded());
  rig.sim.set_unplugged(true);
  CHECK_FALSE(rig.link.drive({0.3F, 0.0F}));
  rig.sim.power_cycle();  // the unit lost power with the cable
  CHECK_FALSE(rig.sim.autobauded());
  rig.sim.set_unplugged(false);
  const std::size_t bytes_before = rig.sim.bytes().size();
  REQUIRE(rig.link.supervise(rig.clock.now_ms()));
  // 0xAA, then the serial timeout packet.
  REQUIRE(rig.sim.bytes().size() == bytes_before + 1 + 4);
  CHECK(rig.sim.bytes()[bytes_before] == sabertooth::kAutobaud);
  CHECK(rig.sim.autobauded());
  REQUIRE(rig.link.drive({0.3F, 0.0F}));
  CHECK(rig.sim.motor1() > 0.0F);
}

TEST_CASE("autobaud without an external timeout is refused, as simplified serial is") {
  SabertoothConfig config;
  config.autobaud = true;
  const void* field = nullptr;
  CHECK_THAT(validate(config, &field), Catch::StartsWith("autobaud is for v1 units"));
  CHECK(field == &config.autobaud);
  config.external_timeout = true;
  CHECK(validate(config).empty());
}

TEST_CASE("LibSerialPort gives clear errors on real paths") {
  LibSerialPort missing(SerialConfig{"/dev/ttyDoesNotExist", 9600});
  SerialResult r = missing.open();
  CHECK(r.error == ENOENT);
  CHECK(r.message == "No such file or directory (no such serial port: check the wiring and the device name; " +
                         serial_ports_present() + ")");
  CHECK_THAT(serial_ports_present(),
             Catch::StartsWith("serial ports here: /dev/tty") || Catch::Equals("no serial ports in /dev"));
  LibSerialPort regular(SerialConfig{std::string(corvid::test::test_data_dir()) + "/sabertooth_packets.txt", 9600});
  r = regular.open();
  CHECK_FALSE(r.ok());
  CHECK_THAT(r.message, Catch::Contains("not a serial device"));
  LibSerialPort null_device(SerialConfig{"/dev/null", 9600});
  r = null_device.open();
  CHECK_FALSE(r.ok());
  CHECK_FALSE(r.message.empty());
  CHECK_FALSE(null_device.is_open());
  const std::uint8_t byte = 0;
  CHECK(null_device.write(&byte, 1, 10).error == EBADF);
}

TEST_CASE("a missing motor driver port is reported once, naming the port once and the cause") {
  LibSerialPort missing(SerialConfig{"/dev/ttyDoesNotExist", 9600});
  std::vector<std::string> messages;
  SabertoothLink link(
      missing, SabertoothConfig{}, [](Severity, const char*) {},
      [&](Severity, const char* m) { messages.emplace_back(m); });
  for (std::int64_t ms = 0; ms < 20000; ms += 300) CHECK_FALSE(link.supervise(ms));
  REQUIRE(messages.size() == 1);
  CHECK(messages[0] ==
        "motor driver on /dev/ttyDoesNotExist: No such file or directory (no such serial port: check the wiring and "
        "the device name; " +
            serial_ports_present() + "); retrying every 5000 ms at most");
}
