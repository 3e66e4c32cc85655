// Where a simulated room, its chips and its tracks part from the thesis's
// model (issue 36). One table of these settings drives the world file's
// [sonar] and [tracks] tables, corvid-sim's flags, the protocol's keys in
// results.json and the envelope's record in seed.json.
#pragma once

#include "corvid/result.hpp"
#include "corvid/sim/robot.hpp"

#include <array>
#include <string>

namespace corvid::sim {

enum class SettingGroup { sonar, tracks };

// When the protocol names a setting. Each was added to the protocol after
// runs already existed: those runs' protocols must read as they did, so a
// setting is written only where it parts from what they had.
enum class ProtocolRecord {
  always,
  when_nonzero,
  when_not_nominal,
};

struct SimSetting {
  SettingGroup group;
  const char* key;           // the world file's key in its group's table, seed.json's envelope record
  const char* protocol_key;  // in results.json's protocol
  ProtocolRecord record;
  double low, high;        // the values accepted
  bool zero_allowed;       // 0 (off) accepted besides low..high
  bool in_first_envelope;  // seed.json files from before the later settings have it
  const char* help;
  double SonarParams::*sonar;  // the member it sets, in its group's struct
  double RobotParams::*tracks;
};

inline constexpr std::size_t kSimSettingCount = 12;
const std::array<SimSetting, kSimSettingCount>& sim_settings();

const char* group_name(SettingGroup group);
double& value_in(SimConfig& config, const SimSetting& s);
double value_in(const SimConfig& config, const SimSetting& s);
// The setting's flag on the command line: its key, dashed.
std::string flag_name(const SimSetting& s);
// Why `value` is refused ("not in range [a, b]"), empty when accepted.
std::string refusal(const SimSetting& s, double value);
const SimSetting* find_setting(SettingGroup group, const std::string& key);
// The world file's own settings (World::settings) over `config`.
void apply_world_settings(const World& world, SimConfig& config);
// What parts from the nominal model in `config`, "sonar.beam_deg 50, ...",
// empty at the nominal model: for a log line.
std::string describe_settings(const SimConfig& config);

}  // namespace corvid::sim
