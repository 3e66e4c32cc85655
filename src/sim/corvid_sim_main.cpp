// corvid-sim: the simulated robot from the command line. `experiment` runs
// the thesis's protocol for several seeds in parallel and writes
// results.json, summary.csv and each seed's experience log and paths;
// `survey` measures what a world allows before anything is learnt.
#include "corvid/file_io.hpp"
#include "corvid/sim/experiment.hpp"
#include "corvid/sim/render.hpp"
#include "corvid/sim/results_json.hpp"
#include "corvid/sim/survey.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <unistd.h>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <thread>

namespace {

using namespace corvid;
using namespace corvid::sim;
using nlohmann::json;

struct Options {
  std::string world = "worlds/thesis-arena.toml";
  std::string out = "results";
  int seeds = 3, first_seed = 1, restarts = 0, max_iterations = 0;
  int jobs = static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  bool quick = false, no_oracle = false;
  double specular_deg = SonarParams{}.specular_deg;
  int poses = SurveyConfig{}.poses;
  std::uint64_t survey_seed = 1;
};

Status write_text(const std::string& path, const std::string& text) {
  return atomic_write_file(path, std::vector<std::uint8_t>(text.begin(), text.end()));
}

int fail(const std::string& message) {
  std::cerr << "corvid-sim: " << message << "\n";
  return 1;
}

SurveyConfig survey_config(const Options& o, const ExperimentConfig& experiment) {
  SurveyConfig c;
  c.poses = o.poses;
  c.seed = o.survey_seed;
  c.experiment = experiment;
  return c;
}

int survey(const Options& o) {
  auto world = load_world(o.world);
  if (!world) return fail(world.error());
  ExperimentConfig experiment;
  experiment.sim.sonar.specular_deg = o.specular_deg;
  const SurveyResult s = survey_world(*world, survey_config(o, experiment));
  print_survey(std::cout, world->name, s);
  if (!o.out.empty()) {
    auto written = write_text(o.out, survey_json(world->name, s).dump(2) + "\n");
    if (!written) return fail(written.error());
    std::cout << "wrote " << o.out << "\n";
  }
  return 0;
}

int experiment(const Options& o) {
  const std::string& out_dir = o.out;
  const int seeds = o.seeds;
  auto world = load_world(o.world);
  if (!world) return fail(world.error());
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec || ::access(out_dir.c_str(), W_OK) != 0) return fail("cannot write to " + out_dir);
  ExperimentConfig config = thesis_experiment(o.restarts, o.max_iterations);
  if (o.quick) {
    config = quick_experiment();
    if (o.restarts > 0) config.selection.restarts = o.restarts;
    if (o.max_iterations > 0) config.selection.train.max_iterations = o.max_iterations;
  }
  config.oracle = !o.no_oracle;
  config.sim.sonar.specular_deg = o.specular_deg;

  std::vector<SeedResult> results(static_cast<std::size_t>(seeds));
  ExperimentProgress progress;
  std::atomic<int> next{0};
  std::vector<std::thread> workers;
  for (int j = 0; j < std::max(1, std::min(o.jobs, seeds)); ++j) {
    workers.emplace_back([&] {
      for (int i = next++; i < seeds; i = next++) {
        ExperimentConfig c = config;
        const auto seed = static_cast<std::uint64_t>(o.first_seed + i);
        c.log_directory = out_dir + "/seed-" + std::to_string(seed) + "/log";
        std::filesystem::remove_all(c.log_directory);
        results[static_cast<std::size_t>(i)] = run_seed(*world, c, seed, &progress);
      }
    });
  }
  const bool tty = ::isatty(STDERR_FILENO) == 1;
  const std::uint64_t total = protocol_steps(config) * static_cast<std::uint64_t>(seeds);
  int last_percent = -1;
  while (progress.seeds_done < seeds) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    const int percent = static_cast<int>(100 * progress.steps / std::max<std::uint64_t>(total, 1));
    if (tty) {
      std::cerr << "\r  " << progress.steps << " / " << total << " steps (" << percent << " %), " << progress.seeds_done
                << " / " << seeds << " seeds done" << std::flush;
    } else if (percent / 10 != last_percent / 10) {
      std::cerr << "  " << percent << " % (" << progress.seeds_done << " / " << seeds << " seeds done)\n";
    }
    last_percent = percent;
  }
  for (auto& w : workers) w.join();
  if (tty) std::cerr << "\n";

  // The room's own figures, to read the rewards against.
  const SurveyResult room = survey_world(*world, survey_config(o, config));
  const RunDescription run{world->name, o.quick ? "quick" : "full", &config};
  const json out = results_json(run, results, room);
  for (const auto& r : results) {
    const std::string path = out_dir + "/seed-" + std::to_string(r.seed) + "/paths.json";
    if (auto written = write_text(path, paths_json(*world, r).dump() + "\n"); !written) return fail(written.error());
  }
  if (auto written = write_text(out_dir + "/results.json", out.dump(2) + "\n"); !written) return fail(written.error());
  if (auto written = write_text(out_dir + "/summary.csv", csv_summary(out)); !written) return fail(written.error());
  print_table(std::cout, out);
  std::cout << "wall time per seed: " << out["wall_seconds_per_seed"]["mean"].get<double>() << " s; wrote " << out_dir
            << "/results.json, summary.csv and seed-*/{log,paths.json}\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"corvid-sim: the simulated Corvid robot"};
  app.name("corvid-sim");
  app.require_subcommand(1);
  Options o;
  CLI::App* exp = app.add_subcommand("experiment", "the thesis's learning phases and evaluations, per seed");
  exp->add_option("--world", o.world, "world file")->capture_default_str();
  exp->add_option("--seeds", o.seeds, "number of seeds")->capture_default_str()->check(CLI::Range(1, 1000));
  exp->add_option("--first-seed", o.first_seed, "first seed")->capture_default_str();
  exp->add_option("--jobs", o.jobs, "seeds run in parallel")->capture_default_str()->check(CLI::Range(1, 256));
  exp->add_option("--out", o.out, "output directory")->capture_default_str();
  exp->add_flag("--quick", o.quick, "short evaluations and logs, small model selections (tests)");
  exp->add_option("--restarts", o.restarts, "model selection restarts per hidden size (default 3)");
  exp->add_option("--max-iterations", o.max_iterations, "RPROP iterations per training at most");
  exp->add_flag("--no-oracle", o.no_oracle, "skip the oracle's evaluations (the limit of the architecture)");
  exp->add_option("--specular-deg", o.specular_deg,
                  "a flat surface further than this from a sonar's axis gives no echo")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 90.0));
  CLI::App* sur =
      app.add_subcommand("survey", "what a world allows: each goal's reward at standing poses, no-echo share");
  sur->add_option("WORLD", o.world, "world file")->required();
  sur->add_option("--poses", o.poses, "random free standing poses")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  sur->add_option("--seed", o.survey_seed, "seed of the poses and the untrained robot")->capture_default_str();
  sur->add_option("--specular-deg", o.specular_deg,
                  "a flat surface further than this from a sonar's axis gives no echo")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 90.0));
  sur->add_option("--out", o.out, "also write the figures as JSON to this file");
  RenderOptions render_options;
  CLI::App* render = add_render_subcommand(app, render_options);
  CLI11_PARSE(app, argc, argv);
  if (render->parsed()) return run_render(render_options);
  if (sur->parsed() && sur->count("--out") == 0) o.out.clear();
  try {
    return sur->parsed() ? survey(o) : experiment(o);
  } catch (const std::exception& e) {
    return fail(e.what());
  }
}
