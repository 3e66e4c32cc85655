// The simulated room: walls and obstacles as polygons, named start poses.
// Loaded from TOML files in worlds/ (format in worlds/README.md).
#pragma once

#include "corvid/result.hpp"

#include <map>
#include <string>
#include <vector>

namespace corvid::sim {

struct Vec2 {
  double x = 0.0;
  double y = 0.0;
};

// Heading in radians, counter-clockwise from +x; the robot's forward axis.
struct Pose {
  double x = 0.0;
  double y = 0.0;
  double heading = 0.0;
};

struct Segment {
  Vec2 a, b;
};

struct Polygon {
  std::string name;
  std::vector<Vec2> points;  // closed: the last point joins the first
};

struct World {
  std::string name;
  std::string description;
  std::vector<Polygon> walls;      // the room's outline(s): the robot is inside
  std::vector<Polygon> obstacles;  // boxes, pillars: the robot is outside
  std::map<std::string, Pose> starts;
  std::vector<Segment> segments;  // every edge, for ray casting and collisions
  Vec2 min, max;                  // bounding box of the walls

  void build_segments();
  // Inside the walls and outside every obstacle.
  bool free(const Vec2& p) const;
};

// Errors name the file, the line and what is wrong.
Result<World> parse_world(const std::string& text, const std::string& source);
Result<World> load_world(const std::string& path);

// The nearest hit of a ray from `origin` along unit `direction` within
// `max_range`: distance and the cosine of the incidence angle (1 = head on).
struct RayHit {
  bool hit = false;
  double distance = 0.0;
  double cos_incidence = 0.0;
};
RayHit cast_ray(const std::vector<Segment>& segments, const Vec2& origin, const Vec2& direction, double max_range);

bool segments_intersect(const Segment& s, const Segment& t);

}  // namespace corvid::sim
