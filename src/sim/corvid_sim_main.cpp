// corvid-sim: the simulated robot from the command line. `experiment` runs
// the thesis's protocol for several seeds in parallel and writes
// results.json, summary.csv and each run's experience log.
#include "corvid/file_io.hpp"
#include "corvid/sim/experiment.hpp"
#include "corvid/sim/render.hpp"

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

// Mean over seeds with 2 sigma / sqrt(n) (the thesis's interval, applied
// across seeds; 0 for a single seed).
json aggregate(const std::vector<double>& values) {
  double mean = 0.0;
  for (double v : values) mean += v;
  mean /= static_cast<double>(std::max<std::size_t>(values.size(), 1));
  double ci = 0.0;
  if (values.size() > 1) {
    double ss = 0.0;
    for (double v : values) ss += (v - mean) * (v - mean);
    ci = 2.0 * std::sqrt(ss / static_cast<double>(values.size() - 1)) / std::sqrt(static_cast<double>(values.size()));
  }
  return json{{"mean", mean}, {"ci95", ci}, {"per_seed", values}};
}

template <typename Get>
json across(const std::vector<SeedResult>& results, Get&& get) {
  std::vector<double> values;
  for (const auto& r : results) values.push_back(get(r));
  return aggregate(values);
}

json results_json(const std::string& world, const std::vector<SeedResult>& results) {
  json out;
  out["world"] = world;
  std::vector<std::uint64_t> seeds;
  for (const auto& r : results) seeds.push_back(r.seed);
  out["seeds"] = seeds;
  json phases = json::array();
  const std::size_t n_phases = results.empty() ? 0 : results[0].phases.size();
  for (std::size_t p = 0; p < n_phases; ++p) {
    json phase;
    phase["phase"] = results[0].phases[p].phase;
    phase["training_steps"] = results[0].phases[p].training_steps;
    phase["training_pairs"] = across(results, [&](const SeedResult& r) { return r.phases[p].training_pairs; });
    phase["hidden"] = across(results, [&](const SeedResult& r) { return r.phases[p].hidden; });
    json goals;
    for (int g = 0; g < kGoalCount; ++g) {
      goals[to_string(kAllGoals[static_cast<std::size_t>(g)])] = across(
          results, [&](const SeedResult& r) { return r.phases[p].goals[static_cast<std::size_t>(g)].reward.mean; });
    }
    phase["goals"] = goals;
    phase["collisions_per_1000_steps"] =
        across(results, [&](const SeedResult& r) { return r.phases[p].collisions_per_1000_steps; });
    phase["direction_accuracy"] = {
        {"all", across(results, [&](const SeedResult& r) { return r.phases[p].prediction.direction_accuracy; })},
        {"front_back",
         across(results, [&](const SeedResult& r) { return r.phases[p].prediction.direction_accuracy_front_back; })},
        {"side", across(results, [&](const SeedResult& r) { return r.phases[p].prediction.direction_accuracy_side; })}};
    phase["rmse_cm"] = {
        {"model", across(results, [&](const SeedResult& r) { return r.phases[p].prediction.rmse_cm; })},
        {"naive", across(results, [&](const SeedResult& r) { return r.phases[p].prediction.naive_rmse_cm; })}};
    phases.push_back(phase);
  }
  out["phases"] = phases;
  json generalization = json::array();
  const std::size_t n_sizes = results.empty() ? 0 : results[0].generalization.size();
  for (std::size_t i = 0; i < n_sizes; ++i) {
    bool everywhere = true;
    for (const auto& r : results) everywhere = everywhere && r.generalization.size() > i;
    if (!everywhere) break;
    generalization.push_back(
        {{"training_pairs", results[0].generalization[i].training_pairs},
         {"direction_accuracy",
          across(results, [&](const SeedResult& r) { return r.generalization[i].held_out.direction_accuracy; })},
         {"rmse_cm", across(results, [&](const SeedResult& r) { return r.generalization[i].held_out.rmse_cm; })},
         {"naive_rmse_cm",
          across(results, [&](const SeedResult& r) { return r.generalization[i].held_out.naive_rmse_cm; })}});
  }
  out["generalization"] = generalization;
  out["wall_seconds_per_seed"] = across(results, [](const SeedResult& r) { return r.wall_seconds; });
  return out;
}

std::string csv_summary(const json& results) {
  std::ostringstream csv;
  csv << "phase,training_steps,metric,mean,ci95\n";
  for (const auto& phase : results["phases"]) {
    auto row = [&](const std::string& metric, const json& m) {
      csv << phase["phase"] << ',' << phase["training_steps"] << ',' << metric << ',' << m["mean"].get<double>() << ','
          << m["ci95"].get<double>() << '\n';
    };
    for (const auto& [goal, m] : phase["goals"].items()) row("reward_" + goal, m);
    row("collisions_per_1000_steps", phase["collisions_per_1000_steps"]);
    row("direction_accuracy", phase["direction_accuracy"]["all"]);
    row("rmse_cm_model", phase["rmse_cm"]["model"]);
    row("rmse_cm_naive", phase["rmse_cm"]["naive"]);
  }
  return csv.str();
}

void print_table(std::ostream& out, const json& r) {
  out << std::fixed << std::setprecision(3);
  out << "phase steps  hold_distance  maximize_distances  keep_forward  direction  rmse_cm(model/naive)  coll/1000\n";
  for (const auto& p : r["phases"]) {
    auto m = [](const json& j) { return j["mean"].get<double>(); };
    out << std::setw(5) << p["phase"].get<int>() << std::setw(6) << p["training_steps"].get<int>() << std::setw(15)
        << m(p["goals"]["hold_distance"]) << std::setw(20) << m(p["goals"]["maximize_distances"]) << std::setw(14)
        << m(p["goals"]["keep_forward_distance"]) << std::setw(10) << 100.0 * m(p["direction_accuracy"]["all"]) << "%"
        << std::setw(11) << m(p["rmse_cm"]["model"]) << " / " << std::setw(6) << m(p["rmse_cm"]["naive"])
        << std::setw(11) << m(p["collisions_per_1000_steps"]) << "\n";
  }
  out << "thesis (real robot, phase 4): hold -0.25, maximize 8.1 -> 8.65, keep forward -0.5, direction ~64 %\n";
  out.unsetf(std::ios::floatfield);
}

int experiment(const std::string& world_path, int seeds, int first_seed, int jobs, const std::string& out_dir,
               bool quick, int restarts, int max_iterations) {
  auto world = load_world(world_path);
  if (!world) {
    std::cerr << "corvid-sim: " << world.error() << "\n";
    return 1;
  }
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec || ::access(out_dir.c_str(), W_OK) != 0) {
    std::cerr << "corvid-sim: cannot write to " << out_dir << "\n";
    return 1;
  }
  ExperimentConfig config = thesis_experiment(restarts, max_iterations);
  if (quick) {
    config = quick_experiment();
    if (restarts > 0) config.selection.restarts = restarts;
    if (max_iterations > 0) config.selection.train.max_iterations = max_iterations;
  }

  std::vector<SeedResult> results(static_cast<std::size_t>(seeds));
  ExperimentProgress progress;
  std::atomic<int> next{0};
  std::vector<std::thread> workers;
  for (int j = 0; j < std::max(1, std::min(jobs, seeds)); ++j) {
    workers.emplace_back([&] {
      for (int i = next++; i < seeds; i = next++) {
        ExperimentConfig c = config;
        const auto seed = static_cast<std::uint64_t>(first_seed + i);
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

  const json out = results_json(world->name, results);
  const std::string text = out.dump(2) + "\n";
  const std::string csv = csv_summary(out);
  auto written = atomic_write_file(out_dir + "/results.json", std::vector<std::uint8_t>(text.begin(), text.end()));
  auto written_csv = atomic_write_file(out_dir + "/summary.csv", std::vector<std::uint8_t>(csv.begin(), csv.end()));
  if (!written || !written_csv) {
    std::cerr << "corvid-sim: " << (written ? written_csv.error() : written.error()) << "\n";
    return 1;
  }
  print_table(std::cout, out);
  std::cout << "wall time per seed: " << out["wall_seconds_per_seed"]["mean"].get<double>() << " s; wrote " << out_dir
            << "/results.json, summary.csv and seed-*/log\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"corvid-sim: the simulated Corvid robot"};
  app.name("corvid-sim");
  app.require_subcommand(1);
  std::string world = "worlds/thesis-arena.toml", out_dir = "results";
  int seeds = 3, first_seed = 1, restarts = 0, max_iterations = 0;
  int jobs = static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  bool quick = false;
  CLI::App* exp = app.add_subcommand("experiment", "the thesis's learning phases and evaluations, per seed");
  exp->add_option("--world", world, "world file")->capture_default_str();
  exp->add_option("--seeds", seeds, "number of seeds")->capture_default_str()->check(CLI::Range(1, 1000));
  exp->add_option("--first-seed", first_seed, "first seed")->capture_default_str();
  exp->add_option("--jobs", jobs, "seeds run in parallel")->capture_default_str()->check(CLI::Range(1, 256));
  exp->add_option("--out", out_dir, "output directory")->capture_default_str();
  exp->add_flag("--quick", quick, "short evaluations and small model selections (tests)");
  exp->add_option("--restarts", restarts, "model selection restarts per hidden size (default 3)");
  exp->add_option("--max-iterations", max_iterations, "RPROP iterations per training at most");
  RenderOptions render_options;
  CLI::App* render = add_render_subcommand(app, render_options);
  CLI11_PARSE(app, argc, argv);
  if (render->parsed()) return run_render(render_options);
  try {
    return experiment(world, seeds, first_seed, jobs, out_dir, quick, restarts, max_iterations);
  } catch (const std::exception& e) {
    std::cerr << "corvid-sim: " << e.what() << "\n";
    return 1;
  }
}
