#include "corvid/sim/world.hpp"

#include <algorithm>
#include <cmath>

namespace corvid::sim {
namespace {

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
