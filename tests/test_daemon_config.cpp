// corvidd's configuration and requests as it parses them, in process: the
// shipped file, errors that name file, line and key, reload rules, control
// and fault requests, and the values narrowed or derived from the file.
#include "config.hpp"
#include "control_protocol.hpp"

#include "daemon_harness.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <string>

using namespace corvid;
using namespace corvid::test;
using nlohmann::json;

TEST_CASE("the shipped configuration is valid and complete") {
  auto c = parse_config(shipped_config(), "corvid.toml");
  REQUIRE(c.ok());
  CHECK(c->i2c_bus == "/dev/i2c-3");
  CHECK(c->sonars.addresses[7] == 0x77);
  CHECK(c->period_ms == 300);
  CHECK(c->planner.depth == 2);
  CHECK(c->learning.hidden_sizes.size() == 8);
  CHECK(c->mode == ControlMode::curriculum);
}

TEST_CASE("the effective configuration corvidd --check-config prints loads back to the same configuration") {
  auto c =
      parse_config(replace(shipped_config(), "socket_group = \"corvid\"", "socket_group = \"a \\\"quoted\\\" group\""),
                   "corvid.toml");
  REQUIRE(c.ok());
  const std::string described = describe(*c);
  CHECK_THAT(described, Catch::Contains("stop_margin_m = 0.3\n"));
  auto again = parse_config(described, "corvid.toml");
  REQUIRE(again.ok());
  CHECK(again->socket_group == "a \"quoted\" group");
  CHECK(again->planner.safety.stop_margin_m == c->planner.safety.stop_margin_m);
  CHECK(describe(*again) == described);
}

TEST_CASE("configuration errors name file, line, key and what is expected") {
  const std::string good = shipped_config();
  SECTION("a missing key takes its default") {
    auto c = parse_config(replace(good, "ranging_ms = 70\n", ""), "corvid.toml");
    REQUIRE(c.ok());
    CHECK(c->sonars.ranging_ms == srf02::kDefaultRangingMs);
  }
  SECTION("a wrong type") {
    const std::string text = replace(good, "ranging_ms = 70", "ranging_ms = \"70\"");
    auto c = parse_config(text, "corvid.toml");
    REQUIRE_FALSE(c.ok());
    CHECK(c.error() == "corvid.toml:" + std::to_string(line_of(text, "ranging_ms = \"70\"")) +
                           ": devices.i2c.ranging_ms: expected an integer, 66 to 1000");
  }
  SECTION("an unknown key (a typo)") {
    const std::string text = replace(good, "epsilon = 0.0\n", "epsilon = 0.0\nepsilom = 0.1\n");
    auto c = parse_config(text, "corvid.toml");
    REQUIRE_FALSE(c.ok());
    CHECK(c.error() == "corvid.toml:" + std::to_string(line_of(text, "epsilom")) + ": controller.epsilom: unknown key");
  }
  SECTION("a value out of range") {
    auto c = parse_config(replace(good, "timeout_s = 1.0", "timeout_s = 0.2"), "corvid.toml");
    REQUIRE_FALSE(c.ok());
    CHECK_THAT(c.error(), Catch::Contains("must exceed the 0.3 s control step"));
    c = parse_config(replace(good, "goal = \"hold_distance\"", "goal = \"dance\""), "corvid.toml");
    CHECK_THAT(c.error(), Catch::Contains("controller.goal: expected hold_distance"));
  }
  SECTION("broken TOML") {
    auto c = parse_config("[devices.i2c\n", "corvid.toml");
    REQUIRE_FALSE(c.ok());
    CHECK_THAT(c.error(), Catch::StartsWith("corvid.toml:1:"));
  }
}

TEST_CASE("a reload that changes a device key needs a restart") {
  auto a = parse_config(shipped_config(), "a");
  auto b = parse_config(replace(shipped_config(), "/dev/i2c-3", "/dev/i2c-2"), "b");
  auto c = parse_config(replace(shipped_config(), "epsilon = 0.0", "epsilon = 0.2"), "c");
  REQUIRE((a.ok() && b.ok() && c.ok()));
  CHECK(restart_required(*a, *b) == std::vector<std::string>{"devices.i2c.bus"});
  CHECK(restart_required(*a, *c).empty());
}

TEST_CASE("control requests: malformed and unknown ones are errors") {
  CHECK(parse_request(R"({"request":"status"})")->kind == RequestKind::status);
  CHECK(parse_request(R"({"request":"set_goal","goal":"maximize_distances"})")->goal == Goal::maximize_distances);
  CHECK(parse_request(R"({"request":"set_epsilon","epsilon":0.25})")->epsilon == 0.25F);
  CHECK_THAT(parse_request("{nope").error(), Catch::Contains("not a JSON object"));
  CHECK_THAT(parse_request("[1,2]").error(), Catch::Contains("must be a JSON object"));
  CHECK_THAT(parse_request(R"({"request":"fly"})").error(), Catch::Contains("unknown request \"fly\""));
  CHECK_THAT(parse_request(R"({"request":"set_goal","goal":"Fly!"})").error(), Catch::Contains("set_goal needs"));
  CHECK_THAT(parse_request(R"({"request":"set_epsilon","epsilon":2})").error(), Catch::Contains("[0, 1]"));
  CHECK_THAT(parse_request(std::string(kMaxRequestBytes + 1, ' ')).error(), Catch::Contains("longer than"));
}

TEST_CASE("goal requests: a taught goal by its name, teaching with a number of frames") {
  const auto taught = parse_request(R"({"request":"set_goal","goal":"dock"})");
  REQUIRE(taught);
  CHECK(taught->goal == Goal::taught);
  CHECK(taught->goal_name == "dock");
  CHECK_THAT(parse_request(R"({"request":"set_goal","goal":"Dock!"})").error(),
             Catch::Contains("a taught goal's name"));
  const auto teach = parse_request(R"({"request":"teach_goal","name":"dock","frames":12})");
  REQUIRE(teach);
  CHECK(teach->kind == RequestKind::teach_goal);
  CHECK(teach->frames == 12);
  CHECK(parse_request(R"({"request":"teach_goal","name":"dock"})")->frames == kTeachFrames);
  CHECK_THAT(parse_request(R"({"request":"teach_goal","name":"dock","frames":51})").error(),
             Catch::Contains("[1, 50]"));
  CHECK_THAT(parse_request(R"({"request":"teach_goal","name":"dock","frames":2.5})").error(),
             Catch::Contains("whole number"));
  CHECK_THAT(parse_request(R"({"request":"teach_goal","name":"list"})").error(),
             Catch::Contains("corvidctl goal's words"));
  CHECK_THAT(parse_request(R"({"request":"forget_goal"})").error(),
             Catch::Contains("forget_goal: a taught goal needs a name"));
  CHECK(parse_request(R"({"request":"list_goals"})")->kind == RequestKind::list_goals);
}

TEST_CASE("fault requests name the device, a fault it can have, and its parameters") {
  const auto stuck = parse_request(R"({"request":"fault","device":"sonar","position":3,"fault":"stuck","cm":120})");
  REQUIRE(stuck.ok());
  CHECK(stuck->fault.device == FaultDevice::sonar);
  CHECK(stuck->fault.kind == FaultKind::stuck);
  CHECK(stuck->fault.position == 3);
  CHECK(stuck->fault.value == 120);
  CHECK(parse_request(R"({"request":"fault","device":"loop","fault":"stall","ms":500})")->fault.value == 500);
  CHECK_THAT(parse_request(R"({"request":"fault","device":"toaster","fault":"none"})").error(),
             Catch::Contains("sonar, bus, motor_driver, loop, trainer or socket"));
  CHECK_THAT(parse_request(R"({"request":"fault","device":"bus","fault":"nack"})").error(),
             Catch::Contains("\"nack\" is not a fault of the bus"));
  CHECK_THAT(parse_request(R"({"request":"fault","device":"sonar","fault":"nack"})").error(),
             Catch::Contains("\"position\": an integer in [0, 7]"));
  CHECK_THAT(parse_request(R"({"request":"fault","device":"sonar","position":8,"fault":"nack"})").error(),
             Catch::Contains("[0, 7]"));
  CHECK_THAT(parse_request(R"({"request":"fault","device":"loop","fault":"stall","ms":0})").error(),
             Catch::Contains("\"ms\": an integer in [1, 60000]"));
}

TEST_CASE("addresses are checked before they are narrowed to a byte") {
  const std::string shipped = shipped_config();
  auto sonar = parse_config(replace(shipped, "0x70, 0x71", "0x170, 0x71"), "test.toml");
  REQUIRE_FALSE(sonar);
  CHECK_THAT(sonar.error(), Catch::Contains("devices.i2c.addresses") && Catch::Contains("368"));
  auto tracks = parse_config(replace(shipped, "sabertooth_address = 128", "sabertooth_address = 384"), "test.toml");
  REQUIRE_FALSE(tracks);
  CHECK_THAT(tracks.error(),
             Catch::Contains("devices.serial.sabertooth_address") && Catch::Contains("128 to 135, not 384"));
}

TEST_CASE("the I2C adapter timeout is optional (files from 0.1 have none) and bounded") {
  const std::string shipped = shipped_config();
  auto absent = parse_config(replace(shipped, "timeout_ms = 10\n", ""), "test.toml");
  REQUIRE(absent);
  CHECK(absent->i2c_timeout_ms == 10);
  auto set = parse_config(replace(shipped, "timeout_ms = 10\n", "timeout_ms = 50\n"), "test.toml");
  REQUIRE(set);
  CHECK(set->i2c_timeout_ms == 50);
  CHECK_FALSE(parse_config(replace(shipped, "timeout_ms = 10\n", "timeout_ms = 5000\n"), "test.toml"));
}

TEST_CASE("the actions' step and the training pairs' gaps follow the period") {
  auto c = parse_config(replace(shipped_config(), "period_ms = 300", "period_ms = 600"), "test.toml");
  REQUIRE(c);
  CHECK(c->planner.actions.step_s == Approx(0.6F));
  CHECK(training_filter(*c).min_step_ms == 500);
  CHECK(training_filter(*c).max_step_ms == 700);
  auto shipped = parse_config(shipped_config(), "test.toml");
  REQUIRE(shipped);
  CHECK(shipped->planner.actions.step_s == Approx(0.3F));
  CHECK(training_filter(*shipped).min_step_ms == 250);
  CHECK(training_filter(*shipped).max_step_ms == 350);
}
