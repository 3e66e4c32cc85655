#include "page_data.hpp"

#include "corvid/sim/robot.hpp"

namespace corvid::dashboard {

using nlohmann::json;

namespace {

json points_json(const sim::Polygon& polygon) {
  json points = json::array();
  for (const sim::Vec2& p : polygon.points) points.push_back({p.x, p.y});
  return points;
}

}  // namespace

json robot_json() {
  const sim::RobotParams body;
  const sim::SonarParams sonar;
  json mounts = json::array();
  for (const sim::SonarMount& m : sim::default_mounts(body)) {
    mounts.push_back({{"x", m.offset.x}, {"y", m.offset.y}, {"angle", m.angle}});
  }
  return json{{"length_m", body.length_m},
              {"width_m", body.width_m},
              {"cone_deg", sonar.cone_deg},
              {"max_range_m", sonar.max_range_m},
              {"mounts", mounts}};
}

json world_json(const sim::World& world) {
  json walls = json::array(), obstacles = json::array(), starts = json::object();
  for (const auto& w : world.walls) walls.push_back(points_json(w));
  for (const auto& o : world.obstacles) obstacles.push_back(points_json(o));
  for (const auto& [name, pose] : world.starts) starts[name] = {pose.x, pose.y, pose.heading};
  return json{{"name", world.name},
              {"walls", walls},
              {"obstacles", obstacles},
              {"starts", starts},
              {"min", {world.min.x, world.min.y}},
              {"max", {world.max.x, world.max.y}}};
}

}  // namespace corvid::dashboard
