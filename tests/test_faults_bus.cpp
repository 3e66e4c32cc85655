// What corvidd survives on the I2C bus: a bus that stops answering
// altogether, reopened with backoff while the tracks stay stopped.
#include "fault_support.hpp"

using namespace corvid;
using namespace corvid::test;

TEST_CASE(
    "when the whole I2C bus fails the tracks stop within one step, the bus is reopened with backoff, and "
    "service resumes by itself") {
  const auto dir = scratch_dir("faults_bus");
  SimDaemon d(dir, explore_config());
  // Let the robot get going first.
  d.status_when([](const json& j) { return j["devices"]["simulated_robot"]["motor_outputs"][0] != 0.0; });
  REQUIRE(d.ask(R"({"request":"fault","device":"bus","fault":"stuck"})")["ok"] == true);
  json s = d.status_when([](const json& j) { return j["last_step"]["halted"] == true; });
  REQUIRE(s["last_step"]["halted"] == true);
  // The fault lands at a step boundary, after step N; step N + 1, the
  // first to read the dead bus, is the one that stops.
  const auto after = s["devices"]["bus"]["fault_after_step"].get<std::int64_t>();
  CHECK(after > 0);
  CHECK(s["devices"]["bus"]["first_halted_step"].get<std::int64_t>() == after + 1);
  CHECK(s["last_step"]["motors"][0] == 0.0);
  CHECK(s["last_step"]["motors"][1] == 0.0);
  s = d.status_when([](const json& j) { return j["devices"]["simulated_robot"]["motor_outputs"][0] == 0.0; });
  CHECK(s["devices"]["simulated_robot"]["motor_outputs"][0] == 0.0);
  CHECK(s["devices"]["simulated_robot"]["motor_outputs"][1] == 0.0);
  // Backoff: the wait between reopens doubles (1, 2, 4, 8, 16 cycles), so
  // the sixth comes 36 failing cycles after the first (cycles 3, 5, 8, 13,
  // 22, 39); a fixed retry every 4 cycles would bring it after 20, every
  // 5 after 25. Every step of a dead bus is a halted one.
  s = d.status_when([](const json& j) { return j["devices"]["bus"]["reopens"].get<int>() >= 1; });
  const auto first_reopen_step = s["halted_steps"].get<std::int64_t>();
  s = d.status_when([](const json& j) { return j["devices"]["bus"]["reopens"].get<int>() >= 6; });
  CHECK(s["devices"]["bus"]["down"] == true);
  CHECK(s["halted_steps"].get<std::int64_t>() - first_reopen_step >= 30);
  on_new_statuses(d, 5, [](const json& j) { CHECK(j["last_step"]["motors"][0] == 0.0); });

  REQUIRE(d.ask(R"({"request":"fault","device":"bus","fault":"none"})")["ok"] == true);
  s = d.status_when(
      [](const json& j) { return j["devices"]["bus"]["down"] == false && j["last_step"]["halted"] == false; },
      std::chrono::seconds(60));
  CHECK(s["devices"]["bus"]["down"] == false);
  CHECK(s["last_step"]["halted"] == false);
  for (int i = 0; i < 8; ++i) CHECK(s["last_step"]["status"][i] != "failed");
  check_kept_period(s);
  // The driver's own reports, once each: not corvidd's "injecting fault" line.
  const std::string log = d.log();
  CHECK_THAT(log, Catch::Contains("sim-i2c: no sonar has answered for 3 cycles; reopening the bus with backoff"));
  CHECK_THAT(log, Catch::Contains("sim-i2c: sonars answering again (after "));
  CHECK(d.stop() == 0);
}
