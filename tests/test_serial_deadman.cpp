// The dead-man end to end: corvidd --sim drives a simulated Sabertooth in
// this process over a UNIX socket, on the wall clock, at the robot's own
// pace (time scale 1). corvidd is killed with SIGKILL, once after a plain
// run and once after the motor driver lost power while corvidd drove; the
// time from the kill to stopped tracks is measured and reported.
#include "daemon_harness.hpp"
#include "remote_sabertooth.hpp"
#include "test_support.hpp"

using namespace corvid;
using namespace corvid::test;

TEST_CASE("after SIGKILL the tracks stop within the serial timeout, also after the motor driver lost power") {
  std::string config = replace(shipped_config(), "mode = \"curriculum\"", "mode = \"explore\"");
  config = replace(config, "port = \"/dev/ttyO0\"", "port = \"PORT\"");
  for (bool power_cycled : {false, true}) {
    INFO("power cycled: " << power_cycled);
    const auto dir = scratch_dir(power_cycled ? "deadman_power_cycled" : "deadman");
    RemoteSabertooth tracks(dir / "sabertooth.sock");
    // The driver's own timeout alone: no stop watcher.
    SimDaemon d(dir, replace(config, "PORT", tracks.port()), {"--real-motor-driver", "--no-stop-watcher"}, {}, "1");
    REQUIRE(tracks.time_until([&] { return tracks.running(); }, std::chrono::seconds(60)));
    if (power_cycled) {
      // A brownout of the Sabertooth alone: corvidd's port stays open and
      // it cannot tell; the driver forgets its timeout.
      tracks.power_cycle();
      REQUIRE(tracks.timeout_units() == 0);
      REQUIRE(tracks.time_until([&] { return tracks.running(); }, std::chrono::seconds(60)));
    }
    CHECK(tracks.timeout_units() == 10);
    d.child->signal(SIGKILL);
    const auto stopped = tracks.time_until([&] { return !tracks.running(); }, std::chrono::seconds(5));
    CHECK(d.child->wait(std::chrono::seconds(20)) == 128 + SIGKILL);
    REQUIRE(stopped.has_value());
    // timeout_s = 1.0, counted from the last command (at most a step before
    // the kill), plus this poll's millisecond.
    CHECK(stopped->count() <= 1100);
    WARN("SIGKILL to stopped tracks" << (power_cycled ? " after a motor driver power cycle" : "") << ": "
                                     << stopped->count() << " ms");
  }
}
