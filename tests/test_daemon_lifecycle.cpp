// corvidd's starts and stops: one daemon per state directory, every start
// disarmed unless it may arm (and why not), a restart of an armed robot in
// the mode the operator had set, and the signals taken on one thread.
#include "daemon_harness.hpp"
#include "test_paths.hpp"
#include "test_support.hpp"

#include <catch2/catch.hpp>

#include <cstdlib>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>

using namespace corvid::test;

namespace {

std::vector<std::string> sim_args(const fs::path& dir) {
  return {corvid::test::corvidd_path(),
          "--config",
          (dir / "corvid.toml").string(),
          "--sim",
          std::string(corvid::test::source_dir()) + "/worlds/thesis-arena.toml",
          "--time-scale",
          "10",
          "--state-dir",
          (dir / "state").string(),
          "--socket",
          (dir / "control.sock").string()};
}

// SigBlk or SigCgt of /proc/PID/task/TID/status; nothing when the thread
// ended between the listing and the read (a finished training's thread).
std::optional<unsigned long long> signal_mask(const fs::path& task_status, const std::string& field) {
  std::ifstream in(task_status);
  if (!in) return std::nullopt;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(field + ":", 0) == 0) return std::strtoull(line.c_str() + field.size() + 1, nullptr, 16);
  }
  return std::nullopt;
}

unsigned long long bit(int signal) {
  return 1ULL << static_cast<unsigned>(signal - 1);
}

}  // namespace

TEST_CASE("a second corvidd on the same state directory refuses, names the first, and leaves its socket alone") {
  const auto dir = scratch_dir("lifecycle_second");
  SimDaemon first(dir, shipped_config());
  const auto steps = first.status()["steps"].get<std::int64_t>();
  Child second(sim_args(dir), {}, dir / "second.log");
  CHECK(second.wait(std::chrono::seconds(20)) == 1);
  const std::string said = slurp(dir / "second.log");
  CHECK_THAT(said, Catch::Contains("refusing to start: another corvidd (pid " + std::to_string(first.child->pid()) +
                                   ") holds " + (dir / "state" / "corvidd.lock").string()));
  // The first one's socket is still its own: a new client reaches it.
  Client again(dir / "control.sock");
  REQUIRE(again.connected());
  const json s = again.ask(R"({"request":"status"})");
  CHECK(s["ok"] == true);
  CHECK(s["steps"].get<std::int64_t>() >= steps);
  CHECK(first.stop() == 0);
}

TEST_CASE(
    "after an unclean end corvidd starts disarmed and says why, --arm or not; a restart of an armed robot comes back "
    "armed") {
  const auto dir = scratch_dir("lifecycle_unclean");
  {
    SimDaemon d(dir, shipped_config());
    CHECK(d.status()["mode"] == "curriculum");
    CHECK(d.status()["armed"] == true);
    CHECK(d.status()["disarmed_reason"].is_null());
    REQUIRE(d.ask(R"({"request":"set_mode","mode":"goal"})")["ok"] == true);
    // A crash or a watchdog kill: no chance to clean up.
    d.child->signal(SIGKILL);
    CHECK(d.child->wait(std::chrono::seconds(10)) == 128 + SIGKILL);
  }
  {
    SimDaemon d(dir, shipped_config());  // --arm: not after an unclean end
    const json s = d.status();
    CHECK(s["armed"] == false);
    REQUIRE(s["disarmed_reason"].is_string());
    CHECK_THAT(s["disarmed_reason"].get<std::string>(), Catch::Contains("did not stop cleanly"));
    CHECK_THAT(d.notify.received, Catch::Contains("STATUS=not armed: the last run (pid "));
    CHECK_THAT(d.log(), Catch::Contains("starting not armed: the last run (pid "));
    const json later = d.status_when([](const json& j) { return j.contains("last_step"); });
    CHECK(later["last_step"]["motors"][0] == 0.0);
    CHECK(later["last_step"]["motors"][1] == 0.0);
    CHECK(later["last_step"]["mode"] == "paused");
    // A mode is not an arm: the robot still stands.
    REQUIRE(d.ask(R"({"request":"set_mode","mode":"goal"})")["ok"] == true);
    CHECK(d.status()["armed"] == false);
    // The operator decides; the reason goes.
    REQUIRE(d.ask(R"({"request":"arm"})")["ok"] == true);
    CHECK(d.status()["armed"] == true);
    CHECK(d.status()["disarmed_reason"].is_null());
    CHECK(d.stop() == 0);
  }
  {
    // A clean stop of an armed robot and a start in the same boot (a
    // systemctl restart): armed without --arm, in the operator's mode.
    SimDaemon d(dir, shipped_config(), {}, {}, "10", {}, false);
    CHECK(d.status()["mode"] == "goal");
    CHECK(d.status()["armed"] == true);
    CHECK(d.stop() == 0);
  }
  {
    // The configuration's mode changed since that stop: the file wins.
    SimDaemon d(dir, replace(shipped_config(), "mode = \"curriculum\"", "mode = \"explore\""), {}, {}, "10", {}, false);
    CHECK(d.status()["mode"] == "explore");
    CHECK(d.stop() == 0);
  }
  {
    // A new boot: /run is empty, so the same clean stop starts disarmed.
    fs::remove(dir / "corvidd.boot");
    SimDaemon d(dir, shipped_config(), {}, {}, "10", {}, false);
    CHECK(d.status()["armed"] == false);
    CHECK_THAT(d.status()["disarmed_reason"].get<std::string>(), Catch::Contains("a new boot"));
    CHECK(d.stop() == 0);
  }
}

TEST_CASE("a first start stands disarmed in curriculum mode until arm; disarm stops it; reload and resume never arm") {
  const auto dir = scratch_dir("lifecycle_first");
  SimDaemon d(dir, shipped_config(), {}, {}, "10", {}, false);
  json s = d.status();
  CHECK(s["armed"] == false);
  CHECK(s["disarmed_reason"] == "not armed: a first start; corvidctl arm drives");
  CHECK_THAT(d.notify.received, Catch::Contains("STATUS=not armed: a first start"));
  const auto steps_past = [](std::int64_t n) {
    return [n](const json& j) { return j["steps"].get<std::int64_t>() >= n && j.contains("last_step"); };
  };
  s = d.status_when(steps_past(10));
  CHECK(s["last_step"]["motors"] == json::array({0.0, 0.0}));
  CHECK(s["last_step"]["mode"] == "paused");
  // A reload that changes the mode, and a resume: still disarmed.
  { std::ofstream(dir / "corvid.toml") << replace(shipped_config(), "mode = \"curriculum\"", "mode = \"explore\""); }
  REQUIRE(d.ask(R"({"request":"reload"})")["ok"] == true);
  const json resumed = d.ask(R"({"request":"resume"})");
  CHECK(resumed["ok"] == true);
  CHECK(resumed["armed"] == false);
  CHECK_THAT(resumed["note"].get<std::string>(), Catch::Contains("not armed: a first start"));
  s = d.status_when(steps_past(s["steps"].get<std::int64_t>() + 5));
  CHECK(s["armed"] == false);
  CHECK(s["mode"] == "explore");
  CHECK(s["last_step"]["motors"] == json::array({0.0, 0.0}));
  // Armed, exploration moves the tracks.
  REQUIRE(d.ask(R"({"request":"arm"})")["ok"] == true);
  s = d.status_when([](const json& j) {
    return j.contains("last_step") && j["last_step"]["motors"] != json::array({0.0, 0.0});
  });
  CHECK(s["last_step"]["motors"] != json::array({0.0, 0.0}));
  CHECK(s["last_step"]["mode"] == "explore");
  CHECK_THAT(d.log(), Catch::Contains("armed by "));
  // Disarmed: the tracks stop at the next step and stay stopped.
  REQUIRE(d.ask(R"({"request":"disarm"})")["ok"] == true);
  s = d.status();
  CHECK(s["armed"] == false);
  CHECK_THAT(s["disarmed_reason"].get<std::string>(), Catch::Contains("not armed: disarmed by "));
  s = d.status_when(steps_past(s["steps"].get<std::int64_t>() + 3));
  CHECK(s["last_step"]["motors"] == json::array({0.0, 0.0}));
  CHECK(d.stop() == 0);
  // Stopped disarmed: the next start in this boot has nothing to resume.
  CHECK(slurp(dir / "corvidd.boot") == "disarmed\n");
}

TEST_CASE("a reload does not end an operator's pause: the file's new mode waits for resume") {
  const auto dir = scratch_dir("lifecycle_pause_reload");
  SimDaemon d(dir, shipped_config());
  REQUIRE(d.ask(R"({"request":"pause"})")["ok"] == true);
  { std::ofstream(dir / "corvid.toml") << replace(shipped_config(), "mode = \"curriculum\"", "mode = \"explore\""); }
  REQUIRE(d.ask(R"({"request":"reload"})")["ok"] == true);
  CHECK(d.status()["mode"] == "paused");
  CHECK_THAT(d.log(), Catch::Contains("controller.mode explore not applied while paused with corvidctl"));
  REQUIRE(d.ask(R"({"request":"resume"})")["ok"] == true);
  CHECK(d.status()["mode"] == "explore");
  // Paused again and restarted (armed, in this boot): still the
  // operator's pause, so a reload that changes the mode waits again.
  REQUIRE(d.ask(R"({"request":"pause"})")["ok"] == true);
  CHECK(d.stop() == 0);
  SimDaemon again(dir, replace(shipped_config(), "mode = \"curriculum\"", "mode = \"explore\""), {}, {}, "10", {},
                  false);
  CHECK(again.status()["armed"] == true);
  CHECK(again.status()["mode"] == "paused");
  { std::ofstream(dir / "corvid.toml") << replace(shipped_config(), "mode = \"curriculum\"", "mode = \"goal\""); }
  REQUIRE(again.ask(R"({"request":"reload"})")["ok"] == true);
  CHECK(again.status()["mode"] == "paused");
  CHECK(again.stop() == 0);
}

TEST_CASE("a boot record that can be neither read nor written starts disarmed even with --arm") {
  const auto dir = scratch_dir("lifecycle_unrecorded");
  // A directory in its place (test_arming has the write failing alone).
  fs::create_directories(dir / "corvidd.boot" / "x");
  SimDaemon d(dir, shipped_config());
  const json s = d.status();
  CHECK(s["armed"] == false);
  CHECK_THAT(s["disarmed_reason"].get<std::string>(), Catch::Contains("record of the last run is unreadable"));
  CHECK(d.stop() == 0);
}

TEST_CASE("under systemd the boot record lives in RUNTIME_DIRECTORY, wherever control.socket is") {
  const auto dir = scratch_dir("lifecycle_runtime_dir");
  fs::create_directories(dir / "run");
  {
    SimDaemon d(dir, shipped_config(), {}, {"RUNTIME_DIRECTORY=" + (dir / "run").string()});
    CHECK(d.stop() == 0);
  }
  CHECK(slurp(dir / "run" / "corvidd.boot") == "may-resume\n");
  CHECK_FALSE(fs::exists(dir / "corvidd.boot"));
}

TEST_CASE("an exception that ends corvidd makes the next start disarmed") {
  const auto dir = scratch_dir("lifecycle_failed");
  {
    SimDaemon d(dir, shipped_config());
    REQUIRE(d.ask(R"({"request":"fault","device":"trainer","fault":"crash"})")["ok"] == true);
    CHECK(d.child->wait(std::chrono::seconds(20)) == 1);
  }
  SimDaemon d(dir, shipped_config());
  CHECK(d.status()["armed"] == false);
  CHECK(d.status()["disarmed_reason"].is_string());
  CHECK(d.stop() == 0);
}

TEST_CASE("every thread of corvidd blocks the stop and reload signals; one thread takes them",
          "[alone][lifecycle_signals]") {
  // A skip that tests/allowed-skips must name (its own ctest entry).
  if (under_emulator()) {
    std::cout << "SKIPPED: under the emulator the threads in /proc are the emulator's\n";
    SUCCEED("skipped");
    return;
  }
  const auto dir = scratch_dir("lifecycle_signals");
  SimDaemon d(dir, shipped_config());
  const fs::path tasks = fs::path("/proc") / std::to_string(d.child->pid()) / "task";
  // A thread in sigwait(2) has the awaited signals unblocked while it
  // waits (Linux swaps its mask): that one only.
  int threads = 0, taking = 0;
  for (const auto& task : fs::directory_iterator(tasks)) {
    const fs::path status = task.path() / "status";
    const auto blocked_or_gone = signal_mask(status, "SigBlk");
    const auto caught_or_gone = signal_mask(status, "SigCgt");
    if (!blocked_or_gone || !caught_or_gone) continue;
    const unsigned long long blocked = *blocked_or_gone, caught = *caught_or_gone;
    INFO(status);
    const unsigned long long all = bit(SIGTERM) | bit(SIGINT) | bit(SIGHUP);
    CHECK(((blocked & all) == all || (blocked & all) == 0));
    if ((blocked & all) == 0) ++taking;
    CHECK((caught & all) == 0);  // no handler anywhere
    ++threads;
  }
  CHECK(threads > 3);
  CHECK(taking == 1);
  // Still heard: SIGHUP reloads, SIGTERM stops cleanly.
  d.child->signal(SIGHUP);
  CHECK(d.log_shows("configuration reloaded"));
  CHECK(d.stop() == 0);
}

TEST_CASE("the status shows the driven trail's cap on backing: none with the rule off, no backing before a trail") {
  // Paused: the robot never moves, so it never lays a trail.
  std::string config = shipped_config();
  const std::string curriculum = "mode = \"curriculum\"", off = "back_over_trail_s = 0.0";
  REQUIRE(config.find(curriculum) != std::string::npos);
  config.replace(config.find(curriculum), curriculum.size(), "mode = \"paused\"");
  REQUIRE(config.find(off) != std::string::npos);
  // The free-space grid, on by default, caps backing too: off here, so the
  // cap is the trail's alone.
  const std::string grid = "back_evidence_s = 30.0";
  REQUIRE(config.find(grid) != std::string::npos);
  config.replace(config.find(grid), grid.size(), "back_evidence_s = 0.0");
  const auto stepped = [](const json& j) { return j.contains("last_step"); };
  {
    SimDaemon d(scratch_dir("lifecycle_trail_off"), config);
    const json s = d.status_when(stepped);
    CHECK(s["last_step"]["memory"]["back_limit"] == 1.0);
    CHECK(d.stop() == 0);
  }
  config.replace(config.find(off), off.size(), "back_over_trail_s = 60.0");
  {
    SimDaemon d(scratch_dir("lifecycle_trail_on"), config);
    const json s = d.status_when(stepped);
    CHECK(s["last_step"]["memory"]["back_limit"] == 0.0);
    CHECK(d.stop() == 0);
  }
}
