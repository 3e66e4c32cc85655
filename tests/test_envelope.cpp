// The envelope (envelope.hpp): each seed's robot drawn from the documented
// ranges, the same robot for the same seed, recorded with the seed's result.
#include "corvid/sim/envelope.hpp"
#include "corvid/sim/experiment.hpp"
#include "corvid/sim/results_json.hpp"
#include "corvid/sim/seed_json.hpp"
#include "corvid/sim/world.hpp"
#include "test_paths.hpp"

#include <catch2/catch.hpp>

#include <set>
#include <string>

using namespace corvid::sim;

namespace {

bool within(double x, const EnvelopeRange& r) {
  return x >= r.low && x <= r.high;
}

}  // namespace

TEST_CASE("the envelope draws every parameter inside its range, the same for a seed, another for another seed") {
  const SimConfig nominal;
  std::set<double> turn_rates;
  int weak_left = 0, answering = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    INFO("seed " << seed);
    const SimConfig c = draw_from_envelope(nominal, seed);
    CHECK(within(c.robot.turn_rate_scale, kEnvelopeTurnRateScale));
    CHECK(within(c.robot.dead_zone, kEnvelopeDeadZone));
    CHECK(within(c.sonar.specular_deg, kEnvelopeSpecularDeg));
    CHECK(within(c.sonar.edge_range_m, kEnvelopeEdgeRangeM));
    CHECK(within(c.sonar.cone_deg, kEnvelopeBeamDeg));
    CHECK(within(c.sonar.edge_sensitivity, kEnvelopeEdgeSensitivity));
    CHECK(within(c.sonar.thin_range_scale, kEnvelopeThinRangeScale));
    CHECK(within(c.sonar.multipath_probability, kEnvelopeMultipath));
    CHECK(within(c.sonar.dropout_burst, kEnvelopeDropoutBurst));
    // Either the below-minimum report or a valid 17-18 cm answer.
    const bool answers = c.sonar.inside_minimum_cm != 0.0;
    if (answers) CHECK(within(c.sonar.inside_minimum_cm, kEnvelopeInsideMinimumCm));
    answering += answers ? 1 : 0;
    // One track weaker, the other as built.
    const bool left = c.robot.right_track_gain == 1.0;
    CHECK(within(left ? c.robot.left_track_gain : c.robot.right_track_gain, kEnvelopeWeakTrackGain));
    CHECK((left ? c.robot.right_track_gain : c.robot.left_track_gain) == 1.0);
    weak_left += left ? 1 : 0;
    // What the envelope does not draw is kept.
    CHECK(c.robot.max_speed_mps == nominal.robot.max_speed_mps);
    CHECK(c.sonar.noise_sd_m == nominal.sonar.noise_sd_m);
    CHECK(c.addresses == nominal.addresses);
    const SimConfig again = draw_from_envelope(nominal, seed);
    CHECK(again.robot.dead_zone == c.robot.dead_zone);
    CHECK(again.sonar.specular_deg == c.sonar.specular_deg);
    turn_rates.insert(c.robot.turn_rate_scale);
  }
  CHECK(turn_rates.size() == 40U);
  CHECK(weak_left > 5);
  CHECK(weak_left < 35);
  CHECK(answering > 5);
  CHECK(answering < 35);
}

TEST_CASE("a seed run in the envelope drives the drawn robot and records it with its result") {
  auto world = load_world(std::string(corvid::test::source_dir()) + "/worlds/thesis-arena.toml");
  REQUIRE(world.ok());
  ExperimentConfig config = quick_experiment();
  config.generalization_pairs = {};
  config.oracle = false;
  const SeedResult nominal = run_seed(*world, config, 3);
  CHECK_FALSE(nominal.envelope.has_value());
  config.envelope = true;
  const SeedResult drawn = run_seed(*world, config, 3);
  REQUIRE(drawn.envelope.has_value());
  const SimConfig expected = draw_from_envelope(config.sim, 3);
  CHECK(drawn.envelope->robot.dead_zone == expected.robot.dead_zone);
  CHECK(drawn.envelope->sonar.specular_deg == expected.sonar.specular_deg);
  // Another robot drives otherwise: the first evaluation's path differs.
  const auto& a = nominal.phases.back().goals[0].path;
  const auto& b = drawn.phases.back().goals[0].path;
  REQUIRE(a.size() == b.size());
  bool differs = false;
  for (std::size_t i = 0; i < a.size() && !differs; ++i) differs = a[i].x != b[i].x || a[i].y != b[i].y;
  CHECK(differs);
  // Kept in the seed's own file (for a merge) and in results.json.
  const auto read = seed_from_json(seed_json(drawn));
  REQUIRE(read.ok());
  REQUIRE(read->envelope.has_value());
  CHECK(read->envelope->robot.turn_rate_scale == expected.robot.turn_rate_scale);
  CHECK(read->envelope->robot.left_track_gain == expected.robot.left_track_gain);
  CHECK(read->envelope->sonar.edge_range_m == expected.sonar.edge_range_m);
  CHECK(read->envelope->sonar.cone_deg == expected.sonar.cone_deg);
  CHECK(read->envelope->sonar.edge_sensitivity == expected.sonar.edge_sensitivity);
  CHECK(read->envelope->sonar.thin_range_scale == expected.sonar.thin_range_scale);
  CHECK(read->envelope->sonar.inside_minimum_cm == expected.sonar.inside_minimum_cm);
  CHECK(read->envelope->sonar.multipath_probability == expected.sonar.multipath_probability);
  CHECK(read->envelope->sonar.dropout_burst == expected.sonar.dropout_burst);
  CHECK_FALSE(seed_json(nominal).contains("envelope"));
  const nlohmann::json j = results_json({world->name, protocol_json(config, "test"), nullptr}, {drawn});
  CHECK(j["protocol"]["envelope"]["dead_zone"] ==
        nlohmann::json::array({kEnvelopeDeadZone.low, kEnvelopeDeadZone.high}));
  CHECK(j["envelope_per_seed"][0]["dead_zone"].get<double>() == expected.robot.dead_zone);
  CHECK(j["protocol"]["envelope"]["multipath"] ==
        nlohmann::json::array({kEnvelopeMultipath.low, kEnvelopeMultipath.high}));
  CHECK(j["envelope_per_seed"][0]["beam_deg"].get<double>() == expected.sonar.cone_deg);
  // A nominal run's protocol names none of the sonar's later settings.
  const nlohmann::json plain = protocol_json(quick_experiment(), "test");
  for (const char* key : {"sonar_beam_deg", "sonar_edge_sensitivity", "sonar_thin_range_scale",
                          "sonar_inside_minimum_cm", "sonar_multipath", "sonar_dropout_burst"}) {
    CHECK_FALSE(plain.contains(key));
  }
  ExperimentConfig wide = quick_experiment();
  wide.sim.sonar.cone_deg = 55.0;
  wide.sim.sonar.multipath_probability = 0.2;
  const nlohmann::json recorded = protocol_json(wide, "test");
  CHECK(recorded["sonar_beam_deg"] == 55.0);
  CHECK(recorded["sonar_multipath"] == 0.2);
}
