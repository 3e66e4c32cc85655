// The standstill detector through corvidd: a robot that stands blocked
// while asked to drive is reported in status, corvidctl and the journal,
// and corvidctl forget (with the sonars hearing the room again) frees it.
#include "daemon_harness.hpp"
#include "test_paths.hpp"
#include "test_support.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <fstream>
#include <string>

using namespace corvid::test;
using nlohmann::json;

TEST_CASE("corvidd says when the robot stands blocked, and again when forget and the room free it") {
  const auto dir = scratch_dir("daemon_blocked");
  SimDaemon d(dir, shipped_config());
  // Every sonar stuck on an echo just past its minimum range: a box round
  // the body, in which the governor lets the robot turn but not advance.
  auto stick = [&](const char* fault) {
    for (int p = 0; p < 8; ++p) {
      json f{{"request", "fault"}, {"device", "sonar"}, {"fault", fault}, {"position", p}, {"cm", 17}};
      REQUIRE(d.ask(f.dump())["ok"] == true);
    }
  };
  stick("stuck");
  const json blocked = d.status_when([](const json& s) { return s.value("blocked_s", 0.0) >= 10.0; });
  REQUIRE(blocked.value("blocked_s", 0.0) >= 10.0);
  CHECK(d.log_shows("blocked for 10 s: asked to drive, the governor allows no advance"));
  const std::string summary =
      output_of({corvid::test::corvidctl_path(), "--socket", (dir / "control.sock").string(), "status"});
  CHECK_THAT(summary, Catch::Contains("    Blocked: ") && Catch::Contains("Faults: blocked for "));

  stick("none");
  REQUIRE(d.ask(R"({"request":"forget"})")["ok"] == true);
  CHECK(d.log_shows("to forget what the governor remembers of the room"));
  const json moving = d.status_when([](const json& s) { return s.value("blocked_s", 1.0) == 0.0; });
  CHECK(moving.value("blocked_s", 1.0) == 0.0);
  CHECK(d.log_shows("no longer blocked: advancing again after "));
  CHECK(d.stop() == 0);
}

TEST_CASE("corvidd escapes a deadlock: blocked, it backs out over the ground it came by, and says so") {
  const auto dir = scratch_dir("daemon_escape");
  // An open 8 m room: whatever the robot drove over, the back pair hears
  // nothing near behind it.
  { std::ofstream(dir / "open.toml") << "name = \"open\"\n[[walls]]\npoints = [[0,0],[8,0],[8,8],[0,8]]\n"; }
  SimDaemon d(dir, shipped_config(), {}, {}, "10", dir / "open.toml");
  auto sonar = [&](int position, const char* fault, int cm) {
    json f{{"request", "fault"}, {"device", "sonar"}, {"fault", fault}, {"position", position}, {"cm", cm}};
    REQUIRE(d.ask(f.dump())["ok"] == true);
  };
  // A box at the front right: 25 cm ahead of sonar 0, inside the minimum
  // of the right-side pair, whose side offset bounds backing too.
  auto box = [&](bool on) {
    sonar(0, on ? "stuck" : "none", 25);
    sonar(1, on ? "stuck" : "none", 8);
    sonar(2, on ? "stuck" : "none", 8);
  };
  // The curriculum's exploration sometimes ends a drive backing, with no
  // driven ground behind it: then the box holds it, and it is freed to
  // drive a while before the next try.
  json escaped = json::object();
  for (int attempt = 0; attempt < 5 && escaped.value("escapes", 0) == 0; ++attempt) {
    const int from = d.status().value("steps", 0);
    d.status_when([from](const json& s) { return s.value("steps", 0) >= from + 60; });
    box(true);
    escaped = d.status_when([](const json& s) { return s.value("escapes", 0) >= 1; }, std::chrono::seconds(3));
    if (escaped.value("escapes", 0) == 0) box(false);
  }
  REQUIRE(escaped.value("escapes", 0) >= 1);
  CHECK(d.log_shows("backing out over the ground it came by (safety.escape_after_s)"));
  // It backs, it stops where its own ground ends (or it escapes again);
  // once the box is gone it drives on.
  box(false);
  const json free =
      d.status_when([](const json& s) { return s.value("blocked_s", 1.0) == 0.0 && !s.value("escaping", true); });
  CHECK(free.value("blocked_s", 1.0) == 0.0);
  CHECK(d.stop() == 0);
}

TEST_CASE("corvidd finds a stalled drive from its readings, refuses that way and says so") {
  const auto dir = scratch_dir("daemon_stall");
  { std::ofstream(dir / "open.toml") << "name = \"open\"\n[[walls]]\npoints = [[0,0],[8,0],[8,8],[0,8]]\n"; }
  SimDaemon d(dir, shipped_config(), {}, {}, "10", dir / "open.toml");
  d.status_when([](const json& s) { return s.value("steps", 0) >= 30; });
  REQUIRE(d.status().value("stalls", -1) == 0);
  // The tracks take their power, the body stays where it is: whatever the
  // planner drives straight, no sonar sees the room move.
  REQUIRE(d.ask(R"({"request":"fault","device":"motor_driver","fault":"stall"})")["ok"] == true);
  const json stalled = d.status_when([](const json& s) { return s.value("stalls", 0) >= 1; });
  REQUIRE(stalled.value("stalls", 0) >= 1);
  CHECK(d.log_shows("no sonar saw the room move; that way is refused until the robot has moved 0.10 m"));
  REQUIRE(d.ask(R"({"request":"fault","device":"motor_driver","fault":"none"})")["ok"] == true);
  // Moving again, it finds no more stalls than it had.
  const int found = d.status().value("stalls", 0);
  const int from = d.status().value("steps", 0);
  const json later = d.status_when([from](const json& s) { return s.value("steps", 0) >= from + 100; });
  CHECK(later.value("stalls", 0) <= found + 1);
  CHECK(d.stop() == 0);
}
