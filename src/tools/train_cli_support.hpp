// What corvid-train's subcommands share (train_cli.cpp, train_fit.cpp): the
// log filter's options and the messages and checks every subcommand uses.
#pragma once

#include "corvid/dataset.hpp"
#include "corvid/ensemble.hpp"
#include "corvid/metrics.hpp"
#include "corvid/result.hpp"

#include <CLI/CLI.hpp>

#include <cstdint>
#include <ostream>
#include <string>

namespace corvid::train_cli {

// The log filter's flags, over FilterParams and its defaults.
struct FilterOptions {
  FilterParams params;

  void add_to(CLI::App& app) {
    app.add_option("--min-step-ms", params.min_step_ms, "shortest time step kept inside a run")->capture_default_str();
    app.add_option("--max-step-ms", params.max_step_ms, "longest time step kept inside a run")->capture_default_str();
    app.add_option("--min-run", params.min_run_frames, "shortest run (frames) kept")->capture_default_str();
  }
};

void print_filter(std::ostream& out, const std::string& dir, const LoadedDataset& d);
std::string percent(double v);
void print_metrics(std::ostream& out, const PredictionMetrics& m);
// "hidden 8" for the thesis's one model, "hidden 8, 5 members" for an
// ensemble, whose metrics are its members' mean's.
std::string describe_members(const ForwardEnsemble& e);
// One clear message and a non-zero exit.
int fail(std::ostream& err, const std::string& message);
// A log's pairs; a log with no frames is an error.
Result<LoadedDataset> load(const std::string& dir, const FilterParams& params);
// Fail before minutes of training, not after.
Status check_writable(const std::string& path);

// `fit`: model selection (or with `from_path` a warm start) on a log,
// written as a model file.
int fit(const std::string& log_dir, const std::string& out_path, const std::string& hidden, int restarts,
        std::uint64_t seed, int max_iterations, const std::string& criterion, double validation_fraction,
        Eigen::Index hold_out_newest, int members, const std::string& from_path, int jobs, FilterOptions filter,
        std::ostream& out, std::ostream& err);

}  // namespace corvid::train_cli
