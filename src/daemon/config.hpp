// corvidd's configuration: TOML (toml++), read through one table of keys
// (config_keys.cpp) that drives parsing, defaults, validation, printing, the
// reload classification and the corvid.toml(5) man page. A key absent from
// the file takes its default (the value of a default-constructed
// DaemonConfig, whose members mostly come from the core's own parameter
// structs); an unknown key is an error naming file, line and key.
#pragma once

#include "corvid/dataset.hpp"
#include "corvid/drivers/sabertooth.hpp"
#include "corvid/drivers/srf02.hpp"
#include "corvid/experience_log.hpp"
#include "corvid/exploration.hpp"
#include "corvid/fault_detection.hpp"
#include "corvid/planner.hpp"
#include "corvid/result.hpp"
#include "corvid/retrain_schedule.hpp"
#include "corvid/trainer.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace corvid {

struct CurriculumConfig {
  int explore_steps = 100;
  float epsilon = 0.5F;
  int goal_every_steps = 100;
};

struct LearningConfig {
  std::vector<int> hidden_sizes{2, 4, 6, 8, 10, 12, 14, 16};
  int restarts = 3;
  int max_iterations = 2000;
  int train_every_frames = 1000;
  int verify_pairs = 300;
  int min_pairs = 100;
  int max_frames = 20000;
  int ensemble_members = 1;                   // 1: the thesis's one model
  bool change_inputs = false;                 // the models read the change inputs too (issue 23)
  int history_frames = kThesisHistoryFrames;  // frames of history the models read: the thesis's 2, or 3 (issue 23)
  Loss loss;                                  // what the trainings minimise (issue 23): the thesis's squared error
  RetrainSchedule schedule;                   // warm start or full selection (issue 38)
  // Pairs a training needs: min_pairs + verify_pairs, each of which may be
  // up to INT_MAX, so their sum is taken in 64 bits.
  std::int64_t pairs_needed() const { return std::int64_t{min_pairs} + std::int64_t{verify_pairs}; }
};

// Where the value of a key came from.
enum class KeyOrigin : std::uint8_t { file, default_value, command_line };

struct DaemonConfig {
  std::string source;  // the file it was read from
  std::string i2c_bus = "/dev/i2c-3";
  int i2c_timeout_ms = LinuxI2cBus::kDefaultTimeoutMs;  // the adapter's, per transfer
  Srf02ArrayConfig sonars;
  SerialConfig serial;
  SabertoothConfig sabertooth;
  ControlMode mode = ControlMode::curriculum;
  // Off: every start is disarmed until an operator arms it (corvidctl arm).
  bool arm_at_boot = false;
  Goal goal = Goal::hold_distance;
  float epsilon = 0.0F;
  int period_ms = 300;
  PlannerParams planner;
  // How an exploring step picks its action, and whether the model's
  // residuals mark sonars suspect: the control step's options.
  ExplorationParams exploration;
  FaultDetectionParams fault_detection;
  CurriculumConfig curriculum;
  LearningConfig learning;
  std::string log_level = "info";
  std::string state_directory = "/var/lib/corvid";
  int log_cap_mib = 64;
  std::string socket = "/run/corvid/control.sock";
  std::string socket_group = "corvid";
  int idle_timeout_s = 10;
  int priority = 20;
  bool lock_memory = true;
  // One entry per key of the table, in its order; empty: all from a file.
  std::vector<KeyOrigin> origins;
};

// When a changed key takes effect on reload.
enum class Reload : std::uint8_t {
  next_step,      // the loop picks it up at its next step boundary
  next_training,  // the trainer reads it when the next training starts
  at_once,        // the socket thread applies it itself (the log level)
  restart,        // only `systemctl restart corvid` applies it
};
const char* to_string(Reload when);

// Command-line settings that replace keys of the file, at start and on
// every reload alike.
struct ConfigOverrides {
  std::string state_directory;  // --state-dir
  std::string socket;           // --socket
  bool arm_at_boot = false;     // --arm: controller.arm_at_boot for this run
};
void apply_overrides(DaemonConfig& config, const ConfigOverrides& overrides);

Result<DaemonConfig> parse_config(const std::string& text, const std::string& source);
// A file that cannot be read says why (errno's text).
Result<DaemonConfig> load_config(const std::string& path);
// Which gaps between frames make training pairs: around the period.
FilterParams training_filter(const DaemonConfig& config);

// The effective configuration as TOML (what --check-config prints), every
// key, those not set in the file marked `# default` (or `# command line`).
std::string describe(const DaemonConfig& config);
// Every key's value by dotted name, for the status reply.
nlohmann::json config_json(const DaemonConfig& config);
// corvid.toml(5) in scdoc's format, every key with its type, default, units
// and reload behaviour.
std::string config_reference();

struct KeyChange {
  std::string key;  // dotted name
  Reload when;
};
// Every key of the table, in its order, with when a reload applies it.
std::vector<KeyChange> config_keys();
// Every key whose value differs between two configurations.
std::vector<KeyChange> changed_keys(const DaemonConfig& running, const DaemonConfig& next);
// The changed keys that cannot change while the daemon runs (empty: the
// new one may be applied as it is).
std::vector<std::string> restart_required(const DaemonConfig& running, const DaemonConfig& next);
// `running` with every key that reload applies taken from `next`; the keys
// needing a restart keep their running values. Empty error: the mix is a
// valid configuration.
Result<DaemonConfig> merge_reloadable(const DaemonConfig& running, const DaemonConfig& next);

std::optional<ControlMode> mode_from_string(const std::string& name);

}  // namespace corvid
