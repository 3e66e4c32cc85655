// corvidd's configuration: TOML (toml++), every key required and checked,
// errors naming file, line, key and what was expected.
#pragma once

#include "corvid/dataset.hpp"
#include "corvid/drivers/sabertooth.hpp"
#include "corvid/drivers/srf02.hpp"
#include "corvid/experience_log.hpp"
#include "corvid/planner.hpp"
#include "corvid/result.hpp"

#include <string>
#include <vector>

namespace corvid {

struct CurriculumConfig {
  int explore_steps = 100;
  float epsilon = 0.5F;
  int goal_every_steps = 100;
};

struct LearningConfig {
  std::vector<int> hidden_sizes;
  int restarts = 3;
  int max_iterations = 2000;
  int train_every_frames = 1000;
  int verify_pairs = 300;
  int min_pairs = 100;
  int max_frames = 20000;
};

struct DaemonConfig {
  std::string source;  // the file it was read from
  std::string i2c_bus;
  int i2c_timeout_ms = LinuxI2cBus::kDefaultTimeoutMs;  // the adapter's, per transfer
  Srf02ArrayConfig sonars;
  SerialConfig serial;
  SabertoothConfig sabertooth;
  ControlMode mode = ControlMode::curriculum;
  Goal goal = Goal::hold_distance;
  float epsilon = 0.0F;
  int period_ms = 300;
  PlannerParams planner;
  CurriculumConfig curriculum;
  LearningConfig learning;
  std::string log_level;
  std::string state_directory;
  int log_cap_mib = 64;
  std::string socket;
  std::string socket_group;
  int priority = 20;
  bool lock_memory = true;
};

Result<DaemonConfig> parse_config(const std::string& text, const std::string& source);
Result<DaemonConfig> load_config(const std::string& path);
// Which gaps between frames make training pairs: around the period.
FilterParams training_filter(const DaemonConfig& config);

// The effective configuration as TOML (what --check-config prints).
std::string describe(const DaemonConfig& config);

// Keys that differ between two configurations and cannot change while the
// daemon runs (empty: the new one may be applied at the next step).
std::vector<std::string> restart_required(const DaemonConfig& running, const DaemonConfig& next);

std::optional<ControlMode> mode_from_string(const std::string& name);

}  // namespace corvid
