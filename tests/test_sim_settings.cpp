// The simulated robot's settings (sim_settings.hpp): one table read from a
// world file's [sonar] and [tracks], written into the protocol and into the
// envelope's record in seed.json, each refused by name when out of range.
#include "corvid/sim/experiment.hpp"
#include "corvid/sim/results_json.hpp"
#include "corvid/sim/seed_json.hpp"
#include "corvid/sim/sim_settings.hpp"
#include "corvid/sim/world.hpp"
#include "sim_support.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <set>
#include <string>
#include <vector>

using namespace corvid::sim;
using corvid::test::error_of;
using nlohmann::json;

namespace {

const std::string kRoom = "name = \"glass\"\n[[walls]]\npoints = [[0,0],[4,0],[4,4],[0,4]]\n";

SimConfig applied(const std::string& text) {
  auto w = parse_world(text, "glass.toml");
  REQUIRE(w);
  SimConfig c;
  apply_world_settings(*w, c);
  return c;
}

}  // namespace

TEST_CASE("a world file gives its room its own sonar and tracks; what it leaves out stays nominal") {
  const SimConfig c = applied(kRoom +
                              "[sonar]\nspecular_deg = 25\nmultipath = 0.5\ninside_minimum_cm = 17.5\n"
                              "[tracks]\nleft_track_gain = 0\ndead_zone = 0.15\n");
  const SimConfig nominal;
  CHECK(c.sonar.specular_deg == 25.0);
  CHECK(c.sonar.multipath_probability == 0.5);
  CHECK(c.sonar.inside_minimum_cm == 17.5);
  CHECK(c.robot.left_track_gain == 0.0);
  CHECK(c.robot.dead_zone == 0.15);
  CHECK(c.sonar.cone_deg == nominal.sonar.cone_deg);
  CHECK(c.sonar.edge_range_m == nominal.sonar.edge_range_m);
  CHECK(c.robot.right_track_gain == nominal.robot.right_track_gain);
  CHECK(describe_settings(c) ==
        "sonar.specular_deg 25, sonar.inside_minimum_cm 17.5, sonar.multipath 0.5, tracks.dead_zone 0.15, "
        "tracks.left_track_gain 0");
  CHECK(describe_settings(nominal).empty());
  CHECK(describe_settings(applied(kRoom)).empty());
}

TEST_CASE("a room's settings out of range, unknown or not numbers are refused with file, line and key") {
  CHECK_THAT(error_of(kRoom + "[sonar]\nbeam_deg = 120\n"),
             Catch::Contains("bad.toml:5: [sonar] beam_deg: 120 not in range [10, 90]"));
  CHECK_THAT(error_of(kRoom + "[sonar]\ninside_minimum_cm = 10\n"),
             Catch::Contains("bad.toml:5: [sonar] inside_minimum_cm: 10 not in range [16, 30] or 0"));
  CHECK_THAT(error_of(kRoom + "[tracks]\n\nright_track_gain = 0.1\n"),
             Catch::Contains("bad.toml:6: [tracks] right_track_gain: 0.1 not in range [0.3, 1.5] or 0"));
  CHECK_THAT(error_of(kRoom + "[sonar]\nglass = 1\n"),
             Catch::Contains("bad.toml:5: [sonar]: unknown key 'glass' (expected specular_deg, edge_range_m"));
  // A track's setting is not a sonar's.
  CHECK_THAT(error_of(kRoom + "[sonar]\ndead_zone = 0.1\n"), Catch::Contains("unknown key 'dead_zone'"));
  CHECK_THAT(error_of(kRoom + "[sonar]\nmultipath = \"often\"\n"),
             Catch::Contains("bad.toml:5: [sonar] multipath must be a number"));
  CHECK_THAT(error_of("sonar = 3\n" + kRoom), Catch::Contains("bad.toml:1: sonar must be a [sonar] table"));
  // Integers are numbers too.
  CHECK(applied(kRoom + "[sonar]\nbeam_deg = 50\n").sonar.cone_deg == 50.0);
}

TEST_CASE("the protocol names what parts from the nominal model, by the table's keys, and only that") {
  ExperimentConfig config = quick_experiment();
  json p = protocol_json(config, "quick");
  // At the nominal model: the two settings older protocols always had.
  CHECK(p.at("sonar_specular_deg") == 45.0);
  CHECK(p.at("sonar_edge_range_m") == 0.5);
  for (const char* key : {"sonar_beam_deg", "sonar_multipath", "sonar_inside_minimum_cm", "track_dead_zone",
                          "left_track_gain", "right_track_gain", "turn_rate_scale", "sonar_dropout_burst"}) {
    CHECK_FALSE(p.contains(key));
  }
  auto w = parse_world(kRoom + "[sonar]\nedge_range_m = 0\nbeam_deg = 55\n[tracks]\ndead_zone = 0.2\n", "glass.toml");
  REQUIRE(w);
  apply_world_settings(*w, config.sim);
  p = protocol_json(config, "quick");
  CHECK_FALSE(p.contains("sonar_edge_range_m"));  // 0: corners heard only through their faces, as before it existed
  CHECK(p.at("sonar_beam_deg") == 55.0);
  CHECK(p.at("track_dead_zone") == 0.2);
  CHECK_FALSE(p.contains("sonar_multipath"));
}

TEST_CASE("the envelope's record in seed.json keeps every setting, and older records read as nominal") {
  SimConfig drawn;
  double v = 0.5;
  for (const SimSetting& s : sim_settings()) value_in(drawn, s) = (v += 0.25);
  const json record = envelope_json(drawn);
  CHECK(record.size() == kSimSettingCount);
  CHECK(record.at("beam_deg") == value_in(drawn, *find_setting(SettingGroup::sonar, "beam_deg")));
  const SimConfig back = envelope_from(record);
  for (const SimSetting& s : sim_settings()) CHECK(value_in(back, s) == value_in(drawn, s));
  // A record from before the sonar's later settings.
  const json older{{"turn_rate_scale", 0.9},   {"dead_zone", 0.12},    {"left_track_gain", 1.0},
                   {"right_track_gain", 0.85}, {"specular_deg", 30.0}, {"edge_range_m", 0.2}};
  const SimConfig old = envelope_from(older);
  CHECK(old.robot.right_track_gain == 0.85);
  CHECK(old.sonar.specular_deg == 30.0);
  CHECK(old.sonar.cone_deg == SimConfig{}.sonar.cone_deg);
  CHECK(old.sonar.multipath_probability == 0.0);
  // A record that lost one of the first settings is not a record.
  json torn = older;
  torn.erase("dead_zone");
  CHECK_THROWS(envelope_from(torn));
}

TEST_CASE("every setting has its own key, flag, protocol key and member") {
  std::set<std::string> keys, flags, protocol_keys;
  std::vector<double SonarParams::*> sonar;
  std::vector<double RobotParams::*> tracks;
  for (const SimSetting& s : sim_settings()) {
    CHECK(keys.insert(s.key).second);
    CHECK(flags.insert(flag_name(s)).second);
    CHECK(protocol_keys.insert(s.protocol_key).second);
    CHECK(s.low <= s.high);
    // The nominal model is accepted.
    CHECK(refusal(s, value_in(SimConfig{}, s)).empty());
    if (s.group == SettingGroup::sonar) {
      CHECK(std::find(sonar.begin(), sonar.end(), s.sonar) == sonar.end());
      sonar.push_back(s.sonar);
    } else {
      CHECK(std::find(tracks.begin(), tracks.end(), s.tracks) == tracks.end());
      tracks.push_back(s.tracks);
    }
  }
  CHECK(flag_name(*find_setting(SettingGroup::sonar, "inside_minimum_cm")) == "--inside-minimum-cm");
  CHECK(find_setting(SettingGroup::tracks, "beam_deg") == nullptr);
}
