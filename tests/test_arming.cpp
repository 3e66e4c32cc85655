// Whether a start may arm by itself (run_state.hpp): the two records, the
// state directory's and this boot's, written by hand as corvidd writes
// them, and every way a start can come about.
#include "run_state.hpp"
#include "test_support.hpp"

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <string>

using namespace corvid;

namespace {

namespace fs = std::filesystem;

struct ArmingDirs {
  fs::path state, runtime;
  explicit ArmingDirs(const std::string& name)
      : state(corvid::test::scratch_dir(name) / "state"), runtime(state.parent_path() / "run") {
    fs::create_directories(state);
    fs::create_directories(runtime);
  }
  void write_state(const std::string& text) const { std::ofstream(state / "run-state") << text; }
  void write_boot(const std::string& text) const { std::ofstream(runtime / "corvidd.boot") << text; }
  std::string read(const fs::path& p) const {
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  StartMode start(bool arm_at_boot, ControlMode configured = ControlMode::curriculum) const {
    return start_mode(state.string(), runtime.string(), configured, arm_at_boot);
  }
};

}  // namespace

TEST_CASE("a first start is disarmed unless arm_at_boot, and says why") {
  const ArmingDirs d("arming_first");
  const StartMode off = d.start(false);
  CHECK_FALSE(off.armed);
  CHECK(off.mode == ControlMode::curriculum);
  CHECK(off.disarmed_reason == "not armed: a first start; corvidctl arm drives");
  const StartMode on = d.start(true);
  CHECK(on.armed);
  CHECK(on.disarmed_reason.empty());
}

TEST_CASE("a restart of an armed robot in the same boot comes back armed; a new boot or a disarmed stop does not") {
  const ArmingDirs d("arming_restart");
  REQUIRE(mark_running(d.state.string(), d.runtime.string()));
  CHECK(d.read(d.runtime / "corvidd.boot") == d.read(d.state / "run-state"));
  REQUIRE(mark_stopped(d.state.string(), d.runtime.string(), ControlMode::goal, ControlMode::curriculum, true));
  CHECK(d.read(d.state / "run-state") == "stopped mode=goal configured=curriculum\n");
  CHECK(d.read(d.runtime / "corvidd.boot") == "may-resume\n");
  const StartMode restart = d.start(false);
  CHECK(restart.armed);
  CHECK(restart.mode == ControlMode::goal);

  // A reboot (or systemd's stop, which removes /run/corvid): no boot record.
  fs::remove(d.runtime / "corvidd.boot");
  const StartMode boot = d.start(false);
  CHECK_FALSE(boot.armed);
  CHECK(boot.mode == ControlMode::goal);  // the operator's mode waits for the arm
  CHECK(boot.disarmed_reason == "not armed: a new boot, an upgrade or a stop and start; corvidctl arm drives");
  CHECK(d.start(true).armed);

  // Stopped while disarmed: nothing to resume, and the start says why.
  REQUIRE(mark_running(d.state.string(), d.runtime.string()));
  REQUIRE(mark_stopped(d.state.string(), d.runtime.string(), ControlMode::goal, ControlMode::curriculum, false));
  CHECK(d.read(d.runtime / "corvidd.boot") == "disarmed\n");
  const StartMode after_disarmed = d.start(false);
  CHECK_FALSE(after_disarmed.armed);
  CHECK(after_disarmed.disarmed_reason == "not armed: the last run stopped disarmed; corvidctl arm drives");
  // An operator's disarm outlives the restart, arm_at_boot or not.
  CHECK_FALSE(d.start(true).armed);
}

TEST_CASE("an unclean end is never armed, arm_at_boot or not, whichever record saw it") {
  const ArmingDirs d("arming_unclean");
  const auto never_armed = [&d] {
    for (const bool arm_at_boot : {false, true}) {
      const StartMode s = d.start(arm_at_boot);
      CHECK_FALSE(s.armed);
      CHECK(s.disarmed_reason ==
            "not armed: the last run (pid 4242) did not stop cleanly: a crash, a watchdog kill or a power cut; "
            "corvidctl arm drives");
    }
  };
  SECTION("the state directory's record: a power cut") {
    d.write_state("running pid=4242\n");
    never_armed();
  }
  SECTION("this boot's record, when the state directory's could not be written") {
    d.write_state("stopped mode=goal configured=curriculum\n");
    d.write_boot("running pid=4242\n");
    never_armed();
  }
}

TEST_CASE("this boot's record there but unreadable counts as unclean") {
  const ArmingDirs d("arming_unreadable_boot");
  d.write_state("stopped mode=goal configured=curriculum\n");
  std::filesystem::create_directories(d.runtime / "corvidd.boot");  // read(2) fails: EISDIR
  const StartMode s = d.start(true);
  CHECK_FALSE(s.armed);
  CHECK_THAT(s.disarmed_reason, Catch::StartsWith("not armed: this boot's record of the last run is unreadable"));
}

TEST_CASE("a record corvidd did not write is unclean; the configuration's new mode wins over a clean stop's") {
  const ArmingDirs d("arming_records");
  d.write_state("stopped mode=flying configured=curriculum\n");
  const StartMode foreign = d.start(true);
  CHECK_FALSE(foreign.armed);
  CHECK_THAT(foreign.disarmed_reason, Catch::Contains("is not one corvidd writes"));
  d.write_state("stopped mode=goal configured=curriculum\n");
  CHECK(d.start(true, ControlMode::curriculum).mode == ControlMode::goal);
  CHECK(d.start(true, ControlMode::explore).mode == ControlMode::explore);
}

TEST_CASE("a run that cannot be recorded says so and leaves no stale clean record behind") {
  const ArmingDirs d("arming_unrecorded");
  d.write_state("stopped mode=goal configured=curriculum\n");
  SECTION("the state directory's record cannot be replaced") {
    // A directory in the record's place: the rename over it fails, as a
    // full or read-only disk's write would.
    fs::remove(d.state / "run-state");
    fs::create_directories(d.state / "run-state" / "x");
    const Status s = mark_running(d.state.string(), d.runtime.string());
    REQUIRE_FALSE(s);
    CHECK_THAT(s.error(), Catch::Contains("cannot record this run in " + (d.state / "run-state").string()));
    CHECK_THAT(s.error(), Catch::Contains("a crash would go unnoticed at the next start"));
    // This boot's record still says running: a crash now is seen.
    CHECK_THAT(d.read(d.runtime / "corvidd.boot"), Catch::StartsWith("running pid="));
  }
  SECTION("the state directory's write fails but its old record can go") {
    // The runtime record is written first; the state directory is gone
    // from under it (a disk unmounted) after the old record was read.
    const fs::path gone = d.state.parent_path() / "gone";
    const Status s = mark_running(gone.string(), d.runtime.string());
    REQUIRE_FALSE(s);
    CHECK_THAT(s.error(), Catch::Contains("cannot record this run in " + (gone / "run-state").string()));
  }
  SECTION("this boot's record cannot be written") {
    fs::create_directories(d.runtime / "corvidd.boot" / "x");
    const Status s = mark_running(d.state.string(), d.runtime.string());
    REQUIRE_FALSE(s);
    CHECK_THAT(s.error(), Catch::Contains("cannot record this run in " + (d.runtime / "corvidd.boot").string()));
    CHECK_THAT(d.read(d.state / "run-state"), Catch::StartsWith("running pid="));
  }
}
