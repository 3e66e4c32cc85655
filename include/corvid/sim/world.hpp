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
  // Part of a round object (a chair leg, a pillar): it scatters sound in
  // every direction, so a sonar hears it from any angle (thesis 6.2, Fig. 11).
  bool round = false;
  // Unit normal on the side the robot can be on (inside the walls, outside
  // an obstacle): a face seen from its other side is always hidden behind
  // another face of its polygon, so the sonar cone looks only at faces whose
  // free side holds the sonar.
  Vec2 free_normal;
};

struct Polygon {
  std::string name;
  std::vector<Vec2> points;  // closed: the last point joins the first
  bool round = false;        // a circle, stored as a polygon of kCircleSides
  Vec2 centre;               // of a circle as the file gives it
  double radius = 0.0;
};

// A round obstacle as the file gives it: the sonar hears the true circle,
// collisions use its polygon (inscribed: within 2 % of the radius).
struct Circle {
  Vec2 centre;
  double radius = 0.0;
};

// Sides of the polygon a circle is stored as: at the thesis's scale (legs of
// 1-2 cm, pillars of 10 cm) 16 sides keep the outline within 2 % of the radius.
inline constexpr int kCircleSides = 16;

// The segments of one polygon and a circle around them: a ray or a
// footprint that misses the circle misses every segment in it.
struct SegmentGroup {
  Vec2 centre;
  double radius = 0.0;
  std::size_t first = 0, count = 0;
  int circle = -1;  // index into World::circles for a round obstacle
};

// A round obstacle that walks (issue 36: a person pacing a path): one of
// the world's obstacles, a circle, carried along `path` at `speed_mps` to
// its end and back again. Each simulated robot walks its own copy.
struct Mover {
  std::string name;
  std::size_t obstacle = 0;  // into World::obstacles: its polygon, group and circle
  std::vector<Vec2> path;    // at least two points; it starts at the first
  double speed_mps = 0.0;
  double path_m = 0.0;       // the path's length, one way
  double travelled_m = 0.0;  // along the path and back, so far
  double waited_s = 0.0;     // for the robot, since it last stepped
};

// How near a walking person comes to the robot before waiting for it to
// move away: about a step. A mover never walks into the robot, so every
// collision counted is one the robot drove into.
inline constexpr double kMoverWait_m = 0.25;
// How long a person waits for a robot in the way before turning back: a
// robot that will not move out of the way (it may not, with someone that
// near it) does not hold a person for ever.
inline constexpr double kMoverPatience_s = 3.0;

struct World {
  std::string name;
  std::string description;
  std::vector<Polygon> walls;      // the room's outline(s): the robot is inside
  std::vector<Polygon> obstacles;  // boxes, pillars: the robot is outside
  std::map<std::string, Pose> starts;
  std::vector<Segment> segments;     // every edge, for ray casting and collisions
  std::vector<SegmentGroup> groups;  // segments by polygon, with bounding circles
  std::vector<Circle> circles;       // the round obstacles (their segments are in `segments` too)
  Vec2 min, max;                     // bounding box of the walls
  // The room's own sonar and tracks, its [sonar] and [tracks] tables
  // (sim_settings.hpp), by "group.key": a room with a glass wall, a floor
  // that turns the tracks less. What a file leaves out stays nominal.
  std::map<std::string, double> settings;
  std::vector<Mover> movers;

  void build_segments();
  // Where `m` stands after `travelled_m` along its path and back.
  Vec2 mover_at(const Mover& m, double travelled_m) const;
  // The same place, walked the other way (mover_at is the same there).
  static double turned_back(const Mover& m);
  // A round obstacle carried to `centre`: its polygon, segments, group and
  // circle (movers only; the others never move).
  void move_obstacle(std::size_t obstacle, const Vec2& centre);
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
  bool round = false;  // the surface hit belongs to a round object
  Vec2 normal;         // unit normal of the surface hit, facing the ray's origin
};
RayHit cast_ray(const std::vector<Segment>& segments, const Vec2& origin, const Vec2& direction, double max_range);
// The same over a world, skipping polygons whose bounding circle the ray
// misses (the simulator casts tens of thousands of rays a second).
RayHit cast_ray(const World& world, const Vec2& origin, const Vec2& direction, double max_range);

bool segments_intersect(const Segment& s, const Segment& t);

}  // namespace corvid::sim
