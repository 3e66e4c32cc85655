#include "corvid/drivers/sabertooth.hpp"

#include "corvid/sim/sim_sabertooth.hpp"

#include <catch2/catch.hpp>

#include <fstream>
#include <map>
#include <sstream>

using namespace corvid;
using corvid::sim::SimSabertooth;

namespace {

using Bytes = std::vector<std::uint8_t>;

const std::map<std::string, Bytes>& golden() {
  static const std::map<std::string, Bytes> streams = [] {
    std::map<std::string, Bytes> out;
    std::ifstream in(std::string(CORVID_TEST_DATA_DIR) + "/sabertooth_packets.txt");
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream fields(line);
      std::string name;
      fields >> name;
      Bytes bytes;
      int b = 0;
      while (fields >> b) bytes.push_back(static_cast<std::uint8_t>(b));
      out[name] = bytes;
    }
    return out;
  }();
  return streams;
}

Bytes expect(const std::string& name) {
  const auto it = golden().find(name);
  REQUIRE(it != golden().end());
  return it->second;
}

// A recording port: every byte the driver writes, nothing interpreted.
class RecordingPort final : public SerialPort {
 public:
  SerialResult open() override {
    open_ = true;
    ++connection_;
    return {};
  }
  void close() override { open_ = false; }
  bool is_open() const override { return open_; }
  SerialResult write(const std::uint8_t* data, std::size_t size, int) override {
    if (fail_) return {EIO, "recording: Input/output error"};
    bytes.insert(bytes.end(), data, data + size);
    return {};
  }
  SerialResult drain(int) override { return {}; }
  std::uint64_t connection() const override { return connection_; }
  const std::string& name() const override { return name_; }
  Bytes take() {
    Bytes out;
    out.swap(bytes);
    return out;
  }
  Bytes bytes;
  bool fail_ = false;

 private:
  bool open_ = false;
  std::uint64_t connection_ = 0;
  std::string name_ = "recording";
};

}  // namespace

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
  CHECK(b[2] == 64);  // 0.5 x 127 rounds to 64
  CHECK(b[6] == 64);
  tracks.drive({0.03F, 0.0F});
  b = port.take();
  CHECK(b[2] == 0);
  config.max_power = 1.0F;
  Sabertooth full(port, config);
  full.start();
  port.take();
  full.drive({7.0F, 3.0F});
  for (std::size_t i = 2; i < port.bytes.size(); i += 4) CHECK(port.bytes[i] <= 127);
  port.take();
  full.drive({std::numeric_limits<float>::quiet_NaN(), 0.0F});
  CHECK(port.take() == expect("stop"));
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

TEST_CASE("a vanished port is reconnected with backoff, and the timeout re-sent") {
  ManualClock clock;
  SimSabertooth sim(clock);
  ReconnectingSerialPort port(sim, [&] { return clock.now_ms(); }, {100, 800});
  std::vector<std::string> messages;
  REQUIRE(port.open().ok());
  Sabertooth tracks(port, SabertoothConfig{}, [&](Severity, const std::string& m) { messages.push_back(m); });
  tracks.start();
  tracks.drive({0.3F, 0.0F});

  sim.set_unplugged(true);
  CHECK_FALSE(tracks.drive({0.3F, 0.0F}).ok());
  REQUIRE(messages.size() == 1);
  CHECK_THAT(messages[0], Catch::Contains("serial timeout stops the tracks"));
  const auto attempts = port.reconnect_attempts();
  // Inside the backoff window nothing is tried; afterwards one attempt each
  // time the window opens, doubling up to 800 ms.
  for (int ms = 0; ms < 90; ms += 30) {
    clock.advance_ms(30);
    tracks.drive({0.3F, 0.0F});
  }
  CHECK(port.reconnect_attempts() == attempts);
  std::vector<std::int64_t> tries;
  for (int step = 0; step < 100; ++step) {
    clock.advance_ms(30);
    const auto before = port.reconnect_attempts();
    tracks.drive({0.3F, 0.0F});
    if (port.reconnect_attempts() != before) tries.push_back(clock.now_ms());
  }
  REQUIRE(tries.size() >= 4);
  CHECK(tries[1] - tries[0] >= 200);
  CHECK(tries[2] - tries[1] >= 400);
  CHECK(tries[3] - tries[2] >= 800);
  CHECK(messages.size() == 1);  // reported once
  // The tracks are stopped by the driver's own timeout meanwhile.
  CHECK(sim.motor1() == 0.0F);

  sim.set_unplugged(false);
  clock.advance_ms(1000);
  const std::size_t packets_before = sim.packets().size();
  REQUIRE(tracks.drive({0.3F, 0.0F}).ok());
  REQUIRE(sim.packets().size() == packets_before + 3);
  CHECK(sim.packets()[packets_before].command == sabertooth::kSerialTimeout);
  CHECK(sim.motor1() > 0.0F);
  CHECK_THAT(messages.back(), Catch::Contains("reachable again"));
}

TEST_CASE("LibSerialPort gives clear errors on real paths") {
  LibSerialPort missing(SerialConfig{"/dev/ttyDoesNotExist", 9600});
  SerialResult r = missing.open();
  CHECK(r.error == ENOENT);
  CHECK_THAT(r.message, Catch::Contains("/dev/ttyDoesNotExist") && Catch::Contains("no such serial port"));
  LibSerialPort regular(SerialConfig{CORVID_TEST_DATA_DIR "/sabertooth_packets.txt", 9600});
  r = regular.open();
  CHECK_FALSE(r.ok());
  CHECK_THAT(r.message, Catch::Contains("not a serial device"));
  LibSerialPort null_device(SerialConfig{"/dev/null", 9600});
  r = null_device.open();
  CHECK_FALSE(r.ok());
  CHECK_THAT(r.message, Catch::Contains("/dev/null"));
  CHECK_FALSE(null_device.is_open());
  const std::uint8_t byte = 0;
  CHECK(null_device.write(&byte, 1, 10).error == EBADF);
}
