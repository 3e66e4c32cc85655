#include "corvid/sim/robot.hpp"

#include "corvid/sim/sonar_cone.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace corvid::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

double approach(double current, double target, double max_delta) {
  return current + std::clamp(target - current, -max_delta, max_delta);
}

Vec2 to_world(const Pose& pose, const Vec2& local) {
  const double c = std::cos(pose.heading), s = std::sin(pose.heading);
  return {pose.x + c * local.x - s * local.y, pose.y + s * local.x + c * local.y};
}

}  // namespace

std::array<SonarMount, kSensorCount> default_mounts(const RobotParams& r) {
  const auto placed = sonar_placements(r.length_m, r.width_m);
  std::array<SonarMount, kSensorCount> mounts{};
  for (std::size_t i = 0; i < mounts.size(); ++i) {
    mounts[i] = {{placed[i].x_m, placed[i].y_m}, placed[i].axis_deg * (kPi / 180.0)};
  }
  return mounts;
}

SimRobot::SimRobot(const World& world, const RobotParams& robot, const SonarParams& sonar, std::uint64_t seed)
    : world_(world),
      robot_(robot),
      sonar_(sonar),
      mounts_(default_mounts(robot)),
      rng_(seed),
      half_cone_rad_(sonar.cone_deg * kPi / 360.0),
      tan_half_cone_(std::tan(half_cone_rad_)),
      cos_specular_(std::cos(sonar.specular_deg * kPi / 180.0)) {
  for (const Circle& c : world_.circles) {
    circle_range_m_.push_back(round_echo_range_m(c.radius, sonar_.thin_reference_radius_m,
                                                 sonar_.thin_reference_range_m * sonar_.thin_range_scale,
                                                 sonar_.max_range_m));
  }
}

bool SimRobot::footprint_free(const Pose& pose, double margin_m) const {
  const double fx = robot_.length_m / 2.0 + margin_m, sy = robot_.width_m / 2.0 + margin_m;
  const Vec2 corners[4] = {to_world(pose, {fx, sy}), to_world(pose, {fx, -sy}), to_world(pose, {-fx, -sy}),
                           to_world(pose, {-fx, sy})};
  for (int i = 0; i < 4; ++i) {
    const Segment edge{corners[i], corners[(i + 1) % 4], false, {}};
    for (const SegmentGroup& g : world_.groups) {
      // The edge (at most a body diagonal long) cannot reach a polygon
      // whose bounding circle is farther than that from its start.
      const double reach = std::hypot(edge.b.x - edge.a.x, edge.b.y - edge.a.y) + g.radius;
      if (std::hypot(g.centre.x - edge.a.x, g.centre.y - edge.a.y) > reach) continue;
      for (std::size_t k = g.first; k < g.first + g.count; ++k) {
        if (segments_intersect(edge, world_.segments[k])) return false;
      }
    }
  }
  // No edge crosses any polygon: a polygon now lies wholly inside the
  // footprint or wholly outside it. A chair leg is smaller than the body,
  // and one wholly inside crosses no edge either; one corner of each
  // polygon tells which.
  const double c = std::cos(pose.heading), s = std::sin(pose.heading);
  for (const SegmentGroup& g : world_.groups) {
    if (g.count == 0) continue;
    const Vec2& v = world_.segments[g.first].a;
    const double dx = v.x - pose.x, dy = v.y - pose.y;
    if (std::fabs(c * dx + s * dy) < fx && std::fabs(-s * dx + c * dy) < sy) return false;
  }
  return world_.free({pose.x, pose.y});
}

bool SimRobot::set_pose(const Pose& pose) {
  if (!footprint_free(pose)) return false;
  pose_ = pose;
  forward_ = turn_ = 0.0;
  in_contact_ = false;
  return true;
}

Pose SimRobot::random_free_pose(Rng& rng) const {
  for (int attempt = 0; attempt < 10000; ++attempt) {
    const Pose p{world_.min.x + (world_.max.x - world_.min.x) * static_cast<double>(rng.uniform()),
                 world_.min.y + (world_.max.y - world_.min.y) * static_cast<double>(rng.uniform()),
                 2.0 * kPi * static_cast<double>(rng.uniform())};
    // Half a body of clearance all round, so the robot does not start
    // touching, nor with a thin leg in the blind corners beside its body,
    // where no cone hears it: the rays below pass between thin legs.
    const double margin = robot_.length_m / 2.0;
    if (!footprint_free(p, margin)) continue;
    bool clear = true;
    for (double a = 0.0; a < 2.0 * kPi && clear; a += kPi / 4.0) {
      const RayHit hit = cast_ray(world_, {p.x, p.y}, {std::cos(a), std::sin(a)}, 10.0);
      clear = !hit.hit || hit.distance > robot_.length_m * 0.71 + margin;
    }
    if (clear) return p;
  }
  return pose_;
}

void SimRobot::set_track_power(double left, double right) {
  left_ = std::clamp(left, -1.0, 1.0);
  right_ = std::clamp(right, -1.0, 1.0);
}

Motion SimRobot::kinematics(const Motion& from, double want_forward, double want_turn, double dt, bool collide) const {
  Motion m = from;
  m.forward = approach(from.forward, want_forward, robot_.forward_acceleration * dt);
  m.turn = approach(from.turn, want_turn, robot_.turn_acceleration * dt);
  m.blocked = false;
  const double v = m.forward * robot_.max_speed_mps;
  const double omega = -m.turn * robot_.max_turn_rps;  // positive turn = right = clockwise
  if (v == 0.0 && omega == 0.0) return m;
  const double mid = from.pose.heading + omega * dt / 2.0;
  const Pose next{from.pose.x + v * std::cos(mid) * dt, from.pose.y + v * std::sin(mid) * dt,
                  from.pose.heading + omega * dt};
  if (!collide || footprint_free(next)) {
    m.pose = next;
    return m;
  }
  // Blocked: the tracks stall against the obstacle.
  m.blocked = true;
  m.forward = 0.0;
  m.turn = 0.0;
  return m;
}

void SimRobot::walk_movers(double dt) {
  const double c = std::cos(pose_.heading), s = std::sin(pose_.heading);
  // From a circle's centre to the footprint, in the body's frame.
  const auto gap_m = [&](const Vec2& p) {
    const double dx = p.x - pose_.x, dy = p.y - pose_.y;
    const double along = std::max(0.0, std::fabs(c * dx + s * dy) - robot_.length_m / 2.0);
    const double across = std::max(0.0, std::fabs(-s * dx + c * dy) - robot_.width_m / 2.0);
    return std::hypot(along, across);
  };
  for (Mover& m : world_.movers) {
    const Polygon& circle = world_.obstacles[m.obstacle];
    const double next_m = m.travelled_m + m.speed_mps * dt;
    const Vec2 at = world_.mover_at(m, next_m);
    // It waits rather than step nearer a robot already within a step of it.
    const double gap_next_m = gap_m(at);
    if (gap_next_m < circle.radius + kMoverWait_m && gap_next_m < gap_m(circle.centre)) {
      m.waited_s += dt;
      if (m.waited_s >= kMoverPatience_s) {
        m.travelled_m = World::turned_back(m);
        m.waited_s = 0.0;
      }
      continue;
    }
    m.waited_s = 0.0;
    m.travelled_m = next_m;
    world_.move_obstacle(m.obstacle, at);
  }
}

void SimRobot::advance(double dt) {
  if (!world_.movers.empty()) walk_movers(dt);
  // Track powers back to the thesis's forward/turn (left = f + t), as the
  // tracks render them.
  const double left = track_speed(left_, robot_.dead_zone, robot_.left_track_gain);
  const double right = track_speed(right_, robot_.dead_zone, robot_.right_track_gain);
  const double want_forward = (left + right) / 2.0, want_turn = (left - right) / 2.0 * robot_.turn_rate_scale;
  const Motion m = kinematics(motion(), want_forward, want_turn, dt);
  const bool moved = m.pose.x != pose_.x || m.pose.y != pose_.y || m.pose.heading != pose_.heading;
  const double started_s = elapsed_s_;
  elapsed_s_ += dt;
  if (stalled_) {
    forward_ = m.forward;
    turn_ = m.turn;
    return;
  }
  if (m.blocked) {
    // One contact counts once.
    if (!in_contact_) {
      ++collisions_;
      last_collision_ = {motion(), want_forward, want_turn, dt, started_s};
    }
    forward_ = m.forward;
    turn_ = m.turn;
    in_contact_ = true;
    return;
  }
  forward_ = m.forward;
  turn_ = m.turn;
  if (!moved) return;
  pose_ = m.pose;
  // Contact ends once the robot is clear by a centimetre, so creeping
  // along a wall it touches is one collision, not one per tick.
  if (in_contact_ && footprint_free(pose_, 0.01)) in_contact_ = false;
}

std::optional<double> SimRobot::true_range_m(int sensor) const {
  return true_range_at(pose_, sensor);
}

std::optional<double> SimRobot::true_range_at(const Pose& pose, int sensor, double* silent_m) const {
  const SonarMount& m = mounts_[static_cast<std::size_t>(sensor)];
  Cone cone;
  cone.origin = to_world(pose, m.offset);
  cone.axis_rad = pose.heading + m.angle;
  cone.half_width_rad = half_cone_rad_;
  cone.tan_half_width = tan_half_cone_;
  cone.max_range_m = sonar_.max_range_m;
  cone.cos_specular = cos_specular_;
  cone.edge_range_m = sonar_.edge_range_m;
  cone.edge_sensitivity = sonar_.edge_sensitivity;
  // Echoes nearer than the SRF02's minimum range are heard here at their
  // distance; the chip's model (FakeSrf02Bus) reports them at its minimum.
  return cone_echo_m(world_, circle_range_m_, cone, silent_m);
}

bool SimRobot::drops(int sensor) {
  const double p = sonar_.dropout_probability;
  if (sonar_.dropout_burst <= 1.0) return static_cast<double>(rng_.uniform()) < p;
  // Two states (Gilbert's channel): a run ends with 1 / burst each
  // ranging, and starts at the rate that keeps the dropped share at p.
  bool& dropping = in_dropout_[static_cast<std::size_t>(sensor)];
  const double u = static_cast<double>(rng_.uniform());
  if (dropping) {
    dropping = u >= 1.0 / sonar_.dropout_burst;
  } else {
    dropping = p < 1.0 && u < p / ((1.0 - p) * sonar_.dropout_burst);
  }
  return dropping;
}

std::optional<double> SimRobot::sonar_range_m(int sensor) {
  double silent_m = std::numeric_limits<double>::infinity();
  std::optional<double> range = true_range_at(pose_, sensor, &silent_m);
  last_true_m_[static_cast<std::size_t>(sensor)] = range;
  if (drops(sensor)) return std::nullopt;
  if (sonar_.multipath_probability > 0.0 && std::isfinite(silent_m) &&
      static_cast<double>(rng_.uniform()) < sonar_.multipath_probability) {
    const double path_m = kMultipathStretch * silent_m;
    if (path_m <= sonar_.max_range_m && (!range || path_m < *range)) range = path_m;
  }
  if (range && sonar_.noise_sd_m > 0.0)
    range = std::max(0.0, *range + sonar_.noise_sd_m * static_cast<double>(rng_.normal()));
  return range;
}

void SimClock::sleep_until_ns(std::int64_t deadline_ns) {
  while (now_ < deadline_ns) {
    const std::int64_t dt = std::min(step_ns_, deadline_ns - now_);
    advance_(static_cast<double>(dt) * 1e-9);
    now_ += dt;
  }
}

SimulatedCorvid::SimulatedCorvid(const World& world, const SimConfig& config, std::uint64_t seed)
    : config_(config),
      robot_(world, config.robot, config.sonar, seed),
      clock_([this](double dt) { advance(dt); }, static_cast<std::int64_t>(kTick_s * 1e9)),
      bus_(clock_, "sim-i2c", seed ^ 0x5A5AU),
      sabertooth_(clock_, config.sabertooth_address) {
  for (std::uint8_t address : config_.addresses) bus_.add(address).inside_minimum_cm = config.sonar.inside_minimum_cm;
  bus_.keep_transfers(false);
  sabertooth_.keep_bytes(false);
  bus_.set_range_source([this](const Srf02Chip& chip) -> std::optional<double> {
    for (int p = 0; p < kSensorCount; ++p) {
      if (config_.addresses[static_cast<std::size_t>(p)] == chip.address) {
        const auto m = robot_.sonar_range_m(wiring_[static_cast<std::size_t>(p)]);
        if (!m) return std::nullopt;
        return *m * 100.0;
      }
    }
    return std::nullopt;
  });
}

void SimulatedCorvid::advance(double dt_s) {
  const double m1 = static_cast<double>(sabertooth_.motor1()), m2 = static_cast<double>(sabertooth_.motor2());
  robot_.set_track_power(config_.left_motor == 1 ? m1 : m2, config_.left_motor == 1 ? m2 : m1);
  robot_.advance(dt_s);
}

}  // namespace corvid::sim
