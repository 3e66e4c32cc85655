#include "corvid/sim/sim_settings.hpp"

#include <algorithm>
#include <sstream>

namespace corvid::sim {

namespace {

using R = ProtocolRecord;
using G = SettingGroup;

// The accepted values are what a room or a chip could plausibly do and what
// the simulator models soundly, wider than the envelope's draws
// (envelope.hpp), which are what the literature supports (worlds/README.md).
const std::array<SimSetting, kSimSettingCount> kSettings{{
    {G::sonar, "specular_deg", "sonar_specular_deg", R::always, 0.0, 90.0, false, true,
     "a flat surface further than this from a sonar's axis gives no echo", &SonarParams::specular_deg, nullptr},
    {G::sonar, "edge_range_m", "sonar_edge_range_m", R::when_nonzero, 0.0, 6.0, false, true,
     "polygon corners echo out to this, 0 = only through their faces", &SonarParams::edge_range_m, nullptr},
    {G::sonar, "beam_deg", "sonar_beam_deg", R::when_not_nominal, 10.0, 90.0, false, false,
     "the sonar's beam, its whole opening angle (the governor assumes 40)", &SonarParams::cone_deg, nullptr},
    {G::sonar, "edge_sensitivity", "sonar_edge_sensitivity", R::when_not_nominal, 0.05, 1.0, false, false,
     "a target at the beam's edge is heard out to this share of its range on the axis, 1 = no fall-off",
     &SonarParams::edge_sensitivity, nullptr},
    {G::sonar, "thin_range_scale", "sonar_thin_range_scale", R::when_not_nominal, 0.1, 2.0, false, false,
     "thin round targets heard this share as far as the reference pole says", &SonarParams::thin_range_scale, nullptr},
    {G::sonar, "inside_minimum_cm", "sonar_inside_minimum_cm", R::when_not_nominal, 16.0, 30.0, true, false,
     "an echo inside the minimum range answered as this many cm with status ok, 0 = below minimum",
     &SonarParams::inside_minimum_cm, nullptr},
    {G::sonar, "multipath", "sonar_multipath", R::when_not_nominal, 0.0, 1.0, false, false,
     "the share of rangings in which a face that sends the burst away brings it back long, status ok",
     &SonarParams::multipath_probability, nullptr},
    {G::sonar, "dropout_burst", "sonar_dropout_burst", R::when_not_nominal, 1.0, 1000.0, false, false,
     "dropouts come in runs of this many rangings on average, their share unchanged", &SonarParams::dropout_burst,
     nullptr},
    {G::tracks, "turn_rate_scale", "turn_rate_scale", R::when_not_nominal, 0.3, 2.0, false, true,
     "the turn a command gives, against the nominal turn", nullptr, &RobotParams::turn_rate_scale},
    {G::tracks, "dead_zone", "track_dead_zone", R::when_not_nominal, 0.0, 0.5, false, true,
     "a track given less power than this (0..1) does not move", nullptr, &RobotParams::dead_zone},
    // 0: a track that does not turn at all (a thrown track, a dead motor).
    {G::tracks, "left_track_gain", "left_track_gain", R::when_not_nominal, 0.3, 1.5, true, true,
     "the left track's speed at a power, against nominal, 0 = it does not move", nullptr,
     &RobotParams::left_track_gain},
    {G::tracks, "right_track_gain", "right_track_gain", R::when_not_nominal, 0.3, 1.5, true, true,
     "the right track's speed at a power, against nominal, 0 = it does not move", nullptr,
     &RobotParams::right_track_gain},
}};

}  // namespace

const std::array<SimSetting, kSimSettingCount>& sim_settings() {
  return kSettings;
}

const char* group_name(SettingGroup group) {
  return group == SettingGroup::sonar ? "sonar" : "tracks";
}

double& value_in(SimConfig& config, const SimSetting& s) {
  return s.group == SettingGroup::sonar ? config.sonar.*s.sonar : config.robot.*s.tracks;
}

double value_in(const SimConfig& config, const SimSetting& s) {
  return s.group == SettingGroup::sonar ? config.sonar.*s.sonar : config.robot.*s.tracks;
}

std::string flag_name(const SimSetting& s) {
  std::string flag = std::string("--") + s.key;
  std::replace(flag.begin(), flag.end(), '_', '-');
  return flag;
}

std::string refusal(const SimSetting& s, double value) {
  if ((value >= s.low && value <= s.high) || (s.zero_allowed && value == 0.0)) return {};
  std::ostringstream why;
  why << value << " not in range [" << s.low << ", " << s.high << "]" << (s.zero_allowed ? " or 0" : "");
  return why.str();
}

const SimSetting* find_setting(SettingGroup group, const std::string& key) {
  for (const SimSetting& s : kSettings) {
    if (s.group == group && key == s.key) return &s;
  }
  return nullptr;
}

void apply_world_settings(const World& world, SimConfig& config) {
  for (const SimSetting& s : kSettings) {
    const auto it = world.settings.find(std::string(group_name(s.group)) + "." + s.key);
    if (it != world.settings.end()) value_in(config, s) = it->second;
  }
}

std::string describe_settings(const SimConfig& config) {
  const SimConfig nominal;
  std::ostringstream out;
  for (const SimSetting& s : kSettings) {
    if (value_in(config, s) == value_in(nominal, s)) continue;
    out << (out.tellp() > 0 ? ", " : "") << group_name(s.group) << "." << s.key << " " << value_in(config, s);
  }
  return out.str();
}

}  // namespace corvid::sim
