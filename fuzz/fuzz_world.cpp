// The world-file loader, and the sonar physics on whatever world loads: no
// crash, no infinite or negative range.
#include "corvid/sim/robot.hpp"
#include "corvid/sim/world.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto world = corvid::sim::parse_world(text, "fuzz.toml");
  if (!world) {
    if (world.error().empty()) std::abort();
    return 0;
  }
  corvid::sim::SimRobot robot(*world, corvid::sim::RobotParams{}, corvid::sim::SonarParams{}, 1);
  for (const auto& start : world->starts) {
    if (!robot.set_pose(start.second)) continue;
    for (int s = 0; s < corvid::kSensorCount; ++s) {
      const auto range = robot.true_range_m(s);
      if (range && !(std::isfinite(*range) && *range >= 0.0)) std::abort();
    }
    robot.set_track_power(1.0, 0.5);
    robot.advance(0.3);
  }
  return 0;
}
