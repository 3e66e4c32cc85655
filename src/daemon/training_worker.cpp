#include "daemon.hpp"

#include "corvid/dataset.hpp"
#include "corvid/ensemble.hpp"
#include "corvid/metrics.hpp"
#include "corvid/trainer.hpp"

#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <stdexcept>
#include <thread>

namespace corvid {

namespace {

// An ensemble is judged by what the planner plans on: its members' mean.
double direction_accuracy_on(const ForwardEnsemble& models, const Dataset& pairs) {
  if (pairs.size() == 0) return 0.0;
  return evaluate_predictions(models.predict_batch(pairs.inputs, pairs.layout), pairs).direction_accuracy;
}

}  // namespace

GateDecision verify_candidate(const ForwardEnsemble& candidate, const ForwardEnsemble* current, const Dataset& newest) {
  GateDecision d;
  bool finite = !candidate.empty();
  for (int k = 0; k < candidate.size(); ++k) finite = finite && candidate.member(k).finite();
  if (!finite) {
    d.reason = "non-finite weights";
    return d;
  }
  d.candidate_accuracy = direction_accuracy_on(candidate, newest);
  d.current_accuracy = current != nullptr ? direction_accuracy_on(*current, newest) : 0.0;
  if (!std::isfinite(d.candidate_accuracy) || !(d.candidate_accuracy > d.current_accuracy)) {
    d.reason = "direction accuracy " + std::to_string(d.candidate_accuracy) +
               " on the newest pairs does not beat the current model's " + std::to_string(d.current_accuracy);
    return d;
  }
  d.accept = true;
  return d;
}

GateSplit split_for_gate(const Dataset& all, Eigen::Index verify, const InputLayout& train_layout) {
  const Eigen::Index n = all.size();
  std::vector<Eigen::Index> newest(static_cast<std::size_t>(verify));
  for (Eigen::Index i = 0; i < verify; ++i) newest[static_cast<std::size_t>(i)] = n - verify + i;
  GateSplit split{all.head(n - verify), all.subset(newest)};
  if (train_layout != all.layout) split.train = split.train.rows_for(train_layout);
  return split;
}

void Daemon::hold_gate_for(int ms) {
  const std::unique_lock<std::mutex> gate_lock = models_.gate();
  {
    std::lock_guard<std::mutex> lock(train_status_mutex_);
    train_status_ = "holding the model gate (injected stall, " + std::to_string(ms) + " ms)";
  }
  {
    // A stop does not wait out the stall.
    std::unique_lock<std::mutex> lock(train_mutex_);
    train_cv_.wait_for(lock, std::chrono::milliseconds(ms), [this] { return stopping_.load(); });
  }
  std::lock_guard<std::mutex> lock(train_status_mutex_);
  train_status_ = "idle";
}

void Daemon::trainer_thread() {
  // The robot's learning happens when nothing else wants the CPU.
  sched_param idle{};
  if (pthread_setschedparam(pthread_self(), SCHED_IDLE, &idle) != 0) ::setpriority(PRIO_PROCESS, 0, 19);
  while (true) {
    // The last training's pairs and work buffers are freed by now; give
    // the heap's free top back (mlockall pins every page the heap keeps,
    // so what a training of 20000 pairs grew would otherwise stay locked).
    malloc_trim(0);
    LearningConfig learning;  // this training's, as the last reload left them
    {
      std::unique_lock<std::mutex> lock(train_mutex_);
      train_cv_.wait_for(lock, std::chrono::seconds(1), [&] {
        return stopping_.load() || train_requested_ || crash_trainer_.load() || stall_trainer_gate_ms_.load() > 0 ||
               frames_since_training_.load() >= static_cast<std::uint64_t>(learning_.train_every_frames);
      });
      if (stopping_.load()) return;
      if (crash_trainer_.load()) throw std::runtime_error("injected fault: trainer crash");
      if (const int ms = stall_trainer_gate_ms_.exchange(0); ms > 0) {
        // The simulated robot's fault: the gate held as a verification on
        // a slow board or fsyncs on a slow card hold it.
        lock.unlock();
        hold_gate_for(ms);
        continue;
      }
      if (!train_requested_ &&
          frames_since_training_.load() < static_cast<std::uint64_t>(learning_.train_every_frames)) {
        continue;
      }
      train_requested_ = false;
      learning = learning_;
    }
    frames_since_training_ = 0;
    const std::uint64_t logged_at_start = logged_.load();
    training_ = true;
    auto set_status = [&](const std::string& s) {
      std::lock_guard<std::mutex> lock(train_status_mutex_);
      train_status_ = s;
    };
    set_status("loading the experience log");
    FilterParams filter = training_filter(config_);
    filter.layout.change_inputs = learning.change_inputs;
    filter.layout.frames = learning.history_frames;
    const InputLayout train_layout = filter.layout;
    // The gate judges the model in force on the newest pairs: they carry
    // its inputs too (Dataset::rows_for gives each layout its own).
    if (const auto in_force = models_.current().models) {
      const InputLayout force = in_force->layout();
      filter.layout.change_inputs = filter.layout.change_inputs || force.change_inputs;
      filter.layout.frames = std::max(filter.layout.frames, force.frames);
    }
    auto loaded = load_dataset(log_directory(), filter, static_cast<std::uint64_t>(learning.max_frames));
    if (!loaded) {
      log_->error("training: {}", loaded.error());
      set_status("failed: " + loaded.error());
      training_ = false;
      continue;
    }
    const Eigen::Index n = loaded->data.size();
    const Eigen::Index verify = learning.verify_pairs;
    if (static_cast<std::int64_t>(n) < learning.pairs_needed()) {
      const std::string why = "not enough usable pairs yet (" + std::to_string(n) + ", need " +
                              std::to_string(learning.pairs_needed()) + ")";
      log_->info("training postponed: {}", why);
      set_status("waiting: " + why);
      training_ = false;
      continue;
    }
    // The newest pairs verify; the candidate never sees them.
    const GateSplit split = split_for_gate(loaded->data, verify, train_layout);
    // The split holds copies; the whole set is not needed again, and its
    // megabytes are better reused by the selection and the members' resamples.
    loaded->data = Dataset();
    const Dataset& train = split.train;
    const Dataset& check = split.newest;
    SelectionParams s;
    s.hidden_sizes = learning.hidden_sizes;
    s.restarts = learning.restarts;
    s.train.max_iterations = learning.max_iterations;
    s.train.loss = learning.loss;
    s.seed = options_.seed + models_accepted_ + models_rejected_;
    s.stable_split = true;  // the seed no longer moves pairs between training and validation
    TrainControl control;
    control.cancel = &cancel_training_;
    // Beyond the thesis (issues 23, 38): the routine retrain starts from
    // the model in use at its size; the schedule runs a full selection now
    // and then. `in_use` holds the model for the training's length.
    const ModelStore::Entry in_use = models_.current();
    const ForwardModel& in_use_model = in_use.models->member(0);
    retrain_history_.frames_since_selection = logged_at_start - logged_at_selection_;
    retrain_history_.model_pairs = in_use.metadata.sample_count;
    retrain_history_.model_layout_matches = in_use_model.layout() == train.layout;
    const RetrainChoice choice = choose_retrain(learning.schedule, retrain_history_);
    const bool warm = choice.warm;
    if (warm) {
      log_->info(
          "training on {} pairs ({} held out for verification): retraining the model in use (hidden {}, "
          "trained on {} pairs) from its weights",
          train.size(), verify, in_use_model.hidden(), in_use.metadata.sample_count);
    } else if (learning.schedule.warm_start_pairs > 0) {
      log_->info("training on {} pairs ({} held out for verification): a full selection: {}", train.size(), verify,
                 choice.why);
    } else {
      log_->info("training on {} pairs ({} held out for verification)", train.size(), verify);
    }
    const std::string kind = warm ? "warm start" : "full selection";
    {
      std::lock_guard<std::mutex> lock(train_status_mutex_);
      train_kind_ = warm ? kind : kind + " (" + choice.why + ")";
    }
    control.progress = [&](const TrainProgress& p) {
      set_status(kind + ": training run " + std::to_string(p.run + 1) + "/" + std::to_string(p.runs) + " (hidden " +
                 std::to_string(p.hidden) + ", iteration " + std::to_string(p.iteration) + ")");
    };
    auto selected = warm ? retrain_model(train, in_use_model, s, control) : select_model(train, s, control);
    if (!selected || selected->cancelled) {
      set_status(selected ? "cancelled" : "failed: " + selected.error());
      training_ = false;
      continue;
    }
    // Beyond the thesis: the selected model is the first member, the rest
    // are trained at its hidden size on bootstrap resamples of the same
    // training pairs (never the verify pairs).
    ForwardEnsemble candidate(selected->model);
    if (learning.ensemble_members > 1) {
      EnsembleParams e;
      e.members = learning.ensemble_members;
      e.train = s.train;
      e.seed = s.seed;
      control.progress = [&](const TrainProgress& p) {
        set_status("training ensemble members 2-" + std::to_string(e.members) + " (hidden " + std::to_string(p.hidden) +
                   ", iteration " + std::to_string(p.iteration) + ")");
      };
      candidate = train_ensemble(selected->model, train, e, control);
      if (cancel_training_.load()) {
        set_status("cancelled");
        training_ = false;
        continue;
      }
    }
    std::unique_lock<std::mutex> gate_lock = models_.gate();
    const ModelStore::Entry in_force = models_.current();
    const GateDecision gate = verify_candidate(candidate, in_force.models.get(), check);
    retrain_history_.trained(warm, gate.accept);
    if (!warm) logged_at_selection_ = logged_at_start;
    const double candidate_accuracy = gate.candidate_accuracy;
    const double current_accuracy = gate.current_accuracy;
    if (!gate.accept) {
      ++models_rejected_;
      log_->warn("candidate model rejected: {}", gate.reason);
      set_status("rejected a candidate: " + gate.reason);
      training_ = false;
      continue;
    }
    ModelMetadata meta;
    meta.sample_count = static_cast<std::uint64_t>(train.size());
    meta.validation_direction_accuracy = static_cast<float>(candidate_accuracy);
    meta.created_unix_s = static_cast<std::int64_t>(std::time(nullptr));
    if (auto saved = models_.save_and_publish({std::make_shared<ForwardEnsemble>(candidate), meta, {}}); !saved) {
      log_->error("{}", saved.error());
    }
    ++models_accepted_;
    log_->info("new model in use: hidden {}, {} member{}, direction accuracy {:.1f} % vs {:.1f} % for the previous one",
               candidate.hidden(), candidate.size(), candidate.size() == 1 ? "" : "s", 100.0 * candidate_accuracy,
               100.0 * current_accuracy);
    set_status("idle; last candidate accepted");
    training_ = false;
  }
}

}  // namespace corvid
