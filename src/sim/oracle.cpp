#include "corvid/sim/oracle.hpp"

#include "corvid/encoding.hpp"
#include "corvid/sim/fake_srf02_bus.hpp"

#include <algorithm>
#include <cmath>

namespace corvid::sim {
float reported_m(std::optional<double> range_m, const Srf02ArrayConfig& sonars) {
  // The chain a range goes through: the simulated chip (FakeSrf02Bus)
  // hears nothing beyond its farthest range, lifts what is nearer than it
  // can report, and rounds to whole centimetres; the driver (Srf02Array)
  // reports no echo and anything beyond its maximum as the maximum, and
  // what is nearer than its minimum as the minimum.
  const float maximum_m = static_cast<float>(sonars.maximum_range_cm) / 100.0F;
  if (!range_m) return maximum_m;
  const double cm = *range_m * 100.0;
  if (cm > FakeSrf02Bus::kFarthestCm) return maximum_m;
  const long value = std::lround(std::max(cm, static_cast<double>(FakeSrf02Bus::kClosestReportCm)));
  if (value == 0 || value > sonars.maximum_range_cm) return maximum_m;
  if (value < sonars.minimum_range_cm) return static_cast<float>(sonars.minimum_range_cm) / 100.0F;
  return static_cast<float>(value) / 100.0F;
}

Distances reported_readings(const SimRobot& robot, const Pose& pose, const Srf02ArrayConfig& sonars) {
  Distances d;
  for (int i = 0; i < kSensorCount; ++i) d(i) = reported_m(robot.true_range_at(pose, i), sonars);
  return d;
}

OracleEngine::OracleEngine(const SimRobot& robot, const Srf02ArrayConfig& sonars, const SabertoothConfig& tracks,
                           std::int64_t period_ns, bool clamped)
    : robot_(robot), sonars_(sonars), tracks_(tracks), timing_(period_ns, sonars), clamped_(clamped) {}

OracleEngine::Context OracleEngine::context(const History& history, const State& state) const {
  return {state, history.last.distances_m};
}

OracleEngine::Context OracleEngine::context(const Shared&, const Frame& last, const State& state) const {
  return {state, last.distances_m};
}

Motion OracleEngine::drive(Motion m, double want_forward, double want_turn, std::int64_t span_ns, bool collide) const {
  // The virtual clock's own ticks (SimClock::sleep_until_ns), so the pose
  // comes out bit for bit as the simulator's will.
  const auto tick_ns = static_cast<std::int64_t>(SimulatedCorvid::kTick_s * 1e9);
  for (std::int64_t t = 0; t < span_ns;) {
    const std::int64_t dt = std::min(tick_ns, span_ns - t);
    m = robot_.kinematics(m, want_forward, want_turn, static_cast<double>(dt) * 1e-9, collide);
    t += dt;
  }
  return m;
}

Distances OracleEngine::readings_while(const Motion& now, double want_forward, double want_turn, Motion& end,
                                       bool collide, bool* clear) const {
  // A sonar in no group is never read: it keeps the maximum here.
  Distances d = Distances::Constant(static_cast<float>(sonars_.maximum_range_cm) / 100.0F);
  Motion m = now;
  std::int64_t t = 0;
  auto touches = [&](const Motion& at) { return clear != nullptr && !robot_.footprint_free(at.pose); };
  for (int g = 0; g < timing_.groups; ++g) {
    const std::int64_t fires = timing_.command_to_group_ns(g);
    m = drive(m, want_forward, want_turn, fires - t, collide);
    t = fires;
    if (touches(m)) {
      *clear = false;
      return d;
    }
    for (int sensor : sonars_.groups[static_cast<std::size_t>(g)]) {
      d(sensor) = reported_m(robot_.true_range_at(m.pose, sensor), sonars_);
    }
  }
  end = drive(m, want_forward, want_turn, timing_.period_ns - t, collide);
  if (touches(end)) *clear = false;
  return d;
}

Distances OracleEngine::next_readings(const Motion& now, MotorState candidate, Motion& at_next_command) const {
  // What the Sabertooth outputs for the command, undone into the thesis's
  // forward and turn as the simulated robot undoes it.
  const TrackPower power = track_power(candidate);
  const double left = static_cast<double>(sent_power(power.left, tracks_));
  const double right = static_cast<double>(sent_power(power.right, tracks_));
  const double want_forward = (left + right) / 2.0, want_turn = (left - right) / 2.0;
  // The footprint at all 30 ticks of each of the 30 candidates would cost
  // milliseconds a step: it is checked where the groups fire and at the
  // end, and only a candidate that touches something there is driven
  // again tick by tick, as the simulator drives it (stalling at the first
  // contact). A thin leg crossing a body edge between two checks is missed.
  bool clear = true;
  const Distances free_run = readings_while(now, want_forward, want_turn, at_next_command, false, &clear);
  if (clear) return free_run;
  return readings_while(now, want_forward, want_turn, at_next_command, true, nullptr);
}

ModelOutput OracleEngine::outcome(const Context& context, MotorState candidate, State& next) const {
  const Distances reading = next_readings(context.motion, candidate, next);
  if (clamped_) return encode_target(context.last_m, reading);
  // Unclamped, in the model's units: the planner's decoding adds it back.
  return (reading - context.last_m) / kOutputChangeScale_m;
}

Plan OraclePlanSource::plan(const Planner& planner, const History& history, const Clearance& room, Goal goal,
                            float epsilon, Rng& rng) const {
  if (held_steps_ > 0) return planner.plan_held(engine_, history, room, goal, held_steps_, epsilon, rng);
  return planner.plan_engine(engine_, history, room, goal, epsilon, rng);
}

}  // namespace corvid::sim
