// corvid-stop, the unit's ExecStopPost=, end to end: corvidd drives a
// simulated Sabertooth in this process over a UNIX socket and is killed
// with SIGKILL (what a segfault, the OOM killer or a watchdog kill leave
// too: no chance to clean up); corvid-stop then runs as systemd would run
// it, with the same configuration. The Sabertooth's own timeout is set
// long (5 s) so that only corvid-stop can stop the tracks within 1 s, for
// every wiring: packetized, mixed, simplified and a v1 unit's autobaud.
// Twice: as ExecStopPost= runs it (corvidd without its stop watcher), and
// as the watcher corvidd starts at its own start.
#include "daemon_harness.hpp"
#include "remote_sabertooth.hpp"
#include "test_paths.hpp"
#include "test_support.hpp"

using namespace corvid;
using namespace corvid::test;

namespace {

struct Wiring {
  const char* name;
  std::vector<std::pair<std::string, std::string>> keys;  // line of the shipped file -> line
  sim::SimSabertooth::Mode mode;
};

}  // namespace

namespace {

std::vector<Wiring> wirings() {
  return {{"packetized", {}, sim::SimSabertooth::Mode::packetized},
          {"mixed", {{"mixed = false", "mixed = true"}}, sim::SimSabertooth::Mode::packetized},
          {"simplified",
           {{"protocol = \"packetized\"", "protocol = \"simplified\""},
            {"external_timeout = false", "external_timeout = true"}},
           sim::SimSabertooth::Mode::simplified},
          {"autobaud",
           {{"autobaud = false", "autobaud = true"}, {"external_timeout = false", "external_timeout = true"}},
           sim::SimSabertooth::Mode::packetized}};
}

std::string stop_helper_config(const Wiring& w, const std::string& port) {
  std::string config = replace(shipped_config(), "mode = \"curriculum\"", "mode = \"explore\"");
  config = replace(config, "port = \"/dev/ttyO0\"", "port = \"" + port + "\"");
  config = replace(config, "timeout_s = 1.0", "timeout_s = 5.0");
  for (const auto& [from, to] : w.keys) config = replace(config, from, to);
  return config;
}

}  // namespace

TEST_CASE("after SIGKILL the stop watcher corvidd started stops the tracks within a second, for every wiring") {
  for (const Wiring& w : wirings()) {
    INFO("wiring: " << w.name);
    const auto dir = scratch_dir(std::string("stop_watcher_") + w.name);
    RemoteSabertooth tracks(dir / "sabertooth.sock", w.mode);
    SimDaemon d(dir, stop_helper_config(w, tracks.port()), {"--real-motor-driver"}, {}, "1");
    REQUIRE(tracks.wait_for([&] { return tracks.running(); }, std::chrono::seconds(60)));
    CHECK_THAT(d.log(), Catch::Contains("waits for this corvidd's end to stop the tracks"));
    d.child->signal(SIGKILL);
    // Nothing is started after the kill: the watcher was already waiting.
    const auto stopped = tracks.time_until([&] { return !tracks.running(); }, std::chrono::seconds(5));
    REQUIRE(d.child->wait(std::chrono::seconds(20)) == 128 + SIGKILL);
    REQUIRE(stopped.has_value());
    CHECK(stopped->count() < 1000);
    CHECK_FALSE(tracks.timed_out());
    // Its whole line, not a line still being written.
    const std::string said = "corvid-stop: tracks stopped on " + tracks.port() + " (corvidd (pid ";
    CHECK(tracks.wait_for([&] { return d.log().find(said) != std::string::npos; }, std::chrono::seconds(5)));
    WARN(w.name << ": SIGKILL to stopped tracks by the stop watcher " << stopped->count() << " ms");
  }
}

TEST_CASE("after SIGKILL corvid-stop stops the tracks within a second, for every wiring") {
  for (const Wiring& w : wirings()) {
    INFO("wiring: " << w.name);
    const auto dir = scratch_dir(std::string("stop_helper_") + w.name);
    RemoteSabertooth tracks(dir / "sabertooth.sock", w.mode);
    // ExecStopPost='s run alone: no watcher.
    SimDaemon d(dir, stop_helper_config(w, tracks.port()), {"--real-motor-driver", "--no-stop-watcher"}, {}, "1");
    REQUIRE(tracks.wait_for([&] { return tracks.running(); }, std::chrono::seconds(60)));
    d.child->signal(SIGKILL);
    REQUIRE(d.child->wait(std::chrono::seconds(20)) == 128 + SIGKILL);
    // Killed while driving: without corvid-stop the tracks run on for the
    // driver's timeout (5 s here), or for ever without one.
    REQUIRE(tracks.running());
    const auto killed = std::chrono::steady_clock::now();
    Child stop({corvid::test::corvid_stop_path(), "--config", (dir / "corvid.toml").string()},
               {"SERVICE_RESULT=signal", "EXIT_CODE=killed", "EXIT_STATUS=KILL"}, dir / "stop.log");
    const auto stopped = tracks.time_until([&] { return !tracks.running(); }, std::chrono::seconds(5));
    CHECK(stop.wait(std::chrono::seconds(10)) == 0);
    const std::string said = slurp(dir / "stop.log");
    INFO(said);
    REQUIRE(stopped.has_value());
    const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - killed);
    CHECK(stopped->count() < 1000);
    CHECK_FALSE(tracks.timed_out());  // the stop, not the driver's timeout
    CHECK_THAT(said, Catch::Contains("corvid-stop: tracks stopped on " + tracks.port() +
                                     " (service result signal, killed KILL)"));
    WARN(w.name << ": SIGKILL to stopped tracks by corvid-stop " << stopped->count() << " ms (" << ms.count()
                << " ms to its exit)");
  }
}

TEST_CASE("corvid-stop says why it could not stop the tracks, and exits 1") {
  const auto dir = scratch_dir("stop_helper_missing");
  { std::ofstream(dir / "corvid.toml") << replace(shipped_config(), "/dev/ttyO0", "/dev/ttyDoesNotExist"); }
  Child stop({corvid::test::corvid_stop_path(), "--config", (dir / "corvid.toml").string(), "--within-ms", "100"}, {},
             dir / "stop.log");
  CHECK(stop.wait(std::chrono::seconds(10)) == 1);
  CHECK_THAT(slurp(dir / "stop.log"), Catch::Contains("corvid-stop: /dev/ttyDoesNotExist: No such file or directory") &&
                                          Catch::Contains("left to the motor driver's own timeout (run by hand)"));
  { std::ofstream(dir / "bad.toml") << "[devices.serial]\nbaud = \"fast\"\n"; }
  Child bad({corvid::test::corvid_stop_path(), "--config", (dir / "bad.toml").string()}, {}, dir / "bad.log");
  CHECK(bad.wait(std::chrono::seconds(10)) == 2);
  CHECK_THAT(slurp(dir / "bad.log"), Catch::Contains("bad.toml") && Catch::Contains("baud"));
}
