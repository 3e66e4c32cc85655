// Learner configurations by name, for `corvid-sim experiment --learner`
// and `--compare`.
#include "corvid/sim/experiment.hpp"

#include <cmath>
#include <cstdlib>
#include <sstream>

namespace corvid::sim {

namespace {

bool parse_float(const std::string& text, float& out) {
  char* end = nullptr;
  const float v = std::strtof(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v)) return false;
  out = v;
  return true;
}

// A whole number lo..hi, written as parse_float reads it ("3", "3.0").
bool parse_whole(const std::string& text, int lo, int hi, int& out) {
  float v = 0.0F;
  if (!parse_float(text, v) || v < static_cast<float>(lo) || v > static_cast<float>(hi) ||
      v != static_cast<float>(static_cast<int>(v))) {
    return false;
  }
  out = static_cast<int>(v);
  return true;
}

}  // namespace

const char* learner_options_help() {
  return "thesis (uniform exploration, one model, depth 2) or options joined by '+':\n"
         "  babble | progress | disagreement   exploration strategy\n"
         "  ensemble[=K]                       K members on bootstrap resamples (default 5)\n"
         "  risk[=L]                           leaf reward - L x the members' spread (default 1)\n"
         "  depth=D                            look-ahead depth 1..4 (default 2)\n"
         "  weights=W1:W2:..                   equation 1's weights per level (default 1:2:3:4)\n"
         "  original-planner                   the original implementation's planner as coded: depth=3+weights=1:1:3\n"
         "  faults                             residual sensor-fault detection\n"
         "  irprop-                            train with iRPROP- (no weight backtracking), the original's Encog\n"
         "  permute[=P0:..:P7]                 the learner sees the sonars in another order (thesis 8.2)\n"
         "  change-inputs                      8 more inputs: each sonar's change S(t) - S(t-1), x10, clamped\n"
         "  three-frames                       10 more inputs: the frame before the last two, S(t-2) and M(t-2)\n"
         "  huber[=M]                          train on the Huber loss: squared within M metres of error,\n"
         "                                     absolute beyond (default 0.02)\n"
         "  l1                                 train on the absolute error\n"
         "  skip-no-echo                       changes to or from no echo count for nothing in the loss\n"
         "  hidden-max[=H]                     while the selection picks its largest size, try larger up to H\n"
         "                                     (default 32)\n"
         "  warm-start[=N]                     once the model in use was chosen on N pairs (default 400), retrain\n"
         "                                     it from its weights at its size instead of selecting anew, each\n"
         "                                     pair's side (training, validation) fixed for life by its timestamp\n"
         "  shuffled-split                     with warm-start: each phase's split shuffled anew (before issue 38)\n"
         "  warm-step=S                        with warm-start: its first RPROP step S (0 < S <= 1; the thesis's\n"
         "                                     0.1 is sized for fresh random weights)\n"
         "  default                            corvid's default learner";
}

Result<LearnerConfig> learner_from_name(const std::string& name) {
  LearnerConfig c;
  c.name = name;
  std::stringstream in(name);
  std::string token;
  while (std::getline(in, token, '+')) {
    const auto eq = token.find('=');
    const std::string key = token.substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : token.substr(eq + 1);
    auto bad = [&](const std::string& why) { return Error{"learner '" + name + "': " + token + ": " + why}; };
    float v = 0.0F;
    if (key == "thesis" && value.empty()) {
      continue;
    } else if (key == "default" && value.empty()) {
      // corvid's default learner is the thesis's: on 10 seeds in two
      // worlds no option beat it with separated intervals everywhere
      // (bench/README.md, "Beyond the thesis").
      continue;
    } else if (auto kind = exploration_from_string(key); kind && value.empty()) {
      c.exploration.kind = *kind;
    } else if (key == "ensemble") {
      if (value.empty()) {
        c.ensemble = 5;
      } else if (!parse_whole(value, 1, kMaxEnsemble, c.ensemble)) {
        return bad("members must be a whole number 1.." + std::to_string(kMaxEnsemble));
      }
    } else if (key == "risk") {
      if (value.empty()) {
        c.spread_penalty = 1.0F;
      } else if (!parse_float(value, v) || v < 0.0F) {
        return bad("lambda must be a number >= 0");
      } else {
        c.spread_penalty = v;
      }
      if (c.ensemble < 2) c.ensemble = 5;  // a spread needs members
    } else if (key == "depth") {
      if (!parse_whole(value, 1, kMaxPlanDepth, c.depth)) {
        return bad("depth must be a whole number 1.." + std::to_string(kMaxPlanDepth));
      }
    } else if (key == "original-planner" && value.empty()) {
      // The thesis describes two levels weighted 1, 2 (5.4.4); the
      // original implementation's code searched three, weighted 1, 1, 3.
      c.depth = 3;
      c.level_weights = {1.0F, 1.0F, 3.0F, LearnerConfig{}.level_weights[3]};
    } else if (key == "weights") {
      std::stringstream ws(value);
      std::string w;
      std::size_t level = 0;
      while (std::getline(ws, w, ':')) {
        if (level >= c.level_weights.size() || !parse_float(w, v) || v < 0.0F) {
          return bad("weights are up to " + std::to_string(kMaxPlanDepth) + " numbers >= 0 separated by ':'");
        }
        c.level_weights[level++] = v;
      }
      if (level == 0) return bad("no weights given");
    } else if (key == "permute") {
      // Default: a derangement that sends every sonar to the far side of
      // the ring and mirrors it, so no slot keeps its neighbours.
      std::array<int, kSensorCount> w{5, 2, 7, 4, 1, 6, 3, 0};
      if (!value.empty()) {
        std::stringstream ws(value);
        std::string x;
        std::size_t i = 0;
        std::array<bool, kSensorCount> seen{};
        int sonar = 0;
        while (std::getline(ws, x, ':')) {
          if (i >= w.size() || !parse_whole(x, 0, kSensorCount - 1, sonar) || seen[static_cast<std::size_t>(sonar)]) {
            return bad("a permutation of 0..7 separated by ':'");
          }
          seen[static_cast<std::size_t>(sonar)] = true;
          w[i++] = sonar;
        }
        if (i != w.size()) return bad("a permutation of 0..7 separated by ':'");
      }
      c.sensor_wiring = w;
    } else if (key == "faults" && value.empty()) {
      c.fault_detection = true;
    } else if (key == "irprop-" && value.empty()) {
      c.rprop = RpropVariant::irprop_minus;
    } else if (key == "change-inputs" && value.empty()) {
      c.inputs.change_inputs = true;
    } else if (key == "three-frames" && value.empty()) {
      c.inputs.frames = kMaxHistoryFrames;
    } else if (key == "huber") {
      c.loss.kind = LossKind::huber;
      if (!value.empty()) {
        if (!parse_float(value, v) || v <= 0.0F) return bad("the Huber threshold must be a number of metres > 0");
        c.loss.huber_delta_m = v;
      }
    } else if (key == "l1" && value.empty()) {
      c.loss.kind = LossKind::absolute;
    } else if (key == "skip-no-echo" && value.empty()) {
      c.loss.skip_no_echo = true;
    } else if (key == "warm-start") {
      if (value.empty()) {
        c.warm_start_pairs = 400;
      } else if (!parse_whole(value, 1, 1000000, c.warm_start_pairs)) {
        return bad("the pairs a model must have been chosen on: a whole number 1..1000000");
      }
    } else if (key == "warm-step") {
      if (!parse_float(value, v) || !(v > 0.0F) || v > 1.0F) return bad("the first step must be a number, 0 < S <= 1");
      c.warm_initial_step = v;
    } else if (key == "shuffled-split" && value.empty()) {
      c.stable_split = false;
    } else if (key == "hidden-max") {
      if (value.empty()) {
        c.hidden_max = kMaxHidden;
      } else if (!parse_whole(value, 1, kMaxHidden, c.hidden_max)) {
        return bad("the largest hidden size must be a whole number 1.." + std::to_string(kMaxHidden));
      }
    } else {
      return bad(
          "unknown option (known: thesis, default, babble, progress, disagreement, ensemble[=K], risk[=L], "
          "depth=D, weights=W1:W2:.., original-planner, faults, permute[=P0:..:P7], irprop-, change-inputs, "
          "three-frames, "
          "huber[=M], l1, skip-no-echo, hidden-max[=H], warm-start[=N], shuffled-split, warm-step=S)");
    }
  }
  // The model in use plans in the robot's order; retraining it on rewired
  // pairs would need it rewired first, which nothing here does.
  if (c.warm_start_pairs > 0 && c.sensor_wiring != LearnerConfig{}.sensor_wiring) {
    return Error{"learner '" + name + "': warm-start does not combine with permute"};
  }
  if (!c.stable_split && c.warm_start_pairs == 0) {
    return Error{"learner '" + name + "': shuffled-split needs warm-start (a fresh selection always shuffles)"};
  }
  if (c.warm_initial_step > 0.0F && c.warm_start_pairs == 0) {
    return Error{"learner '" + name + "': warm-step needs warm-start"};
  }
  if (c.exploration.kind == ExplorationKind::disagreement && c.ensemble < 2) c.ensemble = 5;
  return c;
}

TrainParams learner_training(const LearnerConfig& learner, TrainParams train) {
  train.rprop.variant = learner.rprop;
  train.loss = learner.loss;
  return train;
}

PlannerParams planner_params(const LearnerConfig& learner) {
  PlannerParams p;
  p.depth = learner.depth;
  p.level_weights = learner.level_weights;
  p.spread_penalty = learner.spread_penalty;
  p.safety = learner.safety;
  return p;
}

Dataset wired(const Dataset& data, const std::array<int, kSensorCount>& wiring) {
  Dataset out = data;
  for (int i = 0; i < kSensorCount; ++i) {
    const int from = wiring[static_cast<std::size_t>(i)];
    for (int f = 0; f < 2; ++f) out.inputs.row(f * kFrameInputs + 2 + i) = data.inputs.row(f * kFrameInputs + 2 + from);
    if (data.layout.change_inputs) out.inputs.row(kChangeOffset + i) = data.inputs.row(kChangeOffset + from);
    if (data.layout.oldest_frame()) {
      const int oldest = data.layout.oldest_offset() + 2;
      out.inputs.row(oldest + i) = data.inputs.row(oldest + from);
    }
    out.targets.row(i) = data.targets.row(from);
    out.changes_m.row(i) = data.changes_m.row(from);
    if (data.has_echoed()) out.echoed.row(i) = data.echoed.row(from);
  }
  return out;
}

const Dataset& in_wiring(const Dataset& data, const std::array<int, kSensorCount>& wiring,
                         std::optional<Dataset>& storage) {
  if (wiring == LearnerConfig{}.sensor_wiring) return data;
  return storage.emplace(wired(data, wiring));
}

ForwardModel unwired(const ForwardModel& model, const std::array<int, kSensorCount>& wiring) {
  ForwardModel out = model;
  for (int i = 0; i < kSensorCount; ++i) {
    const int to = wiring[static_cast<std::size_t>(i)];
    for (int f = 0; f < 2; ++f) {
      out.input_weights().col(f * kFrameInputs + 2 + to) = model.input_weights().col(f * kFrameInputs + 2 + i);
    }
    if (model.layout().change_inputs) {
      out.input_weights().col(kChangeOffset + to) = model.input_weights().col(kChangeOffset + i);
    }
    if (model.layout().oldest_frame()) {
      const int oldest = model.layout().oldest_offset() + 2;
      out.input_weights().col(oldest + to) = model.input_weights().col(oldest + i);
    }
    out.output_weights().row(to) = model.output_weights().row(i);
    out.output_bias()(to) = model.output_bias()(i);
  }
  return out;
}

StepOptions step_options(const LearnerConfig& learner) {
  StepOptions o;
  o.exploration = learner.exploration;
  o.fault_detection = learner.detection;
  o.fault_detection.enabled = learner.fault_detection;
  return o;
}

}  // namespace corvid::sim
