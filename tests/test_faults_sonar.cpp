// What corvidd survives at a sonar: NACKs, silence, a stuck or unplugged
// sonar, and one whose readings the residual monitor doubts.
#include "fault_support.hpp"
#include "test_support.hpp"

#include "corvid/model_file.hpp"
#include "corvid/rng.hpp"
#include "test_paths.hpp"

#include <algorithm>

using namespace corvid;
using namespace corvid::test;

TEST_CASE(
    "a sonar that NACKs, hears nothing, sticks or disappears is reported, a failed one blocks motion towards it, and "
    "each comes back without a restart") {
  const auto dir = scratch_dir("faults_sonar");
  SimDaemon d(dir, explore_config());
  struct Case {
    std::string request;
    std::string status;  // what the sonar reports while faulted
    bool blocks_forward;
  };
  // A no-echo is not a failure: open space ahead sounds the same. The
  // governor holds the last reading for safety.no_echo_hold_s and then lets
  // the robot go (tests/test_safety.cpp); it must not halt the robot.
  const std::vector<Case> cases{
      {R"({"request":"fault","device":"sonar","position":0,"fault":"nack"})", "failed", true},
      {R"({"request":"fault","device":"sonar","position":0,"fault":"no_echo"})", "no_echo", false},
      {R"({"request":"fault","device":"sonar","position":0,"fault":"stuck","cm":123})", "stuck", true},
      {R"({"request":"fault","device":"sonar","position":0,"fault":"unplugged"})", "failed", true},
  };
  for (const Case& c : cases) {
    INFO(c.request);
    REQUIRE(d.ask(c.request)["ok"] == true);
    json s = d.status_when([&](const json& j) {
      return j["devices"]["sonars"][0]["status"] == c.status && j["last_step"]["status"][0] == c.status;
    });
    REQUIRE(s["devices"]["sonars"][0]["status"] == c.status);
    CHECK(s["devices"]["sonars"][0]["fault"] != "none");
    // Sonar 0 looks ahead: whatever the exploration picks, the governor
    // does not let the robot drive forward into what it cannot see.
    // The fault stays until cleared, and so does the sonar's status.
    on_new_statuses(d, 10, [&](const json& j) {
      CHECK(j["last_step"]["status"][0] == c.status);
      if (c.blocks_forward) CHECK(j["last_step"]["motors"][0].get<double>() <= 0.0);
      CHECK(j["last_step"]["halted"] == false);
    });
    REQUIRE(d.ask(R"({"request":"fault","device":"sonar","position":0,"fault":"none"})")["ok"] == true);
    s = d.status_when([](const json& j) {
      return j["devices"]["sonars"][0]["status"] == "ok" && j["last_step"]["status"][0] == "ok";
    });
    CHECK(s["devices"]["sonars"][0]["status"] == "ok");
    CHECK(s["last_step"]["halted"] == false);
  }
  const json s = d.status();
  check_kept_period(s);
  CHECK(s["devices"]["sonars"][0]["errors"].get<int>() > 0);
  CHECK_THAT(d.log(), Catch::Contains("injecting fault: sonar nack at position 0"));
  CHECK(d.stop() == 0);
}

TEST_CASE("corvidd reports a suspect sonar once when it starts, shows it in status, and a new model ends it once") {
  const auto dir = with_two_models("faults_suspect", 5);
  // A random model misses by decimetres; judged against a one-step
  // baseline at the sonar's own 1 cm resolution, the sonars it watches are
  // soon suspect: the robot's model, not its sonars, is what is wrong here,
  // but the daemon's side (log, status, a model swap) is the same.
  std::string config = replace(explore_config(), "fault_detection = false", "fault_detection = true");
  config = replace(config, "fault_warmup_steps = 300", "fault_warmup_steps = 1");
  // Never cleared by the monitor here: only the model swap may end it.
  config = replace(config, "fault_clear_after_steps = 30", "fault_clear_after_steps = 1000000");
  SimDaemon d(dir, config, {}, {}, "max");
  const json before = d.status_when([](const json& j) { return !j["fault_detection"]["suspect"].empty(); });
  REQUIRE_FALSE(before["fault_detection"]["suspect"].empty());
  CHECK(before["fault_detection"]["model_changes"] == 0);
  const int sonar = before["fault_detection"]["suspect"][0].get<int>();
  CHECK(before["devices"]["sonars"][sonar]["suspect"] == true);
  const std::string started = "sonar " + std::to_string(sonar) + " suspect: ";
  const std::string ended = "sonar " + std::to_string(sonar) + " no longer suspect";
  // The log writer drains the loop's reports on its own thread, after status saw them.
  auto logged = [&](const std::string& line) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (count_of(d.log(), line) == 0 && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return count_of(d.log(), line);
  };
  REQUIRE(logged(started) >= 1);
  // A hundred steps later it is still suspect and was told once.
  const auto steps = before["steps"].get<std::int64_t>();
  const json later = d.status_when([&](const json& j) { return j["steps"].get<std::int64_t>() > steps + 100; });
  const json& still = later["fault_detection"]["suspect"];
  CHECK(std::find(still.begin(), still.end(), json(sonar)) != still.end());
  CHECK(count_of(d.log(), started) == 1);
  CHECK(count_of(d.log(), ended) == 0);
  // For a person: the sonar's line and the faults.
  const std::string summary =
      output_of({corvid::test::corvidctl_path(), "--socket", (dir / "control.sock").string(), "status"});
  CHECK_THAT(summary, Catch::Contains(": suspect ") && Catch::Contains("sonar " + std::to_string(sonar) + " suspect"));

  // The previous model takes over: the loop forgets the baselines and the
  // suspicion ends, once.
  REQUIRE(d.ask(R"({"request":"model_rollback"})")["ok"] == true);
  const json after = d.status_when([](const json& j) { return j["fault_detection"]["model_changes"] == 1; });
  CHECK(after["fault_detection"]["model_changes"] == 1);
  REQUIRE(logged(ended) >= 1);
  const std::string log = d.log();
  // Told once each way for this episode: one start before its end (a new
  // episode under the new model may follow, told once again).
  const std::string first_episode = log.substr(0, log.find(ended));
  CHECK(count_of(first_episode, started) == 1);
  CHECK(count_of(log, ended) <= count_of(log, started));
  CHECK(d.stop() == 0);
}
