#include "collision_probe.hpp"

#include "corvid/body.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>

namespace corvid::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

Vec2 to_local(const Pose& p, const Vec2& w) {
  const double dx = w.x - p.x, dy = w.y - p.y, c = std::cos(p.heading), s = std::sin(p.heading);
  return {c * dx + s * dy, -s * dx + c * dy};
}

Vec2 to_world(const Pose& p, const Vec2& l) {
  const double c = std::cos(p.heading), s = std::sin(p.heading);
  return {p.x + c * l.x - s * l.y, p.y + s * l.x + c * l.y};
}

bool intersection(const Segment& s, const Segment& t, Vec2& at) {
  const double rx = s.b.x - s.a.x, ry = s.b.y - s.a.y, qx = t.b.x - t.a.x, qy = t.b.y - t.a.y;
  const double denom = rx * qy - ry * qx;
  if (std::fabs(denom) < 1e-12) return false;
  const double wx = t.a.x - s.a.x, wy = t.a.y - s.a.y;
  const double a = (wx * qy - wy * qx) / denom, b = (wx * ry - wy * rx) / denom;
  if (a < 0.0 || a > 1.0 || b < 0.0 || b > 1.0) return false;
  at = {s.a.x + a * rx, s.a.y + a * ry};
  return true;
}

const char* part_of(const Vec2& c, double half_length, double half_width) {
  constexpr double kEdge = 0.01;
  const bool front = c.x > half_length - kEdge, back = c.x < -half_length + kEdge;
  const bool left = c.y > half_width - kEdge, right = c.y < -half_width + kEdge;
  if (front && left) return "front-left corner";
  if (front && right) return "front-right corner";
  if (back && left) return "back-left corner";
  if (back && right) return "back-right corner";
  if (front) return "front";
  if (back) return "back";
  if (left) return "left side";
  if (right) return "right side";
  return "inside";
}

nlohmann::json motors(MotorState m) {
  return {m.forward, m.turn};
}

}  // namespace

void CollisionProbe::begin(std::uint64_t seed, int phase) {
  seed_ = seed;
  phase_ = phase;
  history_.clear();
}

void CollisionProbe::after_step(const SimRobot& robot, const Pose& before, const StepResult& r,
                                std::uint64_t collisions) {
  const MotorState previous = history_.empty() ? MotorState{} : history_.back().commanded;
  history_.push_back({before, r.memory, r.plan.motors});
  if (robot.collisions() == collisions) return;
  const CollisionTick& tick = robot.last_collision();
  const World& world = robot.world();
  const double half_length = robot.params().length_m / 2.0, half_width = robot.params().width_m / 2.0;
  // Replay the tick without the check: the footprint where it would have
  // gone, and where its edges cross the obstacle's.
  const Pose next = robot.kinematics(tick.from, tick.want_forward, tick.want_turn, tick.dt_s, false).pose;
  const Vec2 corners[4] = {to_world(next, {half_length, half_width}), to_world(next, {half_length, -half_width}),
                           to_world(next, {-half_length, -half_width}), to_world(next, {-half_length, half_width})};
  Vec2 sum{};
  int hits = 0;
  bool round = false;
  int group = -1;
  for (int e = 0; e < 4; ++e) {
    const Segment edge{corners[e], corners[(e + 1) % 4], false, {}};
    for (std::size_t g = 0; g < world.groups.size(); ++g) {
      const SegmentGroup& sg = world.groups[g];
      for (std::size_t k = sg.first; k < sg.first + sg.count; ++k) {
        Vec2 at;
        if (!intersection(edge, world.segments[k], at)) continue;
        sum.x += at.x;
        sum.y += at.y;
        ++hits;
        round = round || world.segments[k].round;
        group = static_cast<int>(g);
      }
    }
  }
  const Vec2 contact_w = hits > 0 ? Vec2{sum.x / hits, sum.y / hits} : Vec2{next.x, next.y};
  const Vec2 contact = to_local(tick.from.pose, contact_w);

  // Was it remembered: the nearest remembered point to the contact, at this
  // step's start and at any step of the run before, in the world frame;
  // and, if a point near it was forgotten, when last and why.
  constexpr double kNear_m = 0.08;
  double now_m = 1e9, ever_m = 1e9;
  int ever_steps_ago = -1, forgotten_steps_ago = -1;
  ForgottenPoint forgotten;
  const auto from_contact = [&](const Pose& pose, const std::array<float, 2>& q) {
    const Vec2 w = to_world(pose, {static_cast<double>(q[0]), static_cast<double>(q[1])});
    return std::hypot(w.x - contact_w.x, w.y - contact_w.y);
  };
  for (std::size_t h = 0; h < history_.size(); ++h) {
    const Past& past = history_[h];
    const int steps_ago = static_cast<int>(history_.size() - 1 - h);
    for (int k = 0; k < past.memory.shown; ++k) {
      const double d = from_contact(past.pose, past.memory.points_m[static_cast<std::size_t>(k)]);
      if (h + 1 == history_.size()) now_m = std::min(now_m, d);
      if (d < ever_m) ever_m = d;
      if (d < kNear_m) ever_steps_ago = steps_ago;
    }
    for (int k = 0; k < past.memory.forgotten; ++k) {
      const ForgottenPoint& gone = past.memory.forgotten_points[static_cast<std::size_t>(k)];
      if (from_contact(past.pose, gone.at_m) >= kNear_m) continue;
      forgotten_steps_ago = steps_ago;
      forgotten = gone;
    }
  }
  // Which sonars had it in their cone at the step's start, and which heard
  // about its distance.
  nlohmann::json in_cone = nlohmann::json::array(), heard = nlohmann::json::array();
  const auto mounts = default_mounts(robot.params());
  const Vec2 at_start = to_local(before, contact_w);
  for (int i = 0; i < kSensorCount; ++i) {
    const SonarMount& m = mounts[static_cast<std::size_t>(i)];
    const double dx = at_start.x - m.offset.x, dy = at_start.y - m.offset.y;
    const double off = std::remainder(std::atan2(dy, dx) - m.angle, 2.0 * kPi);
    if (std::fabs(off) > kSonarCone_deg * kPi / 360.0) continue;
    in_cone.push_back(i);
    if (r.record.frame.status[static_cast<std::size_t>(i)] != SensorStatus::no_echo &&
        std::fabs(static_cast<double>(r.record.frame.distances_m(i)) - std::hypot(dx, dy)) < 0.06)
      heard.push_back(i);
  }
  nlohmann::json distances = nlohmann::json::array(), statuses = nlohmann::json::array();
  for (int i = 0; i < kSensorCount; ++i) {
    distances.push_back(r.record.frame.distances_m(i));
    statuses.push_back(to_string(r.record.frame.status[static_cast<std::size_t>(i)]));
  }
  const double since_start_s = tick.time_s - static_cast<double>(r.started_ns) * 1e-9;
  nlohmann::json line = {
      {"seed", seed_},
      {"phase", phase_},
      {"goal", to_string(r.record.goal)},
      {"mode", to_string(r.record.mode)},
      {"step", history_.size() - 1},
      {"ms_into_step", std::lround(since_start_s * 1000.0)},
      // Before the command was sent (the sonars are still being read) the
      // previous step's command is what the tracks run on.
      {"under", since_start_s * 1e9 < static_cast<double>(r.finished_ns - r.started_ns) ? "previous" : "this"},
      {"previous_command", motors(previous)},
      {"action", to_string(r.plan.action)},
      {"explored", r.plan.explored},
      {"escaping", r.escaping},
      {"stalled", r.stalled},
      {"ungoverned", motors(apply_action(previous, r.plan.action, ActionParams{}))},
      {"command", motors(r.plan.motors)},
      {"room", {r.room.ahead_m, r.room.behind_m, r.room.turn_left, r.room.turn_right}},
      {"true_speed", {tick.from.forward, tick.from.turn}},
      {"wanted_speed", {tick.want_forward, tick.want_turn}},
      {"contact_robot_frame", {contact.x, contact.y}},
      {"part", part_of(contact, half_length, half_width)},
      {"round", round},
      {"obstacle_group", group},
      {"remembered_now_m", now_m},
      {"remembered_ever_m", ever_m},
      {"remembered_steps_ago", ever_steps_ago},
      {"forgotten_steps_ago", forgotten_steps_ago},
      {"forgotten_why", forgotten_steps_ago >= 0 ? to_string(forgotten.why) : ""},
      {"forgotten_placed_by", forgotten.placed_by},
      {"forgotten_cleared_by", forgotten.cleared_by},
      {"forgotten_cleared_reading_m", forgotten.cleared_reading_m},
      {"forgotten_at_robot_frame", forgotten.at_m},
      {"forgotten_cleared_off_deg",
       std::acos(std::min(1.0, static_cast<double>(forgotten.cleared_along))) * 180.0 / kPi},
      {"memory_count", r.memory.count},
      {"in_cone", in_cone},
      {"heard", heard},
      {"distances", distances},
      {"status", statuses},
      {"contact_at_start", {at_start.x, at_start.y}},
      {"world", {contact_w.x, contact_w.y}},
  };
  out_ << line.dump() << "\n";
}

}  // namespace corvid::sim
