#include "train_cli.hpp"

#include "log_frames.hpp"
#include "train_cli_support.hpp"

#include "corvid/dataset.hpp"
#include "corvid/ensemble.hpp"
#include "corvid/experience_log.hpp"
#include "corvid/model_file.hpp"

#include <CLI/CLI.hpp>

#include <unistd.h>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace corvid {
namespace train_cli {

namespace fs = std::filesystem;

void print_filter(std::ostream& out, const std::string& dir, const LoadedDataset& d) {
  const FilterReport& f = d.filter;
  out << "experience log " << dir << ": " << d.log.records << " records in " << d.log.segments << " segments";
  if (d.log.corrupt_records > 0) out << ", " << d.log.corrupt_records << " corrupt records skipped";
  if (d.log.dropped_tail_bytes > 0) out << ", " << d.log.dropped_tail_bytes << " bytes of torn tail ignored";
  out << "\n";
  for (const auto& bad : d.log.bad_segments) out << "  skipped segment " << bad << "\n";
  out << "filter: " << f.frames << " frames -> " << f.kept_frames() << " kept in " << f.runs << " runs -> " << f.pairs
      << " pairs\n"
      << "  dropped: " << f.duplicates << " duplicate readings, " << f.invalid << " with a failed sonar, "
      << f.evaluation << " evaluation frames, " << f.short_run_frames << " in " << f.short_runs << " short runs\n";
}

std::string percent(double v) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << 100.0 * v << " %";
  return s.str();
}

void print_metrics(std::ostream& out, const PredictionMetrics& m) {
  out << std::fixed << std::setprecision(2) << "  pairs                  " << m.pairs << "\n"
      << "  direction accuracy     " << percent(m.direction_accuracy) << " (front/back "
      << percent(m.direction_accuracy_front_back) << ", side " << percent(m.direction_accuracy_side) << ")\n"
      << "  RMSE of change         " << m.rmse_cm << " cm (naive no-change predictor " << m.naive_rmse_cm << " cm)\n";
  out.unsetf(std::ios::floatfield);
}

std::string describe_members(const ForwardEnsemble& e) {
  return "hidden " + std::to_string(e.hidden()) +
         (e.size() == 1 ? std::string() : ", " + std::to_string(e.size()) + " members") +
         (e.layout().change_inputs ? ", change inputs" : "") +
         (e.layout().oldest_frame() ? ", " + std::to_string(e.layout().frames) + " frames" : std::string());
}

int fail(std::ostream& err, const std::string& message) {
  err << "corvid-train: " << message << "\n";
  return 1;
}

Result<LoadedDataset> load(const std::string& dir, const FilterParams& params) {
  auto loaded = load_dataset(dir, params);
  if (!loaded) return loaded;
  if (loaded->log.records == 0) return Error{"experience log " + dir + " holds no frames"};
  return loaded;
}

Status check_writable(const std::string& path) {
  const fs::path parent = fs::absolute(path).parent_path();
  if (!fs::is_directory(parent)) return Error{"cannot write " + path + ": " + parent.string() + " is not a directory"};
  if (::access(parent.c_str(), W_OK) != 0) {
    return Error{"cannot write " + path + ": " + std::strerror(errno)};
  }
  if (fs::is_directory(path)) return Error{"cannot write " + path + ": it is a directory"};
  return success();
}

namespace {

int eval(const std::string& model_path, const std::string& log_dir, const FilterOptions& filter, std::ostream& out,
         std::ostream& err) {
  auto model = load_model(model_path);
  if (!model) {
    return fail(err, model.error());
  }
  // The pairs carry the inputs the model reads.
  FilterParams params = filter.params;
  params.layout = model->ensemble.layout();
  auto data = load(log_dir, params);
  if (!data) {
    return fail(err, data.error());
  }
  print_filter(out, log_dir, *data);
  if (data->data.size() == 0) {
    err << "corvid-train: no usable pairs in " << log_dir << " to evaluate on\n";
    return 1;
  }
  out << "model " << model_path << " (" << describe_members(model->ensemble) << ", trained on "
      << model->metadata.sample_count << " pairs):\n";
  print_metrics(out,
                evaluate_predictions(model->ensemble.predict_batch(data->data.inputs, data->data.layout), data->data));
  return 0;
}

// The same CSV as `corvid-log export --csv` (its one writer), kept here
// for the scripts written against 0.1.
int export_csv(const std::string& log_dir, const std::string& csv_path, std::ostream& out, std::ostream& err) {
  if (auto writable = check_writable(csv_path); !writable) {
    return fail(err, writable.error());
  }
  auto rows = FrameRows::open(log_dir, nullptr);
  if (!rows) {
    return fail(err, rows.error());
  }
  // Into a temporary file, renamed into place only when complete.
  const std::string temp = csv_path + ".tmp." + std::to_string(::getpid());
  std::uint64_t written = 0;
  {
    std::ofstream csv(temp);
    if (!csv) {
      err << "corvid-train: cannot write " << temp << ": " << std::strerror(errno) << "\n";
      return 1;
    }
    written = *write_frames_csv(*rows, csv);
    csv.flush();
    if (!csv) {
      err << "corvid-train: writing " << temp << " failed: " << std::strerror(errno) << "\n";
      std::remove(temp.c_str());
      return 1;
    }
  }
  if (written == 0) {
    std::remove(temp.c_str());
    err << "corvid-train: experience log " << log_dir << " holds no frames\n";
    return 1;
  }
  if (std::rename(temp.c_str(), csv_path.c_str()) != 0) {
    err << "corvid-train: cannot rename " << temp << " to " << csv_path << ": " << std::strerror(errno) << "\n";
    std::remove(temp.c_str());
    return 1;
  }
  out << "wrote " << written << " frames to " << csv_path << "\n";
  return 0;
}

}  // namespace
}  // namespace train_cli

int corvid_train_main(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  CLI::App app{"corvid-train: train and evaluate corvid forward models from experience logs"};
  app.name("corvid-train");
  app.require_subcommand(1);

  std::string log_dir, out_path, hidden = "auto", criterion = "direction", model_path, csv_path;
  int restarts = 3;
  int max_iterations = 5000;
  std::uint64_t seed = 1;
  double validation_fraction = 0.5;
  int hold_out_newest = kDefaultHoldOutNewest;
  int members = 1;
  int jobs = 1;
  train_cli::FilterOptions filter;

  CLI::App* fit_cmd = app.add_subcommand("fit", "filter a log, train with model selection, write the best model");
  fit_cmd->add_option("--log", log_dir, "experience log directory")->required();
  fit_cmd->add_option("--out", out_path, "model file to write (atomically)")->required();
  fit_cmd->add_option("--hidden", hidden, "hidden units: auto (2, 4, ..., 16) or a number 1..16")
      ->capture_default_str();
  fit_cmd->add_option("--restarts", restarts, "trainings per hidden size")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  fit_cmd->add_option("--seed", seed, "seed for shuffling and initial weights")->capture_default_str();
  fit_cmd->add_option("--max-iterations", max_iterations, "RPROP iterations per training at most")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000000));
  fit_cmd->add_option("--criterion", criterion, "validation criterion")
      ->capture_default_str()
      ->check(CLI::IsMember({"direction", "mse"}));
  fit_cmd->add_option("--validation-fraction", validation_fraction, "share of pairs held out for validation")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 0.99));
  fit_cmd
      ->add_option("--hold-out-newest", hold_out_newest,
                   "newest pairs never trained on: at least the robot's learning.verify_pairs, for its gate")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000000));
  fit_cmd
      ->add_option("--members", members,
                   "ensemble members: 1 is the thesis's one model; more are trained at the chosen hidden size on "
                   "bootstrap resamples (a version 2 model file)")
      ->capture_default_str()
      ->check(CLI::Range(1, kMaxEnsemble));
  fit_cmd
      ->add_option("--jobs", jobs,
                   "trainings of the selection run at once, one a thread: the same model on any number, sooner "
                   "on a workstation's cores")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  filter.add_to(*fit_cmd);
  auto* change_inputs = fit_cmd->add_flag("--change-inputs", filter.params.layout.change_inputs,
                                          "beyond the thesis: the model also reads each sonar's change since the "
                                          "last frame (x10, clamped); written as model file version 3");
  auto* history_frames =
      fit_cmd
          ->add_option("--history-frames", filter.params.layout.frames,
                       "beyond the thesis: frames of history the model reads, 2 (the thesis's) or 3 (S(t-2) and "
                       "M(t-2) too); 3 is written as model file version 3")
          ->capture_default_str()
          ->check(CLI::Range(kThesisHistoryFrames, kMaxHistoryFrames));
  std::string from_path;
  fit_cmd
      ->add_option("--from", from_path,
                   "beyond the thesis: retrain this model file's (first) network from its weights at its size, "
                   "one training instead of the selection, as corvidd's learning.warm_start_pairs; its inputs are "
                   "the file's")
      ->check(CLI::ExistingFile)
      ->excludes(change_inputs)
      ->excludes(history_frames)
      ->excludes(fit_cmd->get_option("--hidden"))
      ->excludes(fit_cmd->get_option("--restarts"));

  CLI::App* eval_cmd = app.add_subcommand("eval", "metrics of a model on a log");
  eval_cmd->add_option("--model", model_path, "model file")->required();
  eval_cmd->add_option("--log", log_dir, "experience log directory")->required();
  filter.add_to(*eval_cmd);

  CLI::App* export_cmd =
      app.add_subcommand("export", "frames of a log as CSV, one frame a line (as corvid-log export --csv)");
  export_cmd->add_option("--log", log_dir, "experience log directory")->required();
  export_cmd->add_option("--csv", csv_path, "CSV file to write")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e, out, err);
  }
  try {
    if (fit_cmd->parsed()) {
      return train_cli::fit(log_dir, out_path, hidden, restarts, seed, max_iterations, criterion, validation_fraction,
                            hold_out_newest, members, from_path, jobs, filter, out, err);
    }
    if (eval_cmd->parsed()) return train_cli::eval(model_path, log_dir, filter, out, err);
    return train_cli::export_csv(log_dir, csv_path, out, err);
  } catch (const std::exception& e) {
    return train_cli::fail(err, e.what());
  }
}

}  // namespace corvid
