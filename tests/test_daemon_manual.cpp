// Manual mode through corvidd and corvidctl drive (issue 41): a person's
// command drives the tracks, the governor still has the last word, the
// dead-man stops them 0.5 s after the last command, the frames are logged
// as manual, and a restart never comes back in a person's hands.
#include "daemon_harness.hpp"
#include "test_paths.hpp"
#include "test_support.hpp"

#include "corvid/experience_log.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <string>
#include <thread>

using namespace corvid::test;
using nlohmann::json;

namespace {

// The last step's governed motors: 0 forward, 1 turn.
double step_motor(const json& status, int which) {
  const json step = status.value("last_step", json::object());
  return step.contains("motors") ? step["motors"][which].get<double>() : -9.0;
}

// Standing at the arena's centre-west start, a leg 0.4 m ahead: the
// governor lets it turn, not advance.
std::string standing_config() {
  return replace(shipped_config(), "mode = \"curriculum\"", "mode = \"paused\"");
}

std::string step_mode(const json& status) {
  return status.value("last_step", json::object()).value("mode", "");
}

}  // namespace

TEST_CASE("corvidd driven by hand: governed, stopped by the dead-man, logged as manual, never resumed by hand") {
  const auto dir = scratch_dir("daemon_manual");
  {
    SimDaemon d(dir, standing_config());
    const json refused = d.ask(R"({"request":"drive","forward":0.5,"turn":0})");
    CHECK(refused["ok"] == false);
    CHECK_THAT(refused.value("error", ""), Catch::Contains("drive needs manual mode"));
    CHECK_THAT(d.ask(R"({"request":"drive","forward":1.5,"turn":0})").value("error", ""),
               Catch::Contains("a number in [-1, 1]"));
    REQUIRE(d.ask(R"({"request":"set_mode","mode":"manual"})")["ok"] == true);
    // Standing until asked: manual mode begins with no command.
    const json standing = d.status_when([](const json& s) { return step_mode(s) == "manual"; });
    CHECK(step_motor(standing, 0) == 0.0);
    CHECK(step_motor(standing, 1) == 0.0);

    // Driven while the requests keep coming.
    auto last_sent = std::chrono::steady_clock::now();
    auto drive_for = [&](double forward, double turn, std::chrono::milliseconds how_long) {
      const auto until = std::chrono::steady_clock::now() + how_long;
      json last;
      while (std::chrono::steady_clock::now() < until) {
        REQUIRE(d.ask(json{{"request", "drive"}, {"forward", forward}, {"turn", turn}}.dump())["ok"] == true);
        last_sent = std::chrono::steady_clock::now();
        last = d.status();
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
      return last;
    };
    const json moving = drive_for(0.0, 0.5, std::chrono::milliseconds(800));
    CHECK(step_motor(moving, 1) > 0.0);
    CHECK(step_motor(moving, 1) <= 0.5);
    CHECK(moving["manual"]["turn"].get<double>() == 0.5);
    // The dead-man: nothing more, and the loop stops the tracks itself.
    const json stopped = d.status_when([](const json& s) { return step_motor(s, 1) == 0.0; }, std::chrono::seconds(3));
    const double latency_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - last_sent).count();
    std::printf("dead-man: the tracks stopped %.3f s after the last drive request\n", latency_s);
    CHECK(step_motor(stopped, 1) == 0.0);
    CHECK(latency_s >= 0.45);
    CHECK(latency_s < 1.0);
    CHECK(stopped["manual"]["deadman_stopped"] == true);

    // The governor's word is the last: an echo 20 cm ahead allows no advance.
    for (int p : {0, 7}) {
      json f{{"request", "fault"}, {"device", "sonar"}, {"fault", "stuck"}, {"position", p}, {"cm", 20}};
      REQUIRE(d.ask(f.dump())["ok"] == true);
    }
    d.status_when([](const json& s) { return s["last_step"]["distances_m"][0].get<double>() < 0.25; });
    const json held = drive_for(1.0, 0.0, std::chrono::milliseconds(500));
    CHECK(step_motor(held, 0) <= 0.0);
    CHECK(held["manual"]["forward"].get<double>() == 1.0);
    CHECK(d.stop() == 0);
  }
  // Every manual step is in the log as manual, the driven ones with their motion.
  auto reader = corvid::ExperienceLogReader::open((dir / "state" / "experience").string());
  REQUIRE(reader);
  int manual = 0, driven = 0;
  for (corvid::ExperienceRecord r; reader->next(r);) {
    if (r.mode != corvid::ControlMode::manual) continue;
    ++manual;
    driven += r.frame.motors.turn > 0.0F ? 1 : 0;
  }
  CHECK(manual > 10);
  CHECK(driven > 0);
  // Stopped in manual mode, it starts paused: no file or restart hands a
  // robot to a person who is not there.
  SimDaemon again(dir, standing_config());
  CHECK(again.status().value("mode", "") == "paused");
  CHECK(again.stop() == 0);
}

TEST_CASE("corvidctl drive: keys in, manual mode while it runs, paused when it leaves") {
  const auto dir = scratch_dir("daemon_manual_ctl");
  SimDaemon d(dir, standing_config());
  const std::string socket = (dir / "control.sock").string();
  // d (turn right), then six beats of 0.15 s holding it, then the end.
  const auto [out, rc] = run_program(
      {corvid::test::corvidctl_path(), "--socket", socket, "drive", "--speed", "0.4", "--keys", "d......"}, true);
  CHECK(rc == 0);
  CHECK_THAT(out, Catch::Contains("manual mode: w/s forward/back"));
  CHECK_THAT(out, Catch::Contains("turn +0.40"));
  CHECK_THAT(out, Catch::EndsWith("paused\n"));
  CHECK(d.status().value("mode", "") == "paused");
  CHECK(d.log_shows("mode set to manual by"));
  CHECK(d.stop() == 0);
  auto reader = corvid::ExperienceLogReader::open((dir / "state" / "experience").string());
  REQUIRE(reader);
  float fastest = 0.0F;
  for (corvid::ExperienceRecord r; reader->next(r);) {
    if (r.mode == corvid::ControlMode::manual) fastest = std::max(fastest, r.frame.motors.turn);
  }
  CHECK(fastest > 0.0F);
  CHECK(fastest <= 0.4F);
}
