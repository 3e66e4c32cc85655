// Helpers of the fault tests (test_faults_*.cpp): the simulated daemon in
// exploration, per-step status checks, raw file bytes, the kept period.
#pragma once

#include "daemon_harness.hpp"
#include "real_time_bounds.hpp"
#include "test_support.hpp"

#include "corvid/model_file.hpp"
#include "corvid/rng.hpp"

#include <cstdint>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace corvid::test {

// The shipped configuration, exploring from the first step.
inline std::string explore_config() {
  return replace(shipped_config(), "mode = \"curriculum\"", "mode = \"explore\"");
}

// A scratch directory whose state holds a random model in use (8 hidden
// units) and a previous one (6) to roll back to.
inline fs::path with_two_models(const std::string& name, std::uint64_t seed) {
  const auto dir = scratch_dir(name);
  fs::create_directories(dir / "state");
  Rng rng(seed);
  REQUIRE(save_model((dir / "state" / "model.bin").string(), ForwardModel::random(8, rng), {}));
  REQUIRE(save_model((dir / "state" / "model.prev.bin").string(), ForwardModel::random(6, rng), {}));
  return dir;
}

// A model that predicts every distance grows with the forward speed asked
// for, and a little with a right turn: under maximize_distances the robot
// drives straight on whenever the governor lets it, and turns on the spot
// (right) only when it may not advance.
inline ForwardModel drives_straight_on() {
  ForwardModel m(2);
  m.input_weights()(0, kInputSize - 2) = 2.0F;  // the candidate's forward
  m.input_weights()(1, kInputSize - 1) = 1.0F;  // the candidate's turn
  for (int i = 0; i < kSensorCount; ++i) {
    m.output_weights()(i, 0) = 0.05F;
    m.output_weights()(i, 1) = 0.01F;
  }
  return m;
}

// The shipped configuration held on maximize_distances: with
// drives_straight_on, a robot driven straight at whatever is ahead.
inline std::string drive_straight_config() {
  std::string config = replace(shipped_config(), "mode = \"curriculum\"", "mode = \"goal\"");
  return replace(config, "goal = \"hold_distance\"", "goal = \"maximize_distances\"");
}

inline std::int64_t steps_of(const json& status) {
  return status.value("steps", std::int64_t{0});
}

// The next `count` statuses, each from a later step than the one before
// (the loop must go on stepping: REQUIREd), each checked by `check`.
// Statuses are polled, so these sample the steps rather than see each one.
template <typename Check>
void on_new_statuses(SimDaemon& d, int count, Check check) {
  std::int64_t seen = steps_of(d.status());
  for (int i = 0; i < count; ++i) {
    const json s = d.status_when([&](const json& j) { return steps_of(j) > seen; });
    REQUIRE(steps_of(s) > seen);
    seen = steps_of(s);
    check(s);
  }
}

inline void write_bytes(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace corvid::test
