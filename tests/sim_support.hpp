// Helpers of the simulator's tests (test_world, test_oracle, test_experiment).
#pragma once

#include "corvid/sim/experiment.hpp"
#include "corvid/sim/robot.hpp"
#include "corvid/sim/world.hpp"

#include <catch2/catch.hpp>

#include <string>

namespace corvid::test {

constexpr double kPi = 3.14159265358979323846;

// A square room of `size` metres with its corner at the origin.
inline sim::World room(double size) {
  auto w =
      sim::parse_world("name = \"room\"\n[[walls]]\npoints = [[0,0],[" + std::to_string(size) + ",0],[" +
                           std::to_string(size) + "," + std::to_string(size) + "],[0," + std::to_string(size) + "]]\n",
                       "room.toml");
  REQUIRE(w.ok());
  return *w;
}

// An empty 20 m room (its walls beyond the sonar's 6 m) with one chair leg.
inline sim::World room_with_leg(const sim::Vec2& centre, double radius) {
  auto w = sim::parse_world(
      "name = \"leg\"\n[[walls]]\npoints = [[0,0],[20,0],[20,20],[0,20]]\n[[obstacles]]\ncentre = [" +
          std::to_string(centre.x) + ", " + std::to_string(centre.y) + "]\nradius = " + std::to_string(radius) + "\n",
      "leg.toml");
  REQUIRE(w.ok());
  return *w;
}

// Sonars without noise or dropouts: geometry alone.
inline sim::SonarParams clean() {
  sim::SonarParams s;
  s.noise_sd_m = 0.0;
  s.dropout_probability = 0.0;
  return s;
}

// The error a malformed world file is refused with.
inline std::string error_of(const std::string& text) {
  auto w = sim::parse_world(text, "bad.toml");
  REQUIRE_FALSE(w.ok());
  return w.error();
}

// Two phases of the quick protocol, 30-step evaluations, no generalisation
// or held-action oracle: a seed in about a second, for the trials that
// ride along the protocol (homing, teaching).
inline sim::ExperimentConfig two_phase_protocol(int test_log_pairs) {
  sim::ExperimentConfig c = sim::quick_experiment();
  c.phase_steps = {0, 300};
  c.evaluation_steps = 30;
  c.test_log_pairs = test_log_pairs;
  c.generalization_pairs = {};
  c.oracle_held_steps = {};
  return c;
}

}  // namespace corvid::test
