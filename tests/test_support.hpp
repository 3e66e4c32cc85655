// Helpers shared by the test files.
#pragma once

#include "corvid/dataset.hpp"
#include "corvid/experience_log.hpp"
#include "corvid/forward_model.hpp"
#include "corvid/rng.hpp"

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

namespace corvid::test {

// A fresh, empty directory under the build tree for one test.
inline std::filesystem::path scratch_dir(const std::string& name) {
  const char* base = std::getenv("CORVID_TEST_TMP");
  const std::filesystem::path dir = std::filesystem::path(base != nullptr ? base : "/tmp/corvid-test") / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// A matrix uniform in [-1, 1) from a seeded generator: Eigen's Random()
// draws from the unseeded global rand(), which other code may have moved.
inline Eigen::MatrixXf random_matrix(Eigen::Index rows, Eigen::Index cols, Rng& rng) {
  Eigen::MatrixXf m(rows, cols);
  for (Eigen::Index c = 0; c < cols; ++c)
    for (Eigen::Index r = 0; r < rows; ++r) m(r, c) = rng.uniform(-1.0F, 1.0F);
  return m;
}

// A 4-unit model whose every weight and bias is `value`: models that tell
// apart at a glance which one a store holds.
inline ForwardModel filled(float value) {
  ForwardModel m(4);
  m.input_weights().setConstant(value);
  m.hidden_bias().setConstant(value);
  m.output_weights().setConstant(value);
  m.output_bias().setConstant(value);
  m.zero_unused();
  return m;
}

// A robot standing still with every sonar at the same distance.
inline Frame frame_at_rest(float distance_m) {
  Frame f;
  f.distances_m = Distances::Constant(distance_m);
  return f;
}

// A file's contents, empty when it cannot be read.
inline std::vector<std::uint8_t> file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}
inline std::string file_text(const std::filesystem::path& path) {
  const auto bytes = file_bytes(path);
  return {bytes.begin(), bytes.end()};
}

// How many times `what` occurs in `text` (a log line told once, or more).
inline std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// A record with distances that differ from step to step.
inline ExperienceRecord record_at(std::int64_t timestamp_ms, int index) {
  ExperienceRecord r;
  r.frame.timestamp_ms = timestamp_ms;
  r.frame.motors = {0.3F, 0.0F};
  for (int i = 0; i < kSensorCount; ++i) {
    r.frame.distances_m(i) = 1.0F + 0.01F * static_cast<float>(index) + 0.1F * static_cast<float>(i);
  }
  r.goal = Goal::maximize_distances;
  r.action = Action::accelerate;
  r.explored = index % 2 == 0;
  r.mode = ControlMode::curriculum;
  return r;
}

}  // namespace corvid::test

#include "corvid/actions.hpp"
#include "corvid/rng.hpp"

namespace corvid::test {

// A robot in a 1-D corridor driving back and forth with random actions:
// front distances shrink and back distances grow as it drives forward. A
// learnable log for the training tools, written as the daemon would.
inline void write_corridor_log(const std::filesystem::path& dir, int frames, std::uint64_t seed) {
  auto writer = ExperienceLogWriter::open(dir.string(), {});
  if (!writer) throw std::runtime_error(writer.error());
  Rng rng(seed);
  float position = 1.0F;
  MotorState motors;
  for (int i = 0; i < frames; ++i) {
    ExperienceRecord r;
    r.frame.timestamp_ms = 1000000 + 300LL * i;
    r.frame.motors = motors;
    position += 0.12F * motors.forward;
    for (int s : {0, 7}) r.frame.distances_m(s) = 3.0F - position + 0.005F * rng.normal();
    for (int s : {3, 4}) r.frame.distances_m(s) = 0.5F + position + 0.005F * rng.normal();
    for (int s : {1, 2, 5, 6}) r.frame.distances_m(s) = 0.8F + 0.005F * rng.normal();
    Action a = kAllActions[rng.below(kActionCount)];
    // Stay inside the corridor so the mapping stays the same.
    if (position > 2.2F) a = Action::decelerate;
    if (position < 0.3F) a = Action::accelerate;
    r.action = a;
    r.explored = true;
    r.mode = ControlMode::explore;
    if (!(*writer)->append(r)) throw std::runtime_error("append failed");
    motors = apply_action(motors, a, ActionParams{});
  }
}

}  // namespace corvid::test

#include <ostream>
#include <sstream>
#include <vector>

namespace corvid::test {

// A command-line tool's main, run in-process with its output captured.
struct CliRun {
  int code;
  std::string out, err;
};
using CliMain = int (*)(int, const char* const*, std::ostream&, std::ostream&);
inline CliRun run_cli(CliMain main, const char* program, std::vector<std::string> args) {
  args.insert(args.begin(), program);
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  std::ostringstream out, err;
  const int code = main(static_cast<int>(argv.size()), argv.data(), out, err);
  return {code, out.str(), err.str()};
}

}  // namespace corvid::test
