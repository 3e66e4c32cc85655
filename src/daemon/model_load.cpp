// A model trained off the robot (`corvid-train fit` on a workstation),
// handed over by `corvidctl model load FILE`: it goes through the gate the
// daemon's own candidates go through, on the same newest pairs of the
// experience log, and takes over only if it passes. A file that is not a
// model this build can run (version, network shape, hidden units, checksum)
// is refused for that reason before any pair is read. An ensemble file
// (version 2) is judged on its members' mean, as the planner would use it.
//
// Runs on the socket's slow worker: reading the log and evaluating takes
// from a fraction of a second to seconds (learning.max_frames, the members),
// and meanwhile the socket thread answers everyone else; the loop never
// waits for it.
#include "daemon.hpp"

#include "corvid/dataset.hpp"
#include "corvid/model_file.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>

namespace corvid {
namespace {

std::string percent(double share) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f %%", 100.0 * share);
  return text;
}

}  // namespace

std::string Daemon::load_model(const Request& r) {
  nlohmann::json reply{{"ok", false}, {"accepted", false}, {"name", r.model_name}};
  auto refuse = [&](const std::string& why) {
    log_->warn("model {} offered by {} refused: {}", r.model_name, r.asked_by, why);
    reply["reason"] = why;
    reply["error"] = "model refused: " + why;
    return reply.dump();
  };
  auto offered = parse_model(r.model_file.data(), r.model_file.size(), r.model_name);
  if (!offered) return refuse(offered.error());
  reply["hidden"] = offered->ensemble.hidden();
  reply["members"] = offered->ensemble.size();

  // The pairs it is judged on: the same filter and the same newest pairs as
  // a trained candidate. A model trained on a pulled log with `corvid-train
  // fit --hold-out-newest` at least learning.verify_pairs never saw them,
  // and every frame recorded since the pull is newer still.
  const Eigen::Index verify = config_.learning.verify_pairs;
  log_->info("model {} offered by {}: hidden {}, {} member{}, to be verified on the newest {} pairs", r.model_name,
             r.asked_by, offered->ensemble.hidden(), offered->ensemble.size(), offered->ensemble.size() == 1 ? "" : "s",
             verify);
  // Encoded in the richest layout: it serves the offered model and the one
  // in force whichever inputs each reads.
  FilterParams filter = training_filter(config_);
  filter.layout.change_inputs = true;
  filter.layout.frames = kMaxHistoryFrames;
  auto loaded = load_dataset(log_directory(), filter, static_cast<std::uint64_t>(config_.learning.max_frames));
  if (!loaded) return refuse("cannot read the experience log to verify it: " + loaded.error());
  if (loaded->data.size() < verify) {
    return refuse("the experience log has " + std::to_string(loaded->data.size()) + " usable pairs, the gate needs " +
                  std::to_string(verify));
  }
  const GateSplit split = split_for_gate(loaded->data, verify, filter.layout);

  const std::unique_lock<std::mutex> gate_lock = models_.gate();
  const ModelStore::Entry in_force = models_.current();
  const GateDecision gate = verify_candidate(offered->ensemble, in_force.models.get(), split.newest);
  reply["verified_on_pairs"] = verify;
  reply["direction_accuracy"] = gate.candidate_accuracy;
  reply["current_direction_accuracy"] = gate.current_accuracy;
  const std::string figures = percent(gate.candidate_accuracy) + " direction accuracy on the newest " +
                              std::to_string(verify) + " pairs " + (gate.accept ? "beats" : "does not beat") +
                              " the current model's " + percent(gate.current_accuracy);
  if (!gate.accept) return refuse(gate.reason.rfind("non-finite", 0) == 0 ? gate.reason : figures);

  ModelMetadata meta = offered->metadata;
  meta.validation_direction_accuracy = static_cast<float>(gate.candidate_accuracy);
  if (auto saved = models_.save_and_publish({std::make_shared<ForwardEnsemble>(offered->ensemble), meta, {}}); !saved) {
    log_->error("{}", saved.error());
    reply["warning"] = saved.error();
  }
  log_->info("model {} accepted and in use: hidden {}, {} member{}, {} (offered by {})", r.model_name,
             offered->ensemble.hidden(), offered->ensemble.size(), offered->ensemble.size() == 1 ? "" : "s", figures,
             r.asked_by);
  reply["ok"] = true;
  reply["accepted"] = true;
  reply["reason"] = figures;
  return reply.dump();
}

}  // namespace corvid
