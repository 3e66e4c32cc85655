#include "corvid/sim/sonar_cone.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace corvid::sim {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// A corner's own faces pass through it: only what lies this much nearer
// along its ray hides it (float rounding of a face's end is far smaller).
constexpr double kEdgeCover_m = 1e-6;

// Directions inside the wedge are written as slopes s = y / x in the
// sonar's frame (x along the axis, y to the left): monotonic in the angle
// and free of trigonometry. The ray of slope s is (1, s) / sqrt(1 + s^2).
struct Item {
  double lo = 0.0, hi = 0.0;  // the slopes it spans inside the wedge
  bool round = false;
  bool echoes = false;
  double limit_m = 0.0;  // heard out to this distance
  // Flat: the line n . p = c, n the unit normal from the sonar towards it,
  // c > 0 its distance. Round: centre (px, py) and radius r.
  double nx = 0.0, ny = 0.0, c = 0.0;
  double px = 0.0, py = 0.0, r = 0.0;
};

// Distance along the ray of slope s to the item (its line or circle).
double distance_at(const Item& it, double s) {
  const double norm = std::sqrt(1.0 + s * s);
  if (!it.round) return it.c * norm / (it.nx + it.ny * s);
  const double ux = 1.0 / norm, uy = s / norm;
  const double along = it.px * ux + it.py * uy;
  const double off2 = it.px * it.px + it.py * it.py - along * along;
  return along - std::sqrt(std::max(0.0, it.r * it.r - off2));
}

// The nearest the item comes over the slopes [a, b]: at its foot (the
// perpendicular of a line, the centre's direction for a circle) when that
// lies inside, else at one end, since distance grows away from the foot.
double nearest_over(const Item& it, double a, double b) {
  // The foot counts only in front of the sonar (x > 0).
  const double ahead = it.round ? it.px : it.nx;
  const double foot = it.round ? it.py / it.px : it.ny / it.nx;
  if (ahead > 0.0 && foot >= a && foot <= b) {
    return it.round ? std::hypot(it.px, it.py) - it.r : it.c;
  }
  return std::min(distance_at(it, a), distance_at(it, b));
}

// The slope at which nearest_over finds its nearest point.
double nearest_slope(const Item& it, double a, double b) {
  const double ahead = it.round ? it.px : it.nx;
  const double foot = it.round ? it.py / it.px : it.ny / it.nx;
  if (ahead > 0.0 && foot >= a && foot <= b) return foot;
  return distance_at(it, a) <= distance_at(it, b) ? a : b;
}

// Whether a circle of radius `r` at `p` (the sonar's frame) lies wholly
// beyond `reach_m` of the sonar; squares, not std::hypot: it runs for every
// polygon near each cone.
bool beyond(const Vec2& p, double r, double reach_m) {
  const double out_m = reach_m + r;
  return p.x * p.x + p.y * p.y > out_m * out_m;
}

// Whether it lies wholly outside one of the wedge's two edges, whose unit
// normals point into it ({t x - y >= 0, t x + y >= 0}, divided by edge_norm).
bool outside_wedge(const Vec2& p, double r, double t, double edge_norm) {
  return (t * p.x - p.y) / edge_norm < -r || (t * p.x + p.y) / edge_norm < -r;
}

// How far the sonar stands on a face's free side (its line's distance); a
// face whose free side does not hold the sonar is hidden by its own polygon.
double facing_m(const Segment& s, const Vec2& origin) {
  return s.free_normal.x * (origin.x - s.a.x) + s.free_normal.y * (origin.y - s.a.y);
}

// The nearest polygon corner inside the wedge and within the edge range
// that the sound reaches: one of its two faces turned towards the sonar
// (else its own polygon hides it) and no item nearer along its ray. Its
// own faces end at it, on the ray's slope exactly, so they are no cover.
template <typename Local>
double nearest_edge_m(const World& world, const Cone& cone, const Local& local,
                      const std::array<Item, kMaxConeItems>& items, int n) {
  const double t = cone.tan_half_width;
  const double edge_norm = std::sqrt(1.0 + t * t);
  const double reach_m = std::min(cone.edge_range_m, cone.max_range_m);
  double best = kInfinity;
  for (const SegmentGroup& g : world.groups) {
    if (g.circle >= 0) continue;
    const Vec2 gc = local(g.centre);
    if (beyond(gc, g.radius, reach_m) || outside_wedge(gc, g.radius, t, edge_norm)) continue;
    for (std::size_t k = g.first; k < g.first + g.count; ++k) {
      const Segment& s = world.segments[k];
      const Segment& before = world.segments[k == g.first ? g.first + g.count - 1 : k - 1];
      const Vec2 v = local(s.a);
      if (!(v.x > 0.0) || std::abs(v.y) > t * v.x) continue;
      const double d = std::sqrt(v.x * v.x + v.y * v.y);
      const double slope = v.y / v.x;
      if (d > reach_m * beam_reach(cone, slope) || d >= best) continue;
      if (!(facing_m(s, cone.origin) > 0.0) && !(facing_m(before, cone.origin) > 0.0)) continue;
      bool hidden = false;
      for (int i = 0; i < n && !hidden; ++i) {
        const Item& it = items[static_cast<std::size_t>(i)];
        hidden = slope > it.lo && slope < it.hi && distance_at(it, slope) < d - kEdgeCover_m;
      }
      if (!hidden) best = d;
    }
  }
  return best;
}

}  // namespace

double beam_reach(const Cone& cone, double slope) {
  if (cone.edge_sensitivity >= 1.0) return 1.0;
  const double off = std::min(1.0, std::atan(std::abs(slope)) / cone.half_width_rad);
  return 1.0 - (1.0 - cone.edge_sensitivity) * off * off;
}

double round_echo_range_m(double radius_m, double reference_radius_m, double reference_range_m, double max_range_m) {
  return std::min(max_range_m, reference_range_m * std::cbrt(radius_m / reference_radius_m));
}

std::optional<double> cone_echo_m(const World& world, const std::vector<double>& circle_range_m, const Cone& cone,
                                  double* silent_m) {
  if (silent_m != nullptr) *silent_m = kInfinity;
  const double ca = std::cos(cone.axis_rad), sa = std::sin(cone.axis_rad);
  const auto local = [&](const Vec2& p) {
    const double dx = p.x - cone.origin.x, dy = p.y - cone.origin.y;
    return Vec2{ca * dx + sa * dy, -sa * dx + ca * dy};
  };
  const double t = cone.tan_half_width;
  // Unit normals of the wedge's two edges, pointing into it.
  const double edge_norm = std::sqrt(1.0 + t * t);

  std::array<Item, kMaxConeItems> items;
  int n = 0;
  const auto add = [&](const Item& it) {
    if (n < kMaxConeItems) items[static_cast<std::size_t>(n++)] = it;
  };

  for (const SegmentGroup& g : world.groups) {
    // Cull the polygon by its bounding circle: beyond the range, or wholly
    // outside one of the wedge's edges.
    const Vec2 gc = local(g.centre);
    if (beyond(gc, g.radius, cone.max_range_m) || outside_wedge(gc, g.radius, t, edge_norm)) continue;

    if (g.circle >= 0) {
      const Circle& circle = world.circles[static_cast<std::size_t>(g.circle)];
      Item it;
      it.round = it.echoes = true;
      it.limit_m = circle_range_m[static_cast<std::size_t>(g.circle)];
      const Vec2 p = local(circle.centre);
      it.px = p.x;
      it.py = p.y;
      it.r = circle.radius;
      const double d2 = p.x * p.x + p.y * p.y;
      if (d2 <= it.r * it.r) return 0.0;  // the transducer touches it
      // Wholly behind the transducer's face: no ray ahead meets it (the
      // tangents below would give slopes, and distances behind, negative).
      if (p.x <= -it.r) continue;
      if (outside_wedge(p, it.r, t, edge_norm)) continue;
      const double a = p.x * p.x - it.r * it.r;
      if (a > 0.0) {
        // The tangents from the sonar: slopes s with |s px - py| = r sqrt(1 + s^2).
        const double root = it.r * std::sqrt(d2 - it.r * it.r);
        it.lo = std::max(-t, (p.x * p.y - root) / a);
        it.hi = std::min(t, (p.x * p.y + root) / a);
      } else {
        // It reaches beside the sonar, where a tangent has no slope: angles.
        const double centre = std::atan2(p.y, p.x), half = std::asin(it.r / std::sqrt(d2));
        const double h = cone.half_width_rad;
        const double lo = std::max(-h, centre - half), hi = std::min(h, centre + half);
        if (!(lo < hi)) continue;
        it.lo = std::tan(lo);
        it.hi = std::tan(hi);
      }
      if (it.lo < it.hi) add(it);
      continue;
    }

    for (std::size_t k = g.first; k < g.first + g.count; ++k) {
      const Segment& s = world.segments[k];
      // Seen from behind: hidden by another face of the same polygon.
      const double behind = facing_m(s, cone.origin);
      if (!(behind > 0.0)) continue;
      // Clip the face to the wedge {t x - y >= 0, t x + y >= 0}.
      const Vec2 p0 = local(s.a), p1 = local(s.b);
      double u0 = 0.0, u1 = 1.0;
      bool inside = true;
      for (const double sign : {-1.0, 1.0}) {
        const double v0 = t * p0.x + sign * p0.y, v1 = t * p1.x + sign * p1.y;
        if (v0 < 0.0 && v1 < 0.0) {
          inside = false;
          break;
        }
        if (v0 < 0.0) u0 = std::max(u0, v0 / (v0 - v1));
        if (v1 < 0.0) u1 = std::min(u1, v0 / (v0 - v1));
      }
      if (!inside || u0 >= u1) continue;
      const Vec2 q0{p0.x + u0 * (p1.x - p0.x), p0.y + u0 * (p1.y - p0.y)};
      const Vec2 q1{p0.x + u1 * (p1.x - p0.x), p0.y + u1 * (p1.y - p0.y)};
      if (q0.x <= 0.0 || q1.x <= 0.0) continue;  // only the apex itself
      Item it;
      it.lo = std::max(-t, std::min(q0.y / q0.x, q1.y / q1.x));
      it.hi = std::min(t, std::max(q0.y / q0.x, q1.y / q1.x));
      if (!(it.lo < it.hi)) continue;
      // The normal towards the face is the reverse of its free side's.
      const Vec2 fn{ca * s.free_normal.x + sa * s.free_normal.y, -sa * s.free_normal.x + ca * s.free_normal.y};
      it.nx = -fn.x;
      it.ny = -fn.y;
      it.c = behind;
      it.limit_m = cone.max_range_m;
      // Figure 11 compares the face's normal with the sonar's axis, not with
      // the direction some part of the beam reaches the face from: a flat
      // face tilted more than specular_deg from the transducer's face sends
      // the whole burst away, however wide the beam. The normal towards the
      // face against the axis (1, 0) is it.nx. Round walls always echo.
      it.echoes = s.round || it.nx >= cone.cos_specular;
      if (nearest_over(it, it.lo, it.hi) > cone.max_range_m) continue;
      add(it);
    }
  }

  // Between two consecutive span ends the same item is nearest all the way
  // across (faces of different polygons are taken not to cross), so the
  // nearest echo is the least, over those intervals, of the nearest point
  // of the item the interval's middle ray meets, if that item echoes.
  std::array<double, 2 * kMaxConeItems + 2> ends;
  std::size_t m = 0;
  ends[m++] = -t;
  ends[m++] = t;
  for (int i = 0; i < n; ++i) {
    ends[m++] = items[static_cast<std::size_t>(i)].lo;
    ends[m++] = items[static_cast<std::size_t>(i)].hi;
  }
  std::sort(ends.begin(), ends.begin() + static_cast<std::ptrdiff_t>(m));
  double best = kInfinity;
  for (std::size_t e = 0; e + 1 < m; ++e) {
    const double a = ends[e], b = ends[e + 1];
    if (!(b > a)) continue;
    const double mid = 0.5 * (a + b);
    const Item* front = nullptr;
    double front_m = kInfinity;
    for (int i = 0; i < n; ++i) {
      const Item& it = items[static_cast<std::size_t>(i)];
      if (mid <= it.lo || mid >= it.hi) continue;
      const double d = distance_at(it, mid);
      if (d < front_m) {
        front_m = d;
        front = &it;
      }
    }
    if (front == nullptr) continue;
    if (!front->echoes) {
      if (silent_m != nullptr) *silent_m = std::min(*silent_m, nearest_over(*front, a, b));
      continue;
    }
    const double d = nearest_over(*front, a, b);
    if (cone.edge_sensitivity < 1.0 && d > front->limit_m * beam_reach(cone, nearest_slope(*front, a, b))) {
      // Too far for where it lies in the beam; the part of it nearest the
      // axis, farther but heard better, may still answer.
      const double s0 = std::clamp(0.0, a, b);
      const double d0 = distance_at(*front, s0);
      if (d0 <= front->limit_m * beam_reach(cone, s0) && d0 < best) best = d0;
      continue;
    }
    if (d <= front->limit_m && d < best) best = d;
  }
  if (cone.edge_range_m > 0.0) best = std::min(best, nearest_edge_m(world, cone, local, items, n));
  if (best == kInfinity) return std::nullopt;
  return best;
}

}  // namespace corvid::sim
