#include "corvid/sim/world.hpp"

#include "corvid/sim/sim_settings.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <utility>

namespace corvid::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

double cross(const Vec2& a, const Vec2& b) {
  return a.x * b.y - a.y * b.x;
}
Vec2 sub(const Vec2& a, const Vec2& b) {
  return {a.x - b.x, a.y - b.y};
}

bool inside(const Polygon& poly, const Vec2& p) {
  bool in = false;
  const auto& v = poly.points;
  for (std::size_t i = 0, j = v.size() - 1; i < v.size(); j = i++) {
    if ((v[i].y > p.y) != (v[j].y > p.y) && p.x < (v[j].x - v[i].x) * (p.y - v[i].y) / (v[j].y - v[i].y) + v[i].x) {
      in = !in;
    }
  }
  return in;
}

std::string where(const std::string& source, const toml::source_region& region) {
  return source + ":" + std::to_string(region.begin.line);
}

// A circle as the polygon of kCircleSides it collides as.
Polygon circle_polygon(std::string name, const Vec2& centre, double radius) {
  Polygon poly;
  poly.name = std::move(name);
  poly.round = true;
  poly.centre = centre;
  poly.radius = radius;
  for (int k = 0; k < kCircleSides; ++k) {
    const double a = 2.0 * kPi * k / kCircleSides;
    poly.points.push_back({centre.x + radius * std::cos(a), centre.y + radius * std::sin(a)});
  }
  return poly;
}

Result<Polygon> read_circle(const toml::table& entry, const std::string& source, const std::string& what) {
  const toml::array* centre = entry["centre"].as_array();
  const auto x = centre != nullptr && centre->size() == 2 ? (*centre)[0].value<double>() : std::nullopt;
  const auto y = centre != nullptr && centre->size() == 2 ? (*centre)[1].value<double>() : std::nullopt;
  const auto radius = entry["radius"].value<double>();
  if (!x || !y) return Error{where(source, entry.source()) + ": " + what + ": centre must be [x, y] in metres"};
  if (!radius || !(*radius > 0.0) || *radius > 100.0) {
    return Error{where(source, entry.source()) + ": " + what + ": a circle needs radius = r in metres (0 < r <= 100)"};
  }
  // value_or: all three are known present here (GCC cannot tell).
  return circle_polygon(entry["name"].value_or(std::string()), {x.value_or(0.0), y.value_or(0.0)},
                        radius.value_or(0.0));
}

Result<Polygon> read_polygon(const toml::table& entry, const std::string& source, const std::string& what) {
  for (const auto& [key, value] : entry) {
    const std::string k(key.str());
    if (k != "name" && k != "points" && k != "centre" && k != "radius") {
      return Error{where(source, value.source()) + ": " + what + ": unknown key '" + k +
                   "' (expected name and points, or name, centre and radius)"};
    }
  }
  if (entry.contains("centre") || entry.contains("radius")) {
    if (entry.contains("points")) {
      return Error{where(source, entry.source()) + ": " + what + " has both points and a centre: choose one"};
    }
    return read_circle(entry, source, what);
  }
  Polygon poly;
  if (auto name = entry["name"].value<std::string>()) poly.name = *name;
  const toml::array* points = entry["points"].as_array();
  if (points == nullptr) {
    return Error{where(source, entry.source()) + ": " + what +
                 " needs points = [[x, y], ...] or centre = [x, y] and radius = r (metres)"};
  }
  for (const auto& node : *points) {
    const toml::array* pair = node.as_array();
    const auto x = pair != nullptr && pair->size() == 2 ? (*pair)[0].value<double>() : std::nullopt;
    const auto y = pair != nullptr && pair->size() == 2 ? (*pair)[1].value<double>() : std::nullopt;
    if (!x || !y) return Error{where(source, node.source()) + ": " + what + ": a point must be [x, y] in metres"};
    poly.points.push_back({*x, *y});
  }
  if (poly.points.size() < 3) {
    return Error{where(source, points->source()) + ": " + what + " needs at least 3 points, has " +
                 std::to_string(poly.points.size())};
  }
  return poly;
}

Status read_polygons(const toml::table& root, const char* key, const std::string& source, std::vector<Polygon>& out) {
  const toml::node_view<const toml::node> node = root[key];
  if (!node) return success();
  const toml::array* list = node.as_array();
  if (list == nullptr)
    return Error{where(source, node.node()->source()) + ": " + key + " must be [[" + key + "]] tables"};
  for (const auto& item : *list) {
    const toml::table* entry = item.as_table();
    if (entry == nullptr) return Error{where(source, item.source()) + ": each entry of " + key + " must be a table"};
    auto poly = read_polygon(*entry, source, std::string(key) + " entry");
    if (!poly) return Error{poly.error()};
    out.push_back(std::move(*poly));
  }
  return success();
}

// [sonar] or [tracks]: each key a setting of that group, in its range.
Status read_settings(const toml::table& root, SettingGroup group, const std::string& source,
                     std::map<std::string, double>& out) {
  const char* name = group_name(group);
  const toml::node_view<const toml::node> node = root[name];
  if (!node) return success();
  const toml::table* table = node.as_table();
  if (table == nullptr)
    return Error{where(source, node.node()->source()) + ": " + name + " must be a [" + name + "] table"};
  for (const auto& [key, value] : *table) {
    const std::string k(key.str());
    const SimSetting* s = find_setting(group, k);
    if (s == nullptr) {
      std::string known;
      for (const SimSetting& each : sim_settings()) {
        if (each.group == group) known += std::string(known.empty() ? "" : ", ") + each.key;
      }
      return Error{where(source, value.source()) + ": [" + name + "]: unknown key '" + k + "' (expected " + known +
                   ")"};
    }
    const auto v = value.value<double>();
    if (!v) return Error{where(source, value.source()) + ": [" + name + "] " + k + " must be a number"};
    if (const std::string why = refusal(*s, *v); !why.empty()) {
      return Error{where(source, value.source()) + ": [" + name + "] " + k + ": " + why};
    }
    out[std::string(name) + "." + k] = *v;
  }
  return success();
}

// [[movers]]: a circle (name, radius) and the path it paces at speed_mps.
Status read_movers(const toml::table& root, const std::string& source, World& world) {
  const toml::node_view<const toml::node> node = root["movers"];
  if (!node) return success();
  const toml::array* list = node.as_array();
  if (list == nullptr) return Error{where(source, node.node()->source()) + ": movers must be [[movers]] tables"};
  for (const auto& item : *list) {
    const toml::table* entry = item.as_table();
    if (entry == nullptr) return Error{where(source, item.source()) + ": each entry of movers must be a table"};
    const std::string at = where(source, entry->source());
    for (const auto& [key, value] : *entry) {
      const std::string k(key.str());
      if (k != "name" && k != "radius" && k != "path" && k != "speed_mps") {
        return Error{where(source, value.source()) + ": movers entry: unknown key '" + k +
                     "' (expected name, radius, path, speed_mps)"};
      }
    }
    Mover m;
    m.name = (*entry)["name"].value_or(std::string("mover"));
    const toml::array* path = (*entry)["path"].as_array();
    if (path != nullptr) {
      for (const auto& point : *path) {
        const toml::array* pair = point.as_array();
        const auto x = pair != nullptr && pair->size() == 2 ? (*pair)[0].value<double>() : std::nullopt;
        const auto y = pair != nullptr && pair->size() == 2 ? (*pair)[1].value<double>() : std::nullopt;
        if (!x || !y) return Error{where(source, point.source()) + ": movers entry: a point must be [x, y] in metres"};
        m.path.push_back({*x, *y});
      }
    }
    if (m.path.size() < 2) return Error{at + ": movers entry needs path = [[x, y], [x, y], ...], two points or more"};
    for (std::size_t i = 1; i < m.path.size(); ++i) {
      m.path_m += std::hypot(m.path[i].x - m.path[i - 1].x, m.path[i].y - m.path[i - 1].y);
    }
    if (!(m.path_m > 0.0)) return Error{at + ": movers entry: the path has no length"};
    const auto speed = (*entry)["speed_mps"].value<double>();
    if (!speed || !(*speed > 0.0) || *speed > 3.0) {
      return Error{at + ": movers entry needs speed_mps = v in metres per second (0 < v <= 3)"};
    }
    m.speed_mps = *speed;
    const auto radius = (*entry)["radius"].value<double>();
    if (!radius || !(*radius > 0.0) || *radius > 2.0) {
      return Error{at + ": movers entry needs radius = r in metres (0 < r <= 2)"};
    }
    m.obstacle = world.obstacles.size();
    world.obstacles.push_back(circle_polygon(m.name, m.path.front(), *radius));
    world.movers.push_back(std::move(m));
  }
  return success();
}

}  // namespace

Vec2 World::mover_at(const Mover& m, double travelled_m) const {
  // To the end and back: a lap is twice the path.
  double along = std::fmod(travelled_m, 2.0 * m.path_m);
  if (along > m.path_m) along = 2.0 * m.path_m - along;
  for (std::size_t i = 1; i < m.path.size(); ++i) {
    const Vec2 a = m.path[i - 1], b = m.path[i];
    const double leg = std::hypot(b.x - a.x, b.y - a.y);
    if (along <= leg || i + 1 == m.path.size()) {
      const double t = leg > 0.0 ? std::min(1.0, along / leg) : 0.0;
      return {a.x + (b.x - a.x) * t, a.y + (b.y - a.y) * t};
    }
    along -= leg;
  }
  return m.path.back();
}

double World::turned_back(const Mover& m) {
  return 2.0 * m.path_m - std::fmod(m.travelled_m, 2.0 * m.path_m);
}

void World::move_obstacle(std::size_t obstacle, const Vec2& centre) {
  Polygon& poly = obstacles[obstacle];
  const Vec2 d = sub(centre, poly.centre);
  for (Vec2& p : poly.points) p = {p.x + d.x, p.y + d.y};
  poly.centre = centre;
  // build_segments adds one group per wall outline, then one per obstacle.
  SegmentGroup& g = groups[walls.size() + obstacle];
  g.centre = {g.centre.x + d.x, g.centre.y + d.y};
  for (std::size_t k = g.first; k < g.first + g.count; ++k) {
    segments[k].a = {segments[k].a.x + d.x, segments[k].a.y + d.y};
    segments[k].b = {segments[k].b.x + d.x, segments[k].b.y + d.y};
  }
  if (g.circle >= 0) circles[static_cast<std::size_t>(g.circle)].centre = centre;
}

void World::build_segments() {
  segments.clear();
  groups.clear();
  circles.clear();
  min = {1e9, 1e9};
  max = {-1e9, -1e9};
  auto add = [&](const Polygon& poly, bool robot_inside) {
    SegmentGroup g;
    g.first = segments.size();
    g.count = poly.points.size();
    for (const auto& p : poly.points) g.centre = {g.centre.x + p.x / g.count, g.centre.y + p.y / g.count};
    // Twice the signed area: positive when the points run counter-clockwise,
    // so the interior lies to the left of each edge.
    double area2 = 0.0;
    for (std::size_t i = 0; i < poly.points.size(); ++i)
      area2 += cross(poly.points[i], poly.points[(i + 1) % poly.points.size()]);
    const bool free_on_left = (area2 > 0.0) == robot_inside;
    for (std::size_t i = 0; i < poly.points.size(); ++i) {
      const Vec2 a = poly.points[i], b = poly.points[(i + 1) % poly.points.size()];
      const Vec2 e = sub(b, a);
      const double length = std::hypot(e.x, e.y);
      const Vec2 left = length > 0.0 ? Vec2{-e.y / length, e.x / length} : Vec2{};
      segments.push_back({a, b, poly.round, free_on_left ? left : Vec2{-left.x, -left.y}});
      g.radius = std::max(g.radius, std::hypot(poly.points[i].x - g.centre.x, poly.points[i].y - g.centre.y));
    }
    // A round obstacle is heard as its true circle (a round wall, seen
    // from inside, stays a polygon of faces that always echo).
    if (poly.round && !robot_inside) {
      g.circle = static_cast<int>(circles.size());
      circles.push_back({poly.radius > 0.0 ? poly.centre : g.centre, poly.radius > 0.0 ? poly.radius : g.radius});
    }
    groups.push_back(g);
  };
  for (const auto& w : walls) {
    add(w, true);
    for (const auto& p : w.points) {
      min = {std::min(min.x, p.x), std::min(min.y, p.y)};
      max = {std::max(max.x, p.x), std::max(max.y, p.y)};
    }
  }
  for (const auto& o : obstacles) add(o, false);
}

bool World::free(const Vec2& p) const {
  bool in_room = walls.empty();
  for (const auto& w : walls) in_room = in_room || inside(w, p);
  if (!in_room) return false;
  return std::none_of(obstacles.begin(), obstacles.end(), [&](const Polygon& o) { return inside(o, p); });
}

Result<World> parse_world(const std::string& text, const std::string& source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    return Error{where(source, e.source()) + ": " + std::string(e.description())};
  }
  World world;
  for (const auto& [key, value] : root) {
    const std::string k(key.str());
    if (k != "name" && k != "description" && k != "walls" && k != "obstacles" && k != "starts" && k != "sonar" &&
        k != "tracks" && k != "movers") {
      return Error{where(source, value.source()) + ": unknown key '" + k +
                   "' (expected name, description, walls, obstacles, movers, starts, sonar, tracks)"};
    }
  }
  const auto name = root["name"].value<std::string>();
  if (!name) return Error{source + ":1: missing name = \"...\""};
  world.name = *name;
  world.description = root["description"].value_or(std::string());
  if (auto s = read_polygons(root, "walls", source, world.walls); !s) return Error{s.error()};
  if (auto s = read_polygons(root, "obstacles", source, world.obstacles); !s) return Error{s.error()};
  if (auto s = read_movers(root, source, world); !s) return Error{s.error()};
  if (world.walls.empty()) return Error{source + ":1: a world needs at least one [[walls]] outline"};
  for (const SettingGroup group : {SettingGroup::sonar, SettingGroup::tracks}) {
    if (auto s = read_settings(root, group, source, world.settings); !s) return Error{s.error()};
  }
  world.build_segments();
  if (const toml::table* starts = root["starts"].as_table()) {
    for (const auto& [key, value] : *starts) {
      const toml::table* t = value.as_table();
      const auto x = t != nullptr ? (*t)["x"].value<double>() : std::nullopt;
      const auto y = t != nullptr ? (*t)["y"].value<double>() : std::nullopt;
      if (!x || !y) {
        return Error{where(source, value.source()) + ": start '" + std::string(key.str()) +
                     "' needs { x = ..., y = ..., heading_deg = ... }"};
      }
      const Pose pose{*x, *y, (*t)["heading_deg"].value_or(0.0) * kPi / 180.0};
      if (!world.free({pose.x, pose.y})) {
        return Error{where(source, value.source()) + ": start '" + std::string(key.str()) +
                     "' is not inside the walls and outside the obstacles"};
      }
      world.starts[std::string(key.str())] = pose;
    }
  } else if (root["starts"]) {
    return Error{where(source, root["starts"].node()->source()) + ": starts must be a table of poses"};
  }
  return world;
}

Result<World> load_world(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot open world file"};
  std::stringstream text;
  text << in.rdbuf();
  return parse_world(text.str(), path);
}

namespace {

// The nearest hit of the ray on `s` if nearer than `best`.
void hit_segment(const Segment& s, const Vec2& origin, const Vec2& direction, RayHit& best) {
  const Vec2 e = sub(s.b, s.a);
  const double denom = cross(direction, e);
  if (std::fabs(denom) < 1e-12) return;  // parallel
  const Vec2 w = sub(s.a, origin);
  const double t = cross(w, e) / denom;          // along the ray
  const double u = cross(w, direction) / denom;  // along the segment
  if (t > 1e-9 && u >= 0.0 && u <= 1.0 && t < best.distance) {
    const double length = std::hypot(e.x, e.y);
    best.hit = true;
    best.distance = t;
    // |cos| of the angle between the ray and the surface normal.
    best.cos_incidence = std::fabs(cross(direction, e)) / length;
    best.round = s.round;
    // The normal that faces back along the ray.
    const Vec2 n{-e.y / length, e.x / length};
    const bool towards = n.x * direction.x + n.y * direction.y < 0.0;
    best.normal = towards ? n : Vec2{-n.x, -n.y};
  }
}

}  // namespace

RayHit cast_ray(const std::vector<Segment>& segments, const Vec2& origin, const Vec2& direction, double max_range) {
  RayHit best;
  best.distance = max_range;
  for (const Segment& s : segments) hit_segment(s, origin, direction, best);
  return best;
}

RayHit cast_ray(const World& world, const Vec2& origin, const Vec2& direction, double max_range) {
  RayHit best;
  best.distance = max_range;
  for (const SegmentGroup& g : world.groups) {
    // Distance from the circle's centre to the ray (a half-line up to the
    // best hit so far): beyond the radius, nothing in the group is hit.
    const Vec2 w = sub(g.centre, origin);
    const double along = w.x * direction.x + w.y * direction.y;
    const double off = std::fabs(cross(direction, w));
    if (off > g.radius + 1e-9 || along < -g.radius || along - g.radius > best.distance) continue;
    for (std::size_t i = g.first; i < g.first + g.count; ++i) hit_segment(world.segments[i], origin, direction, best);
  }
  return best;
}

bool segments_intersect(const Segment& s, const Segment& t) {
  const Vec2 r = sub(s.b, s.a), q = sub(t.b, t.a);
  const double denom = cross(r, q);
  const Vec2 w = sub(t.a, s.a);
  if (std::fabs(denom) < 1e-12) return false;
  const double a = cross(w, q) / denom, b = cross(w, r) / denom;
  return a >= 0.0 && a <= 1.0 && b >= 0.0 && b <= 1.0;
}

}  // namespace corvid::sim
