// What the page needs to draw besides the daemon's own replies: the
// robot's geometry (for the sonar ring) and, on the simulated robot, the
// room from the world file.
#pragma once

#include "corvid/sim/world.hpp"

#include <nlohmann/json.hpp>

#include <optional>

namespace corvid::dashboard {

// Body size, and each sonar's mount and cone, as the simulator places them
// (which is also how they sit on the real robot, clockwise from front-right).
nlohmann::json robot_json();

nlohmann::json world_json(const sim::World& world);

}  // namespace corvid::dashboard
