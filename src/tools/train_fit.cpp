// corvid-train fit: the selection (or a warm start) on a log's pairs, the
// newest held out for the robot's gate, written as a model file.
#include "train_cli_support.hpp"

#include "corvid/model_file.hpp"
#include "corvid/sim/training_threads.hpp"
#include "corvid/trainer.hpp"

#include <unistd.h>
#include <ctime>
#include <functional>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <optional>
#include <set>

namespace corvid::train_cli {

int fit(const std::string& log_dir, const std::string& out_path, const std::string& hidden, int restarts,
        std::uint64_t seed, int max_iterations, const std::string& criterion, double validation_fraction,
        Eigen::Index hold_out_newest, int members, const std::string& from_path, int jobs, FilterOptions filter,
        std::ostream& out, std::ostream& err) {
  // A warm start (issue 23, corvidd's learning.warm_start_pairs): the
  // pairs in the inputs the model reads.
  std::optional<ForwardModel> from;
  if (!from_path.empty()) {
    auto loaded = load_model(from_path);
    if (!loaded) return fail(err, loaded.error());
    from = loaded->ensemble.member(0);
    filter.params.layout = from->layout();
  }
  SelectionParams s;
  s.restarts = restarts;
  s.seed = seed;
  s.validation_fraction = validation_fraction;
  // The robot's own split: a model fitted here and retrained there later
  // is never judged on pairs it trained on.
  s.stable_split = true;
  s.train.max_iterations = max_iterations;
  s.train.criterion = criterion == "mse" ? Criterion::mse : Criterion::direction_error;
  if (hidden != "auto") {
    int h = 0;
    try {
      std::size_t used = 0;
      h = std::stoi(hidden, &used);
      if (used != hidden.size()) throw std::invalid_argument(hidden);
    } catch (const std::exception&) {
      err << "corvid-train: --hidden must be 'auto' or a number, not '" << hidden << "'\n";
      return 2;
    }
    s.hidden_sizes = {h};
  }
  if (auto writable = check_writable(out_path); !writable) {
    return fail(err, writable.error());
  }
  auto data = load(log_dir, filter.params);
  if (!data) {
    return fail(err, data.error());
  }
  print_filter(out, log_dir, *data);
  if (hold_out_newest > 0) {
    // The robot's gate judges a model sent back on its newest pairs; leaving
    // them out here keeps that judgement on data the model never saw.
    if (data->data.size() <= hold_out_newest) {
      return fail(err, "experience log " + log_dir + " has " + std::to_string(data->data.size()) +
                           " usable pairs, not more than the " + std::to_string(hold_out_newest) +
                           " newest held out (--hold-out-newest)");
    }
    data->data = data->data.head(data->data.size() - hold_out_newest);
    out << "held out the newest " << hold_out_newest
        << " pairs (the robot's gate verifies on them): " << data->data.size() << " pairs left for training\n";
  }

  // Several trainings at once report from their threads, interleaved: a
  // line as each starts, and no live counter.
  const bool live = ::isatty(STDOUT_FILENO) == 1 && &out == &std::cout && jobs == 1;
  TrainControl control;
  std::mutex progress_mutex;
  std::set<int> started;
  control.progress = [&](const TrainProgress& p) {
    const std::lock_guard<std::mutex> lock(progress_mutex);
    if (live) {
      out << "\r  run " << (p.run + 1) << "/" << p.runs << "  hidden " << std::setw(2) << p.hidden << "  iteration "
          << std::setw(5) << p.iteration << "  train mse " << std::setprecision(4) << p.train_mse
          << "  best validation " << p.best_validation_error << "   " << std::flush;
    } else if (started.insert(p.run).second) {
      out << "  training run " << (p.run + 1) << "/" << p.runs << " (hidden " << p.hidden << ")\n";
    }
  };
  if (jobs > 1) {
    control.parallel = [jobs](int count, const std::function<void(int)>& run) {
      sim::run_on_threads(jobs, count, run);
    };
  }
  if (from) {
    out << "retraining " << from_path << " (hidden " << from->hidden() << ") from its weights\n";
  }
  auto result = from ? retrain_model(data->data, *from, s, control) : select_model(data->data, s, control);
  if (live) out << "\n";
  if (!result) {
    err << "corvid-train: " << result.error() << " (log " << log_dir << ")\n";
    return 1;
  }

  out << "model selection (" << result->train_pairs << " training pairs, " << result->validation_pairs
      << " validation pairs, criterion " << to_string(s.train.criterion) << "):\n"
      << "  hidden restart iterations best_at  val_direction  val_mse\n";
  for (std::size_t i = 0; i < result->table.size(); ++i) {
    const SelectionEntry& e = result->table[i];
    out << "  " << std::setw(6) << e.hidden << std::setw(8) << e.restart << std::setw(11) << e.iterations
        << std::setw(8) << e.best_iteration << std::setw(14) << percent(e.validation_direction_accuracy)
        << std::setw(10) << std::fixed << std::setprecision(5) << e.validation_mse
        << (i == result->best_index ? "  <- chosen" : "") << "\n";
    out.unsetf(std::ios::floatfield);
  }
  out << "chosen model on the validation set (hidden " << result->model.hidden() << "):\n";
  print_metrics(out, result->validation);

  // Beyond the thesis: the chosen model and members - 1 more of its size,
  // each on a bootstrap resample of all the pairs (as corvidd's trainer).
  ForwardEnsemble ensemble(result->model);
  if (members > 1) {
    EnsembleParams e;
    e.members = members;
    e.train = s.train;
    e.seed = seed;
    out << "training " << (members - 1) << " more ensemble members (hidden " << result->model.hidden()
        << ", bootstrap resamples of " << data->data.size() << " pairs)\n";
    control.progress = nullptr;
    ensemble = train_ensemble(result->model, data->data, e, control);
    if (ensemble.size() != members) {
      return fail(err, "only " + std::to_string(ensemble.size()) + " of " + std::to_string(members) +
                           " ensemble members trained (too few pairs, or a member diverged)");
    }
  }

  ModelMetadata meta;
  meta.sample_count = static_cast<std::uint64_t>(result->train_pairs);
  meta.validation_direction_accuracy = static_cast<float>(result->validation.direction_accuracy);
  meta.created_unix_s = static_cast<std::int64_t>(std::time(nullptr));
  if (auto saved = save_model(out_path, ensemble, meta); !saved) {
    return fail(err, saved.error());
  }
  out << "wrote " << out_path << " (" << describe_members(ensemble) << ")\n";
  return 0;
}

}  // namespace corvid::train_cli
