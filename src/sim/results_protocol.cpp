// What a run was: the protocol written into results.json, so that runs of
// different protocols can be told apart.
#include "corvid/sim/results_json.hpp"

namespace corvid::sim {

using nlohmann::json;

const char* corvid_version() {
  return CORVID_VERSION;
}

json learner_json(const LearnerConfig& learner) {
  json j{{"name", learner.name},
         {"exploration", to_string(learner.exploration.kind)},
         {"ensemble", learner.ensemble},
         {"spread_penalty", learner.spread_penalty},
         {"depth", learner.depth},
         {"level_weights", learner.level_weights},
         {"fault_detection", learner.fault_detection},
         {"sensor_wiring", learner.sensor_wiring},
         {"rprop", learner.rprop == RpropVariant::irprop_minus ? "irprop-" : "irprop+"}};
  // Only when set: the results of runs from before issue 23 describe the
  // same learner as they did.
  if (learner.inputs.change_inputs) j["change_inputs"] = true;
  if (learner.inputs.oldest_frame()) j["history_frames"] = learner.inputs.frames;
  if (learner.hidden_max > 0) j["hidden_max"] = learner.hidden_max;
  if (learner.loss.kind != LossKind::squared) j["loss"] = to_string(learner.loss.kind);
  if (learner.loss.kind == LossKind::huber) j["huber_delta_m"] = learner.loss.huber_delta_m;
  if (learner.loss.skip_no_echo) j["skip_no_echo"] = true;
  if (learner.warm_start_pairs > 0) j["warm_start_pairs"] = learner.warm_start_pairs;
  return j;
}

json protocol_json(const ExperimentConfig& c, const std::string& name) {
  json j{{"name", name},
         {"phase_steps", c.phase_steps},
         {"evaluation_steps", c.evaluation_steps},
         {"goal_every_steps", c.goal_every_steps},
         {"curriculum_epsilon", c.curriculum_epsilon},
         {"initial_hidden", c.initial_hidden},
         {"test_log_pairs", c.test_log_pairs},
         {"exploration_run_steps", c.exploration_run_steps},
         {"generalization_pairs", c.generalization_pairs},
         {"oracle", c.oracle},
         {"oracle_depths", c.oracle_depths},
         {"oracle_held_steps", c.oracle_held_steps},
         {"selection",
          {{"hidden_sizes", c.selection.hidden_sizes},
           {"restarts", c.selection.restarts},
           {"max_iterations", c.selection.train.max_iterations}}},
         {"generalization_selection",
          {{"hidden_sizes", c.generalization_selection.hidden_sizes},
           {"restarts", c.generalization_selection.restarts},
           {"max_iterations", c.generalization_selection.train.max_iterations}}},
         {"sonar_specular_deg", c.sim.sonar.specular_deg},
         {"learner", learner_json(c.learner)}};
  // Only when on: the protocols of runs before it read as they did.
  if (c.sim.sonar.edge_range_m > 0.0) j["sonar_edge_range_m"] = c.sim.sonar.edge_range_m;
  if (c.envelope) {
    auto range = [](const EnvelopeRange& r) { return json::array({r.low, r.high}); };
    j["envelope"] = {
        {"turn_rate_scale", range(kEnvelopeTurnRateScale)},     {"dead_zone", range(kEnvelopeDeadZone)},
        {"weak_track_gain", range(kEnvelopeWeakTrackGain)},     {"specular_deg", range(kEnvelopeSpecularDeg)},
        {"edge_range_m", range(kEnvelopeEdgeRangeM)},           {"beam_deg", range(kEnvelopeBeamDeg)},
        {"edge_sensitivity", range(kEnvelopeEdgeSensitivity)},  {"thin_range_scale", range(kEnvelopeThinRangeScale)},
        {"inside_minimum_cm", range(kEnvelopeInsideMinimumCm)}, {"multipath", range(kEnvelopeMultipath)},
        {"dropout_burst", range(kEnvelopeDropoutBurst)}};
  }
  // What parts from the nominal model, and only that: the protocols of
  // runs from before each setting read as they did.
  const auto if_not = [&j](const char* key, auto value, auto nominal) {
    if (value != nominal) j[key] = value;
  };
  const SonarParams sonar_nominal;
  const SonarParams& sonar = c.sim.sonar;
  if_not("sonar_beam_deg", sonar.cone_deg, sonar_nominal.cone_deg);
  if_not("sonar_edge_sensitivity", sonar.edge_sensitivity, sonar_nominal.edge_sensitivity);
  if_not("sonar_thin_range_scale", sonar.thin_range_scale, sonar_nominal.thin_range_scale);
  if_not("sonar_inside_minimum_cm", sonar.inside_minimum_cm, sonar_nominal.inside_minimum_cm);
  if_not("sonar_multipath", sonar.multipath_probability, sonar_nominal.multipath_probability);
  if_not("sonar_dropout_burst", sonar.dropout_burst, sonar_nominal.dropout_burst);
  // The tracks.
  const RobotParams nominal;
  const RobotParams& r = c.sim.robot;
  if_not("turn_rate_scale", r.turn_rate_scale, nominal.turn_rate_scale);
  if_not("track_dead_zone", r.dead_zone, nominal.dead_zone);
  if_not("left_track_gain", r.left_track_gain, nominal.left_track_gain);
  if_not("right_track_gain", r.right_track_gain, nominal.right_track_gain);
  // The governor's ways out (safety.hpp): a run from before them reads as
  // one with them off.
  const SafetyParams shipped;
  const SafetyParams& g = c.learner.safety;
  if_not("governor_escape_trail_s", g.escape_trail_s, shipped.escape_trail_s);
  if_not("governor_escape_after_s", g.escape_after_s, shipped.escape_after_s);
  if_not("governor_stall_detection", g.stall_detection, shipped.stall_detection);
  return j;
}

}  // namespace corvid::sim
