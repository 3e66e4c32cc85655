// Issue 22's daemon check: the governor in corvidd (the same ControlStep,
// its obstacle memory included) stops the simulated robot short of a thin
// leg that it is driven straight at, whichever way it comes.
#include "fault_support.hpp"
#include "test_support.hpp"

#include "corvid/body.hpp"
#include "corvid/model_file.hpp"

#include <algorithm>
#include <cmath>

using namespace corvid;
using namespace corvid::test;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kLegX_m = 3.0, kLegY_m = 3.0, kLegRadius_m = 0.015;

// The gap between the leg and the footprint at `pose` (x, y, heading).
double gap_m(const json& pose) {
  const double dx = kLegX_m - pose[0].get<double>(), dy = kLegY_m - pose[1].get<double>();
  const double h = pose[2].get<double>();
  const double along = std::cos(h) * dx + std::sin(h) * dy, across = -std::sin(h) * dx + std::cos(h) * dy;
  const double ox = std::max(0.0, std::abs(along) - kBodyLength_m / 2.0);
  const double oy = std::max(0.0, std::abs(across) - kBodyWidth_m / 2.0);
  return std::hypot(ox, oy) - kLegRadius_m;
}

}  // namespace

TEST_CASE("corvidd driven straight at a 3 cm leg from twelve headings stops short of it every time") {
  const auto root = scratch_dir("faults_leg");
  const std::string config = drive_straight_config();
  for (int k = 0; k < 12; ++k) {
    // The leg dead ahead, or level with either front corner (0.12 m to the
    // side, inside the body's 0.15 m half-width), 1.2 m from the centre.
    const double bearing = 2.0 * kPi * k / 12.0;
    const double side_m = std::array<double, 3>{0.0, 0.12, -0.12}[static_cast<std::size_t>(k % 3)];
    const double x = kLegX_m - 1.2 * std::cos(bearing) + side_m * std::sin(bearing);
    const double y = kLegY_m - 1.2 * std::sin(bearing) - side_m * std::cos(bearing);
    INFO("heading " << k * 30 << " degrees, leg " << side_m << " m to the left of the centre line");
    const fs::path dir = root / ("heading-" + std::to_string(k * 30));
    fs::create_directories(dir / "state");
    REQUIRE(save_model((dir / "state" / "model.bin").string(), drives_straight_on(), {}).ok());
    std::ofstream(dir / "leg.toml") << "name = \"leg\"\n"
                                    << "[[walls]]\npoints = [[0.0, 0.0], [6.0, 0.0], [6.0, 6.0], [0.0, 6.0]]\n"
                                    << "[[obstacles]]\nname = \"leg\"\ncentre = [" << kLegX_m << ", " << kLegY_m
                                    << "]\nradius = " << kLegRadius_m << "\n"
                                    << "[starts]\napproach = { x = " << x << ", y = " << y
                                    << ", heading_deg = " << bearing * 180.0 / kPi << " }\n";
    SimDaemon d(dir, config, {}, {}, "10", dir / "leg.toml");
    double nearest = 1e9;
    on_new_statuses(d, 45, [&](const json& s) {
      const json& robot = s["devices"]["simulated_robot"];
      nearest = std::min(nearest, gap_m(robot["pose"]));
      CHECK(robot["collisions"] == 0);
    });
    // It drove at the leg (from 1.05 m) and stopped short: within the
    // governor's stop margin and the memory's margins, never touching.
    CHECK(nearest > 0.0);
    CHECK(nearest < 0.6);
    CHECK(d.stop() == 0);
  }
}
