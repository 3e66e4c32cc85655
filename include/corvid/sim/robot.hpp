// The simulated Corvid: tracked kinematics with the real robot's limits,
// a square footprint that collides with walls, and SRF02 sonar physics
// (the whole cone's geometry, specular reflection off flat surfaces, range
// limits, thin objects heard less far, noise and dropouts). Its devices are the register-level fakes, so the
// real drivers run against it unchanged.
#pragma once

#include "corvid/actions.hpp"
#include "corvid/body.hpp"
#include "corvid/clock.hpp"
#include "corvid/drivers/srf02.hpp"
#include "corvid/rng.hpp"
#include "corvid/sim/fake_srf02_bus.hpp"
#include "corvid/sim/sim_sabertooth.hpp"
#include "corvid/sim/world.hpp"
#include "corvid/types.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

namespace corvid::sim {

struct RobotParams {
  double length_m = kBodyLength_m;
  double width_m = kBodyWidth_m;
  double max_speed_mps = static_cast<double>(kFullForwardSpeed_mps);  // full forward speed (original implementation)
  double max_turn_rps = static_cast<double>(kFullTurnSpeed_rps);      // full turn speed
  // Acceleration limits, fractions of full speed per second.
  double forward_acceleration = 1.0;
  double turn_acceleration = 2.0;
  // Where the real tracks part from their commands (issue 36's envelope,
  // worlds/README.md). The nominal model (these defaults) is the thesis's:
  // the tracks do what they are told. The dead reckoning the governor
  // relies on moves its remembered points by the command, not by these.
  double turn_rate_scale = 1.0;  // the turn a command gives, against nominal (ground, battery, slip)
  double dead_zone = 0.0;        // a track given less power than this does not move (motor friction)
  double left_track_gain = 1.0;  // each track's speed at a given power: one weaker than the other
  double right_track_gain = 1.0;
};

// What a track does with `power` (-1..1): nothing inside the dead zone,
// else the power scaled by the track's gain.
inline double track_speed(double power, double dead_zone, double gain) {
  return std::fabs(power) < dead_zone ? 0.0 : power * gain;
}

struct SonarParams {
  double cone_deg = kSonarCone_deg;
  // A flat surface whose normal is more than this from the sonar's axis
  // reflects the sound away: no echo from it, wherever in the cone it lies
  // (thesis 6.2, Figure 11: "a surface with about 45 degrees angle reflects
  // the sound away"). Round objects echo from any angle.
  double specular_deg = 45.0;
  double max_range_m = srf02::kMaximumRangeCm / 100.0;
  // A thin round object is heard less far than a wall: its echo falls as
  // radius / range^3 (sonar_cone.hpp). The measured anchor: a 1 inch
  // (25.4 mm) dowel is detected out to about 10 feet by a 42 kHz ranger
  // (MaxBotix LV-MaxSonar-EZ1 data sheet; Devantech publishes no thin-target
  // figure for the SRF02, see worlds/README.md). A 3 cm chair leg: 3.2 m.
  double thin_reference_radius_m = 0.0127;
  double thin_reference_range_m = 3.05;
  // Where two faces meet, the corner diffracts a weak echo back from any
  // angle (edges are the weakest of the targets sonar sees, heard only
  // near: worlds/README.md); 0, the thesis's model, hears corners only
  // through their faces. No measurement gives an SRF02's range for one:
  // 0.5 m is an assumption, the shortest of those tried that left no box
  // corner unheard in 10 seeds of cluttered (0.3 m left 5 collisions;
  // bench/README.md, "Corners that echo"; worlds/README.md).
  double edge_range_m = 0.5;
  double noise_sd_m = 0.01;
  double dropout_probability = 0.005;
  // Where a real room and a real chip part from the thesis's sonar (issue
  // 36's envelope, worlds/README.md); the defaults are the nominal model,
  // the one the governor shares, so earlier figures keep their meaning.
  // The beam's fall-off: a target at the cone's edge is heard out to this
  // share of the range it is heard from on the axis (1: a flat cone).
  double edge_sensitivity = 1.0;
  // Thin round targets heard this share as far as the reference says.
  double thin_range_scale = 1.0;
  // What the chip answers for an echo inside its minimum range: 0, its
  // below-minimum report (15 cm); else this many cm, which the driver
  // takes for a valid reading (some units answer 17-18 cm).
  double inside_minimum_cm = 0.0;
  // The share of rangings in which a flat face that sends the burst away
  // (specular_deg) brings it back by another face: a long reading with
  // status ok, at kMultipathStretch times the face's distance.
  double multipath_probability = 0.0;
  // Dropouts come in runs of this many rangings on average (1: each one
  // on its own), the share of dropped rangings kept at dropout_probability.
  double dropout_burst = 1.0;
};

// A multipath reading's length against the silent face's distance: the
// burst goes on to a second face about as far and comes back the same way.
inline constexpr double kMultipathStretch = 2.0;

struct SonarMount {
  Vec2 offset;   // in the robot frame: x forward, y left (metres)
  double angle;  // radians from the forward axis, counter-clockwise
};

// Eight sonars at the body edge (body.hpp's placements), scaled to `robot`.
std::array<SonarMount, kSensorCount> default_mounts(const RobotParams& robot);

// The tracks' state: where the robot is and how fast it actually moves.
struct Motion {
  Pose pose;
  double forward = 0.0;  // fractions of full speed, after acceleration limits
  double turn = 0.0;
  bool blocked = false;  // the last tick ran into something and stalled
};

// The tick that started a collision: the motion it started from and the
// speeds the tracks were driven at, for a diagnosis to replay
// (collision_probe.hpp). `time_s` is the simulated time at its start.
struct CollisionTick {
  Motion from;
  double want_forward = 0.0;
  double want_turn = 0.0;
  double dt_s = 0.0;
  double time_s = 0.0;
};

class SimRobot {
 public:
  SimRobot(const World& world, const RobotParams& robot, const SonarParams& sonar, std::uint64_t seed);

  const Pose& pose() const { return pose_; }
  // False (and nothing changes) if the footprint would not be free there.
  bool set_pose(const Pose& pose);
  Pose random_free_pose(Rng& rng) const;

  // Commanded track powers in [-1, 1] (what the motor driver outputs).
  void set_track_power(double left, double right);
  void advance(double dt_s);

  // Actual speeds as fractions of full speed (after acceleration limits).
  double forward() const { return forward_; }
  double turn() const { return turn_; }
  std::uint64_t collisions() const { return collisions_; }
  bool in_contact() const { return in_contact_; }
  // A stalled drive: the tracks take their power and ramp as ever, the
  // body does not move (a slipping gearbox, tracks off the ground, a load
  // too heavy to push). corvidd's motor-driver stall fault.
  void set_stalled(bool stalled) { stalled_ = stalled; }
  // The tick that started the latest collision.
  const CollisionTick& last_collision() const { return last_collision_; }

  // What sonar `sensor` hears now (noise and dropouts included), metres.
  std::optional<double> sonar_range_m(int sensor);
  // The noise-free range behind the last sonar_range_m() of `sensor`: what
  // a perfect sensor would have reported at that moment.
  std::optional<double> last_true_range_m(int sensor) const { return last_true_m_[static_cast<std::size_t>(sensor)]; }
  // The same without noise or dropouts.
  std::optional<double> true_range_m(int sensor) const;
  // What sonar `sensor` would hear, without noise, from `pose`; with
  // `silent_m`, also the nearest flat face in its cone that sends the
  // burst away (infinity if none), where multipath starts.
  std::optional<double> true_range_at(const Pose& pose, int sensor, double* silent_m = nullptr) const;

  Motion motion() const { return {pose_, forward_, turn_, in_contact_}; }
  // One tick of the kinematics from `from` towards the wanted speeds
  // (fractions of full speed; positive turn = right): the acceleration
  // limits, then the move unless the footprint would hit something, in
  // which case the pose stays and the tracks stall. Changes nothing here.
  // `collide` false skips the footprint check (the caller checks once at
  // the end of several ticks).
  Motion kinematics(const Motion& from, double want_forward, double want_turn, double dt_s, bool collide = true) const;
  bool footprint_free(const Pose& pose, double margin_m = 0.0) const;
  const RobotParams& params() const { return robot_; }

  // The room as this robot's simulation has it now, its movers walked.
  const World& world() const { return world_; }

 private:
  // Each mover one tick along its path, unless that would bring it within
  // kMoverWait_m of the body: then it waits.
  void walk_movers(double dt_s);
  // Whether this ranging of `sensor` is lost (dropout_probability, in
  // runs of dropout_burst).
  bool drops(int sensor);

  World world_;  // a copy: its movers walk with this robot's clock
  RobotParams robot_;
  SonarParams sonar_;
  std::array<SonarMount, kSensorCount> mounts_;
  std::vector<double> circle_range_m_;  // how far each of the world's circles is heard
  Rng rng_;
  double half_cone_rad_ = 0.0, tan_half_cone_ = 0.0, cos_specular_ = 0.0;
  Pose pose_;
  double left_ = 0.0, right_ = 0.0;
  double forward_ = 0.0, turn_ = 0.0;
  std::uint64_t collisions_ = 0;
  bool in_contact_ = false;
  bool stalled_ = false;
  double elapsed_s_ = 0.0;  // simulated time advanced
  CollisionTick last_collision_;
  std::array<std::optional<double>, kSensorCount> last_true_m_{};
  std::array<bool, kSensorCount> in_dropout_{};  // inside a run of dropouts (dropout_burst)
};

// The virtual clock of a simulation: sleeping advances the world.
class SimClock final : public Clock {
 public:
  using Advance = std::function<void(double dt_s)>;
  explicit SimClock(Advance advance, std::int64_t step_ns = 10'000'000)
      : advance_(std::move(advance)), step_ns_(step_ns) {}
  std::int64_t now_ns() const override { return now_; }
  void sleep_until_ns(std::int64_t deadline_ns) override;

 private:
  Advance advance_;
  std::int64_t step_ns_;
  std::int64_t now_ = 0;
};

struct SimConfig {
  RobotParams robot;
  SonarParams sonar;
  std::array<std::uint8_t, kSensorCount> addresses{0x70, 0x71, 0x72, 0x73, 0x74, 0x75, 0x76, 0x77};
  std::uint8_t sabertooth_address = 128;
  int left_motor = 1;
};

// The whole simulated robot with its devices on their buses.
class SimulatedCorvid {
 public:
  SimulatedCorvid(const World& world, const SimConfig& config, std::uint64_t seed);
  SimulatedCorvid(const SimulatedCorvid&) = delete;
  SimulatedCorvid& operator=(const SimulatedCorvid&) = delete;

  Clock& clock() { return clock_; }
  // The virtual clock's tick: the kinematics are integrated in these steps.
  static constexpr double kTick_s = 0.01;
  FakeSrf02Bus& i2c() { return bus_; }
  SimSabertooth& serial() { return sabertooth_; }
  SimRobot& robot() { return robot_; }
  // Which mounted sonar each address slot's chip hears: identity, unless
  // wires were swapped (a fault to detect) or the wiring permuted.
  void set_wiring(const std::array<int, kSensorCount>& mount_of_slot) { wiring_ = mount_of_slot; }
  const std::array<int, kSensorCount>& wiring() const { return wiring_; }
  void swap_wires(int a, int b) {
    std::swap(wiring_[static_cast<std::size_t>(a)], wiring_[static_cast<std::size_t>(b)]);
  }

 private:
  void advance(double dt_s);

  SimConfig config_;
  std::array<int, kSensorCount> wiring_{0, 1, 2, 3, 4, 5, 6, 7};
  SimRobot robot_;
  SimClock clock_;
  FakeSrf02Bus bus_;
  SimSabertooth sabertooth_;
};

}  // namespace corvid::sim
