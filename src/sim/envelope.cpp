#include "corvid/sim/envelope.hpp"

#include "corvid/rng.hpp"

namespace corvid::sim {

SimConfig draw_from_envelope(const SimConfig& nominal, std::uint64_t seed) {
  // A stream of its own: the seed's other draws (start poses, exploration)
  // stay what they are at the nominal model, so runs pair by seed.
  Rng rng(seed * 2'654'435'761U + 0xE17E10BEU);
  auto draw = [&](const EnvelopeRange& r) { return r.low + (r.high - r.low) * static_cast<double>(rng.uniform()); };
  SimConfig c = nominal;
  c.robot.turn_rate_scale = draw(kEnvelopeTurnRateScale);
  c.robot.dead_zone = draw(kEnvelopeDeadZone);
  const double weak = draw(kEnvelopeWeakTrackGain);
  (rng.uniform() < 0.5F ? c.robot.left_track_gain : c.robot.right_track_gain) = weak;
  c.sonar.specular_deg = draw(kEnvelopeSpecularDeg);
  c.sonar.edge_range_m = draw(kEnvelopeEdgeRangeM);
  // Drawn after the ones above, so that each seed's earlier draws stay.
  c.sonar.cone_deg = draw(kEnvelopeBeamDeg);
  c.sonar.edge_sensitivity = draw(kEnvelopeEdgeSensitivity);
  c.sonar.thin_range_scale = draw(kEnvelopeThinRangeScale);
  const bool answers_ok = rng.uniform() < 0.5F;
  const double inside_cm = draw(kEnvelopeInsideMinimumCm);
  c.sonar.inside_minimum_cm = answers_ok ? inside_cm : 0.0;
  c.sonar.multipath_probability = draw(kEnvelopeMultipath);
  c.sonar.dropout_burst = draw(kEnvelopeDropoutBurst);
  return c;
}

}  // namespace corvid::sim
