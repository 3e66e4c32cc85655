#include "srf02_tool.hpp"

#include "corvid/sim/fake_srf02_bus.hpp"

#include <catch2/catch.hpp>

#include <sstream>

using namespace corvid;
using corvid::sim::FakeSrf02Bus;

namespace {

// The tool talks to a fake bus that outlives each run, like a real one.
class BorrowedBus final : public I2cBus {
 public:
  explicit BorrowedBus(I2cBus& bus) : bus_(bus) {}
  I2cResult write(std::uint8_t a, const std::uint8_t* d, std::size_t n) override { return bus_.write(a, d, n); }
  I2cResult read(std::uint8_t a, std::uint8_t* d, std::size_t n) override { return bus_.read(a, d, n); }
  I2cResult write_read(std::uint8_t a, const std::uint8_t* t, std::size_t tn, std::uint8_t* r,
                       std::size_t rn) override {
    return bus_.write_read(a, t, tn, r, rn);
  }
  I2cResult reopen() override { return bus_.reopen(); }
  const std::string& name() const override { return bus_.name(); }

 private:
  I2cBus& bus_;
};

struct Bench {
  ManualClock clock;
  FakeSrf02Bus bus{clock, "/dev/i2c-3"};
  std::istringstream answers;
  int code = 0;
  std::string out, err;
  std::vector<std::string> opened;  // the bus paths the tool asked for

  void run(std::vector<std::string> args, const std::string& typed = "") {
    answers.str(typed);
    answers.clear();
    Srf02ToolIo io;
    io.open_bus = [this](const std::string& path, std::string&) {
      opened.push_back(path);
      return std::make_unique<BorrowedBus>(bus);
    };
    io.sleep_ms = [this](int ms) { clock.advance_ms(ms); };
    io.in = &answers;
    args.insert(args.begin(), "srf02-tool");
    std::vector<const char*> argv;
    for (const auto& a : args) argv.push_back(a.c_str());
    std::ostringstream o, e;
    code = srf02_tool_main(static_cast<int>(argv.size()), argv.data(), o, e, io);
    out = o.str();
    err = e.str();
  }
};

}  // namespace

TEST_CASE("srf02-tool scan lists every sonar with revision and a reading") {
  Bench b;
  b.bus.add(0x70, 123.0);
  b.bus.add(0x7A, std::nullopt).revision = 5;
  b.run({"scan"});
  REQUIRE(b.code == 0);
  CHECK_THAT(b.out, Catch::Contains("SRF02 sonars on /dev/i2c-3: 2"));
  CHECK_THAT(b.out, Catch::Contains("0x70 (8-bit 0xe0)  revision 6  123 cm"));
  CHECK_THAT(b.out, Catch::Contains("0x7a (8-bit 0xf4)  revision 5  no echo"));
  b.run({"--json", "scan"});
  CHECK_THAT(b.out, Catch::Contains(R"({"address":"0x70","address_8bit":"0xe0","range_cm":123,"revision":6})"));
  CHECK(b.bus.violations().empty());
}

TEST_CASE("srf02-tool read takes 7-bit and 8-bit addresses") {
  Bench b;
  b.bus.add(0x71, 45.0);
  b.run({"read", "0xE2", "--count", "3"});
  REQUIRE(b.code == 0);
  CHECK(b.out == "0x71: 45 cm\n0x71: 45 cm\n0x71: 45 cm\n");
  b.run({"read", "0x75"});
  CHECK(b.code == 1);
  CHECK_THAT(b.err, Catch::Contains("no SRF02 answers at 0x75 on /dev/i2c-3"));
  b.run({"read", "0x42"});
  CHECK(b.code == 2);
  CHECK_THAT(b.err, Catch::Contains("is not an SRF02 address"));
}

TEST_CASE("srf02-tool set-address refuses unless exactly one sonar answers") {
  Bench b;
  b.bus.add(0x70);
  b.bus.add(0x71);
  b.run({"set-address", "0x70", "0x72", "--yes"});
  CHECK(b.code == 1);
  CHECK_THAT(b.err, Catch::Contains("refusing to change an address with 2 sonars answering"));
  CHECK(b.bus.chip(0x70) != nullptr);
  CHECK(b.bus.chip(0x72) == nullptr);
}

TEST_CASE("srf02-tool set-address asks, then changes the address and checks it") {
  Bench b;
  b.bus.add(0x70);
  b.run({"set-address", "0xE0", "0x7F"}, "n\n");
  CHECK(b.code == 1);
  CHECK_THAT(b.err, Catch::Contains("not confirmed; nothing changed"));
  CHECK(b.bus.chip(0x70) != nullptr);

  b.run({"set-address", "0xE0", "0x7F"}, "y\n");
  REQUIRE(b.code == 0);
  CHECK_THAT(b.out, Catch::Contains("OLD 0xE0 read as 8-bit (datasheet) notation: 7-bit 0x70 = 8-bit 0xe0"));
  CHECK_THAT(b.out, Catch::Contains("NEW 0x7F read as 7-bit (Linux) notation"));
  CHECK_THAT(b.out, Catch::Contains("sonar now at 0x7f"));
  CHECK(b.bus.chip(0x7F) != nullptr);

  b.run({"set-address", "0x70", "0x71", "--yes"});
  CHECK(b.code == 1);
  CHECK_THAT(b.err, Catch::Contains("the only sonar on /dev/i2c-3 is at 0x7f"));
  CHECK(b.bus.violations().empty());
}

TEST_CASE("srf02-tool reports a bus it cannot open") {
  Bench b;
  Srf02ToolIo io;
  io.open_bus = [](const std::string& path, std::string& error) -> std::unique_ptr<I2cBus> {
    auto bus = std::make_unique<LinuxI2cBus>(path);
    error = bus->open();
    return error.empty() ? std::move(bus) : nullptr;
  };
  io.sleep_ms = [](int) {};
  const char* argv[] = {"srf02-tool", "--bus", "/dev/i2c-99", "scan"};
  std::ostringstream out, err;
  CHECK(srf02_tool_main(4, argv, out, err, io) == 1);
  CHECK_THAT(err.str(), Catch::Contains("/dev/i2c-99") && Catch::Contains("no such bus"));
}

TEST_CASE("srf02-tool --bus takes a bus number as i2c-tools do, or a path") {
  Bench b;
  b.bus.add(0x70, 50.0);
  b.run({"--bus", "3", "scan"});
  CHECK(b.code == 0);
  b.run({"--bus", "/dev/i2c-7", "scan"});
  CHECK(b.code == 0);
  b.run({"scan"});
  CHECK(b.opened == std::vector<std::string>{"/dev/i2c-3", "/dev/i2c-7", "/dev/i2c-3"});
}

TEST_CASE("srf02-tool checks its arguments before it opens the bus, and exits 2 on a usage error") {
  Bench b;
  b.bus.add(0x70);
  const std::vector<std::vector<std::string>> usage_errors{
      {"read", "0x42"},                  // not an SRF02 address
      {"read"},                          // no address
      {"read", "0x70", "--count", "0"},  // out of range
      {"set-address", "0x70", "0x70"},   // nothing to change
      {"set-address", "0x70", "0x12"},   // not an SRF02 address
      {"frobnicate"},                    // no such command
      {"--bus"},                         // no value
  };
  for (const auto& args : usage_errors) {
    std::string line;
    for (const auto& a : args) line += a + " ";
    INFO(line);
    b.run(args);
    CHECK(b.code == 2);
    CHECK_FALSE(b.err.empty());
  }
  CHECK(b.opened.empty());
  b.run({"--help"});
  CHECK(b.code == 0);
  CHECK_THAT(b.out, Catch::Contains("Exit status: 0 done; 1 the bus or a sonar said no"));
  CHECK(b.opened.empty());
}
