// Helpers shared by the test files.
#pragma once

#include "corvid/dataset.hpp"
#include "corvid/experience_log.hpp"

#include <cstdlib>
#include <filesystem>
#include <string>

namespace corvid::test {

// A fresh, empty directory under the build tree for one test.
inline std::filesystem::path scratch_dir(const std::string& name) {
  const char* base = std::getenv("CORVID_TEST_TMP");
  const std::filesystem::path dir = std::filesystem::path(base != nullptr ? base : "/tmp/corvid-test") / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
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
