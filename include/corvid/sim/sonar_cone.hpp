// The echo a sonar hears from the whole of its cone, computed from the
// geometry rather than from sampled rays: the nearest point of every face
// and round obstacle inside the cone's wedge that the sound reaches
// unobstructed and that sends it back (thesis 6.2, Figure 11), within the
// range each can be heard from. A thin leg between two sampled rays would
// vanish; here nothing inside the wedge can.
#pragma once

#include "corvid/sim/world.hpp"

#include <optional>
#include <vector>

namespace corvid::sim {

struct Cone {
  Vec2 origin;
  double axis_rad = 0.0;        // world frame, counter-clockwise from +x
  double half_width_rad = 0.0;  // half the cone's opening angle (< 90 degrees)
  double tan_half_width = 0.0;  // its tangent (the caller keeps it: a tangent per echo shows)
  double max_range_m = 0.0;
  // cos(specular_deg): a flat face echoes when the angle between its
  // normal and the sonar's axis is at most specular_deg.
  double cos_specular = 0.0;
  // Where two faces of a polygon meet (a box's corner, a door jamb), the
  // edge diffracts a weak echo back from any angle, while both faces may
  // send the burst away; heard out to this, 0 = never (SonarParams).
  double edge_range_m = 0.0;
  // The beam's fall-off: what lies at the cone's edge is heard out to this
  // share of its on-axis range, the share falling with the square of the
  // angle off the axis (1: a flat cone, the thesis's).
  double edge_sensitivity = 1.0;
};

// The share of its on-axis range out to which a target is heard at
// `slope` (tan of its angle off the axis) in `cone`.
double beam_reach(const Cone& cone, double slope);

// The most items (faces and circles inside the wedge and the range) one
// echo considers; more are passed over, nearest-first is not guaranteed.
// A 40 degree wedge of 6 m in the shipped worlds holds fewer than 30.
inline constexpr int kMaxConeItems = 256;

// Distance to the nearest echo, or nothing. `circle_range_m[i]` is the
// farthest World::circles[i] is heard from.
// With `silent_m`, also the distance of the nearest flat face in the cone
// that sends the burst away and hides what lies behind it (infinity if
// none): where a multipath echo starts.
std::optional<double> cone_echo_m(const World& world, const std::vector<double>& circle_range_m, const Cone& cone,
                                  double* silent_m = nullptr);

// The farthest a round obstacle of `radius_m` is heard from, given a
// measured reference (a pole of `reference_radius_m` heard out to
// `reference_range_m`) and the sonar's own limit. A long pole returns an
// echo that falls with range as radius / range^3 (its face is flat along
// the pole, curved across it), a wall as 1 / range^2: at the detection
// threshold, range grows as the cube root of the radius.
double round_echo_range_m(double radius_m, double reference_radius_m, double reference_range_m, double max_range_m);

}  // namespace corvid::sim
