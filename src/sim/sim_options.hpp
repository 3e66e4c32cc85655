// corvid-sim's experiment and survey subcommands: their options, and the
// simulated robot's settings (sim_settings.hpp) as flags over a world file's.
#pragma once

#include "corvid/safety.hpp"
#include "corvid/sim/sim_settings.hpp"
#include "corvid/sim/survey.hpp"

#include <algorithm>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace corvid::sim {

// The sonar's and the tracks' flags: a flag given overrides the world
// file's [sonar] and [tracks], which override the nominal model.
struct SettingFlags {
  SimConfig given;
  std::vector<std::pair<const SimSetting*, CLI::Option*>> flags;
  // `config` with the world's settings and then the flags given over it.
  void apply(const World& world, SimConfig& config) const;
};

// The sonar's settings on `app`, and the tracks' too when `with_tracks`
// (a survey stands still).
void add_setting_options(CLI::App* app, SettingFlags& flags, bool with_tracks);

struct Options {
  std::string world = "worlds/thesis-arena.toml";
  std::string out = "results";
  int seeds = 3, first_seed = 1, restarts = 0, max_iterations = 0;
  int jobs = static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  bool quick = false, no_oracle = false, no_generalization = false, lifetime = false;
  int homing = 0, homing_steps = 1000;
  int teach_programmed = 0;
  SettingFlags settings;  // how the room, the chips and the tracks part from the thesis's model
  bool envelope = false;
  bool no_stall_detection = false;
  // The governor's obstacle memory (corvid.toml's safety.memory_* keys).
  SafetyParams safety;
  // The named default, not SurveyConfig{}.poses: that temporary holds a
  // whole ExperimentConfig, and at -O3 GCC 12 takes its strings for
  // possibly uninitialised (-Wmaybe-uninitialized) where it is destroyed.
  int poses = kSurveyPoses;
  std::uint64_t survey_seed = 1;
  std::vector<int> oracle_depths, oracle_held;
  std::string learner = "thesis";
  std::vector<std::string> compare;
  std::string collision_log;
};

CLI::App* add_experiment_subcommand(CLI::App& app, Options& o);
CLI::App* add_survey_subcommand(CLI::App& app, Options& o);

}  // namespace corvid::sim
