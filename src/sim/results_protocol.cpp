// What a run was: the protocol written into results.json, so that runs of
// different protocols can be told apart.
#include "corvid/sim/results_json.hpp"

#include "corvid/sim/sim_settings.hpp"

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
  // Said, as warm-start runs from before it shuffled each phase anew.
  if (learner.warm_start_pairs > 0 && learner.stable_split) j["stable_split"] = true;
  if (learner.warm_initial_step > 0.0F) j["warm_initial_step"] = learner.warm_initial_step;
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
         {"learner", learner_json(c.learner)}};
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
  // The sonar and the tracks, by their table (sim_settings.hpp).
  const SimConfig nominal;
  for (const SimSetting& s : sim_settings()) {
    const double value = value_in(c.sim, s);
    const bool written = s.record == ProtocolRecord::always ||
                         (s.record == ProtocolRecord::when_nonzero && value != 0.0) ||
                         (s.record == ProtocolRecord::when_not_nominal && value != value_in(nominal, s));
    if (written) j[s.protocol_key] = value;
  }
  // The governor's ways out (safety.hpp): a run from before them reads as
  // one with them off.
  const SafetyParams shipped;
  const SafetyParams& g = c.learner.safety;
  if_not("governor_escape_trail_s", g.escape_trail_s, shipped.escape_trail_s);
  if_not("governor_escape_after_s", g.escape_after_s, shipped.escape_after_s);
  if_not("governor_stall_detection", g.stall_detection, shipped.stall_detection);
  // These three came off (0, 0, by the clock) and are on by default now:
  // written against off, a run from before them never pairs with one of
  // today's defaults.
  if_not("governor_memory_drift_share", g.memory_drift_share, 0.0F);
  if_not("governor_back_evidence_s", g.back_evidence_s, 0.0F);
  if_not("governor_ground_ages_standing", g.ground_ages_standing, true);
  if (c.teach_programmed > 0) j["teach_programmed"] = c.teach_programmed;
  if (c.homing.runs > 0) {
    j["homing"] = {{"runs", c.homing.runs}, {"steps", c.homing.steps}, {"arrive_m", c.homing.arrive_m}};
  }
  return j;
}

}  // namespace corvid::sim
