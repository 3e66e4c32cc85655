// What corvidd survives on the motor driver's serial link: a vanished
// port, and signals, including the SIGKILL only the Sabertooth's own
// serial timeout can answer.
#include "fault_support.hpp"
#include "remote_sabertooth.hpp"

using namespace corvid;
using namespace corvid::test;

TEST_CASE("a vanished motor driver port is reconnected; meanwhile the Sabertooth's own timeout stops the tracks") {
  const auto dir = scratch_dir("faults_serial");
  SimDaemon d(dir, explore_config());
  json s = d.status_when([](const json& j) { return j["devices"]["simulated_robot"]["motor_outputs"][0] != 0.0; });
  const int connection = s["devices"]["motor_driver"]["connection"].get<int>();
  REQUIRE(d.ask(R"({"request":"fault","device":"motor_driver","fault":"unplugged"})")["ok"] == true);
  s = d.status_when([](const json& j) { return j["devices"]["motor_driver"]["open"] == false; });
  REQUIRE(s["devices"]["motor_driver"]["open"] == false);
  // No command reaches it now: after its serial timeout (1 s of robot time)
  // the driver itself stops both motors.
  s = d.status_when([](const json& j) { return j["devices"]["simulated_robot"]["serial_timed_out"] == true; });
  CHECK(s["devices"]["simulated_robot"]["serial_timed_out"] == true);
  CHECK(s["devices"]["simulated_robot"]["motor_outputs"][0] == 0.0);
  CHECK(s["devices"]["simulated_robot"]["motor_outputs"][1] == 0.0);
  s = d.status_when([](const json& j) { return j["devices"]["motor_driver"]["reconnect_attempts"].get<int>() >= 2; });
  CHECK(s["devices"]["motor_driver"]["reconnect_attempts"].get<int>() >= 2);
  // The loop goes on stepping without its motor driver, and the tracks stay stopped.
  on_new_statuses(d, 3, [](const json& j) {
    CHECK(j["devices"]["simulated_robot"]["motor_outputs"][0] == 0.0);
    CHECK(j["devices"]["simulated_robot"]["motor_outputs"][1] == 0.0);
  });

  REQUIRE(d.ask(R"({"request":"fault","device":"motor_driver","fault":"none"})")["ok"] == true);
  s = d.status_when(
      [&](const json& j) {
        return j["devices"]["motor_driver"]["open"] == true &&
               j["devices"]["motor_driver"]["connection"].get<int>() > connection &&
               j["devices"]["simulated_robot"]["serial_timed_out"] == false;
      },
      std::chrono::seconds(60));
  CHECK(s["devices"]["motor_driver"]["open"] == true);
  CHECK(s["devices"]["motor_driver"]["connection"].get<int>() > connection);
  CHECK(s["devices"]["simulated_robot"]["serial_timed_out"] == false);
  check_kept_period(s);
  CHECK(d.stop() == 0);
}

TEST_CASE("SIGTERM and SIGINT write the stop; after SIGKILL the Sabertooth stops by its serial timeout") {
  const std::string config = replace(explore_config(), "port = \"/dev/ttyO0\"", "port = \"PORT\"");
  for (int sig : {SIGTERM, SIGINT, SIGKILL}) {
    INFO("signal " << sig);
    const auto dir = scratch_dir("faults_signal_" + std::to_string(sig));
    RemoteSabertooth tracks(dir / "sabertooth.sock");
    // Without the stop watcher, which would write the stop after SIGKILL.
    SimDaemon d(dir, replace(config, "PORT", tracks.port()), {"--real-motor-driver", "--no-stop-watcher"});
    // Driving: exploration has commanded some motion.
    REQUIRE(
        tracks.wait_for([&] { return tracks.motor(1) != 0.0F || tracks.motor(2) != 0.0F; }, std::chrono::seconds(60)));
    d.child->signal(sig);
    const int code = d.child->wait(std::chrono::seconds(20));
    if (sig == SIGKILL) {
      CHECK(code == 128 + SIGKILL);
      // Nothing told the driver to stop; the timeout corvidd sends with
      // every command (timeout_s = 1.0) does.
      CHECK(tracks.wait_for([&] { return tracks.timed_out(); }, std::chrono::seconds(5)));
      CHECK(tracks.motor(1) == 0.0F);
      CHECK(tracks.motor(2) == 0.0F);
    } else {
      CHECK(code == 0);
      // Stopped by command, well before any timeout.
      CHECK_FALSE(tracks.timed_out());
      CHECK(tracks.motor(1) == 0.0F);
      CHECK(tracks.motor(2) == 0.0F);
      CHECK_THAT(d.log(), Catch::Contains("tracks stopped"));
    }
  }
}
