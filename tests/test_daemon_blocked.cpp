// The standstill detector through corvidd: a robot that stands blocked
// while asked to drive is reported in status, corvidctl and the journal,
// and corvidctl forget (with the sonars hearing the room again) frees it.
#include "daemon_harness.hpp"
#include "test_paths.hpp"
#include "test_support.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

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
