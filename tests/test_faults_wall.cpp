// Issue 36's daemon checks where the room parts from the governor's sonar
// model: corvidd (the same ControlStep and obstacle memory) driven straight
// at a smooth wall that echoes only near normal incidence, with multipath
// long readings from the faces that send the burst away, and on tracks one
// of which does not turn, stops short of the wall every time.
#include "fault_support.hpp"
#include "test_support.hpp"

#include "corvid/body.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

using namespace corvid;
using namespace corvid::test;

namespace {

constexpr double kRoom_m = 6.0;  // a square room; the robot drives at its top wall
constexpr double kStartGap_m = 1.2;

// The gap between the top wall and the footprint at `pose`.
double wall_gap_m(const json& pose) {
  const double y = pose[1].get<double>(), h = pose[2].get<double>();
  double top = -1e9;
  for (const double along : {-kBodyLength_m / 2.0, kBodyLength_m / 2.0}) {
    for (const double across : {-kBodyWidth_m / 2.0, kBodyWidth_m / 2.0}) {
      top = std::max(top, y + std::sin(h) * along + std::cos(h) * across);
    }
  }
  return kRoom_m - top;
}

struct Approach {
  double incidence_deg;  // the heading's angle from the wall's normal
  const char* sonar;     // the room's [sonar] table
  const char* tracks;    // its [tracks] table
};

// Drives at the top wall from `a.incidence_deg` off its normal; the nearest
// gap seen, every status with no collision.
double nearest_gap_m(const fs::path& dir, const Approach& a) {
  fs::create_directories(dir / "state");
  REQUIRE(save_model((dir / "state" / "model.bin").string(), drives_straight_on(), {}).ok());
  const double heading_deg = 90.0 - a.incidence_deg;
  std::ofstream(dir / "room.toml") << "name = \"smooth\"\n"
                                   << "[[walls]]\npoints = [[0.0, 0.0], [" << kRoom_m << ", 0.0], [" << kRoom_m << ", "
                                   << kRoom_m << "], [0.0, " << kRoom_m << "]]\n"
                                   << "[starts]\napproach = { x = 2.5, y = " << kRoom_m - kStartGap_m
                                   << ", heading_deg = " << heading_deg << " }\n"
                                   << "[sonar]\n"
                                   << a.sonar << "\n[tracks]\n"
                                   << a.tracks << "\n";
  SimDaemon d(dir, drive_straight_config(), {}, {}, "10", dir / "room.toml");
  CHECK(d.log_shows("the room's own sonar and tracks (the world file): "));
  double nearest = 1e9;
  on_new_statuses(d, 45, [&](const json& s) {
    const json& robot = s["devices"]["simulated_robot"];
    nearest = std::min(nearest, wall_gap_m(robot["pose"]));
    CHECK(robot["collisions"] == 0);
  });
  CHECK(d.stop() == 0);
  return nearest;
}

}  // namespace

TEST_CASE("corvidd driven at a smooth oblique wall whose silent faces read long stops short of it") {
  const auto root = scratch_dir("faults_wall");
  // 25 degrees of specular acceptance: of the front pair (axes at +-15
  // degrees) one hears the wall out to 40 degrees off its normal, the
  // other sends the burst away and, here in every ranging, reads twice the
  // distance with status ok, a reading that looks past what the first one
  // heard.
  for (const double incidence_deg : {0.0, 20.0, 35.0}) {
    INFO("heading " << incidence_deg << " degrees off the wall's normal");
    const double nearest =
        nearest_gap_m(root / ("incidence-" + std::to_string(static_cast<int>(incidence_deg))),
                      {incidence_deg, "specular_deg = 25\nmultipath = 1.0", "turn_rate_scale = 1.0"});
    // It drove at the wall (from 1.05 m) and stopped short.
    CHECK(nearest > 0.0);
    CHECK(nearest < 0.6);
  }
}

TEST_CASE("corvidd on a weak track, its dead reckoning wrong, stops short of the wall") {
  const auto root = scratch_dir("faults_track");
  // One track at half speed, the other's small powers lost in a dead zone:
  // a forward command arcs towards the wall and a slow turn may not turn at
  // all, while the memory moves its points as the commands say.
  for (const char* tracks : {"left_track_gain = 0.5", "right_track_gain = 0.5\ndead_zone = 0.25"}) {
    INFO(tracks);
    const double nearest = nearest_gap_m(root / (tracks[0] == 'l' ? "left" : "right"), {10.0, "", tracks});
    CHECK(nearest > 0.0);
    CHECK(nearest < 0.6);
  }
}
