// Taught goals through corvidd and corvidctl (issue 41): teaching where the
// robot stands, refusing a teaching on the move, choosing, listing and
// forgetting, the goals kept over a restart, and a corrupt file refused
// and kept.
#include "daemon_harness.hpp"
#include "hand_bytes.hpp"
#include "test_paths.hpp"
#include "test_support.hpp"

#include "corvid/taught_goals_file.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <fstream>
#include <string>

using namespace corvid::test;
using nlohmann::json;

namespace {

struct Ctl {
  std::string socket;
  // corvidctl's output (both streams) and exit status.
  std::pair<std::string, int> run(std::vector<std::string> args) const {
    args.insert(args.begin(), {corvid::test::corvidctl_path(), "--socket", socket});
    return run_program(args, true);
  }
};

}  // namespace

TEST_CASE("corvidd is taught a goal where the robot stands, pursues it, lists and forgets it, and keeps it") {
  const auto dir = scratch_dir("daemon_taught");
  const std::string file = (dir / "state" / "taught-goals.bin").string();
  {
    SimDaemon d(dir, shipped_config());
    const Ctl ctl{(dir / "control.sock").string()};
    REQUIRE(d.ask(R"({"request":"pause"})")["ok"] == true);
    auto [taught, rc] = ctl.run({"goal", "teach", "dock"});
    CHECK(rc == 0);
    CHECK_THAT(taught, Catch::StartsWith("taught dock: 1 example(s), 5 frames; sonar weights"));
    CHECK(d.log_shows("goal dock taught by"));
    std::tie(taught, rc) = ctl.run({"goal", "teach", "dock", "--frames", "3"});
    CHECK_THAT(taught, Catch::StartsWith("taught dock: 2 example(s), 8 frames"));
    const auto on_disk = corvid::load_taught_goals(file);
    REQUIRE(on_disk);
    REQUIRE(on_disk->size() == 1);
    CHECK(on_disk->at(0).examples() == 2);

    // On the move a teaching is refused, and nothing is kept of it.
    REQUIRE(d.ask(R"({"request":"set_mode","mode":"explore"})")["ok"] == true);
    d.status_when([](const json& s) { return s.value("last_step", json::object()).value("mode", "") == "explore"; });
    std::tie(taught, rc) = ctl.run({"goal", "teach", "dock"});
    CHECK(rc == 1);
    CHECK_THAT(taught, Catch::Contains("the robot moved while it was taught"));
    CHECK(corvid::load_taught_goals(file)->at(0).examples() == 2);

    // Chosen like a programmed goal; the loop plans on it.
    REQUIRE(d.ask(R"({"request":"set_mode","mode":"goal"})")["ok"] == true);
    std::tie(taught, rc) = ctl.run({"goal", "dock"});
    CHECK(rc == 0);
    const json pursuing =
        d.status_when([](const json& s) { return s.value("last_step", json::object()).value("goal", "") == "taught"; });
    CHECK(pursuing.value("goal", "") == "dock");
    CHECK(pursuing.value("taught_goals", json::array()) == json::array({"dock"}));
    CHECK(pursuing["last_step"].value("goal", "") == "taught");
    // Steps, and so watch and the dashboard, name it.
    CHECK(pursuing["last_step"].value("taught_goal", "") == "dock");
    // Scored against dock's examples: an empty goal would score -2.5, no
    // goal at all 0.
    const double reward = pursuing["last_step"].value("reward", 0.0);
    CHECK(reward < 0.0);
    CHECK(reward > -2.5);
    const auto [summary, status_rc] = ctl.run({"status"});
    CHECK(status_rc == 0);
    CHECK_THAT(summary, Catch::Contains("dock"));

    std::tie(taught, rc) = ctl.run({"goal", "list"});
    CHECK(rc == 0);
    CHECK_THAT(taught, Catch::Contains("programmed: hold_distance maximize_distances keep_forward_distance"));
    CHECK_THAT(taught, Catch::Contains("  dock: 2 example(s), 8 frames"));
    std::tie(taught, rc) = ctl.run({"goal", "forget", "dock"});
    CHECK(rc == 1);
    CHECK_THAT(taught, Catch::Contains("is the one being pursued"));
    std::tie(taught, rc) = ctl.run({"goal", "nowhere"});
    CHECK(rc == 1);
    CHECK_THAT(taught, Catch::Contains("no goal nowhere has been taught"));
    std::tie(taught, rc) = ctl.run({"goal", "teach"});
    CHECK(rc == 2);
    CHECK(d.stop() == 0);
  }
  // A restart finds it, and forgetting removes it from the file.
  SimDaemon d(dir, shipped_config());
  const Ctl ctl{(dir / "control.sock").string()};
  CHECK(d.log_shows("1 taught goal(s) from"));
  CHECK(d.status().value("taught_goals", json::array()) == json::array({"dock"}));
  auto [out, rc] = ctl.run({"goal", "forget", "dock"});
  CHECK(rc == 0);
  CHECK(corvid::load_taught_goals(file)->size() == 0);
  std::tie(out, rc) = ctl.run({"goal", "list"});
  CHECK_THAT(out, Catch::Contains("taught: none"));
  CHECK(d.stop() == 0);
}

TEST_CASE("corvidd refuses a corrupt taught goals file, keeps it aside, and starts with none") {
  const auto dir = scratch_dir("daemon_taught_corrupt");
  fs::create_directories(dir / "state");
  Bytes torn;
  text(torn, "CVDGOALS");
  torn.insert(torn.end(), {1, 0, 0, 0, 1, 0, 0, 0, 'd', 'o'});
  {
    std::ofstream(dir / "state" / "taught-goals.bin", std::ios::binary)
        .write(reinterpret_cast<const char*>(torn.data()), static_cast<std::streamsize>(torn.size()));
  }
  SimDaemon d(dir, shipped_config());
  CHECK(d.log_shows("no goals taught (the file is kept as"));
  CHECK(d.log().find("taught-goals.bin: truncated (18 bytes)") != std::string::npos);
  CHECK(d.status().value("taught_goals", json::array({"x"})) == json::array());
  std::ifstream kept(dir / "state" / "taught-goals.bin.refused", std::ios::binary);
  const Bytes back((std::istreambuf_iterator<char>(kept)), {});
  CHECK(back == torn);
  CHECK(d.stop() == 0);
}
