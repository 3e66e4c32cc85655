// corvid-sim: the simulated robot from the command line. `experiment` runs
// the thesis's protocol for several seeds in parallel and writes
// results.json, summary.csv and each seed's experience log and paths;
// `survey` measures what a world allows before anything is learnt.
#include "corvid/file_io.hpp"
#include "corvid/obstacle_memory.hpp"
#include "corvid/sim/compare.hpp"
#include "corvid/sim/experiment.hpp"
#include "corvid/sim/render.hpp"
#include "corvid/sim/results_json.hpp"
#include "corvid/sim/seed_json.hpp"
#include "corvid/sim/survey.hpp"

#include "faults_main.hpp"
#include "sim_options.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <thread>

namespace {

using namespace corvid;
using namespace corvid::sim;
using nlohmann::json;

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
  o.settings.apply(*world, experiment.sim);
  const SurveyResult s = survey_world(*world, survey_config(o, experiment));
  print_survey(std::cout, world->name, s);
  if (!o.out.empty()) {
    auto written = write_text(o.out, survey_json(world->name, s).dump(2) + "\n");
    if (!written) return fail(written.error());
    std::cout << "wrote " << o.out << "\n";
  }
  return 0;
}

bool write_results(const std::string& out_dir, const RunDescription& run, const std::vector<SeedResult>& results,
                   json* written_json = nullptr) {
  const json out = results_json(run, results);
  if (written_json != nullptr) *written_json = out;
  for (const auto& [name, text] : {std::pair<std::string, std::string>{"results.json", out.dump(2) + "\n"},
                                   std::pair<std::string, std::string>{"summary.csv", csv_summary(out)}}) {
    if (auto written = write_text(out_dir + "/" + name, text); !written) {
      fail(written.error());
      return false;
    }
  }
  print_table(std::cout, out);
  std::cout << "trainings stopped by the iteration cap: " << out["iteration_cap"]["at_cap"] << " of "
            << out["iteration_cap"]["trainings"] << "\n";
  std::cout << "wall time per seed: " << out["wall_seconds_per_seed"]["mean"].get<double>() << " s; wrote " << out_dir
            << "/results.json, summary.csv and seed-*/{log,paths.json,seed.json}\n";
  return true;
}

int experiment(const Options& o, const std::string& learner_name, const std::string& out_dir, bool oracle,
               json* results_out) {
  const int seeds = o.seeds;
  auto world = load_world(o.world);
  if (!world) return fail(world.error());
  auto learner = learner_from_name(learner_name);
  if (!learner) return fail(learner.error());
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec || ::access(out_dir.c_str(), W_OK) != 0) return fail("cannot write to " + out_dir);
  ExperimentConfig config = thesis_experiment(o.restarts, o.max_iterations);
  if (o.quick) {
    config = quick_experiment();
    if (o.restarts > 0) config.selection.restarts = o.restarts;
    if (o.max_iterations > 0) config.selection.train.max_iterations = o.max_iterations;
  }
  config.oracle = oracle;
  config.oracle_depths = o.oracle_depths;
  if (!o.oracle_held.empty()) {
    config.oracle_held_steps.clear();
    for (int h : o.oracle_held) {
      if (h > 0) config.oracle_held_steps.push_back(h);
    }
  }
  if (o.no_generalization) config.generalization_pairs.clear();
  config.homing.runs = o.homing;
  config.homing.steps = o.homing_steps;
  config.teach_programmed = o.teach_programmed;
  // Issue 23: the robot does not stop at the thesis's 5000 steps.
  if (o.lifetime) config.phase_steps.insert(config.phase_steps.end(), {20000, 50000});
  o.settings.apply(*world, config.sim);
  config.envelope = o.envelope;
  config.learner = *learner;
  config.learner.safety = o.safety;
  config.learner.safety.stall_detection = !o.no_stall_detection;
  config.collision_log_directory = o.collision_log;
  if (!o.collision_log.empty()) {
    std::filesystem::create_directories(o.collision_log, ec);
    if (ec || ::access(o.collision_log.c_str(), W_OK) != 0) return fail("cannot write to " + o.collision_log);
  }
  std::cerr << "learner " << learner->name << " -> " << out_dir << "\n";

  std::vector<SeedResult> results(static_cast<std::size_t>(seeds));
  ExperimentProgress progress;
  std::atomic<int> next{0};
  std::vector<std::thread> workers;
  // Seeds first; the threads left over go to each seed's model selections
  // (--seeds 1 --jobs 2: one seed, its trainings on two threads). The
  // figures are the same on any number of threads.
  const int seed_workers = std::max(1, std::min(o.jobs, seeds));
  config.selection_threads = std::max(1, o.jobs / seed_workers);
  for (int j = 0; j < seed_workers; ++j) {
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
  const RunDescription run{world->name, protocol_json(config, o.quick ? "quick" : "full"),
                           survey_json(world->name, room)};
  for (const auto& r : results) {
    const std::string dir = out_dir + "/seed-" + std::to_string(r.seed);
    if (auto written = write_text(dir + "/paths.json", paths_json(*world, r).dump() + "\n"); !written) {
      return fail(written.error());
    }
    if (auto written = write_text(dir + "/seed.json", seed_json(r).dump() + "\n"); !written) {
      return fail(written.error());
    }
  }
  return write_results(out_dir, run, results, results_out) ? 0 : 1;
}

// Each learner on the same seeds into OUT/<learner>/, then one table. The
// oracle does not depend on the learner: only the first run evaluates it.
int compare(const Options& o) {
  std::vector<std::pair<std::string, json>> runs;
  for (std::size_t i = 0; i < o.compare.size(); ++i) {
    if (!learner_from_name(o.compare[i])) return fail(learner_from_name(o.compare[i]).error());
  }
  for (std::size_t i = 0; i < o.compare.size(); ++i) {
    json r;
    const int rc = experiment(o, o.compare[i], o.out + "/" + o.compare[i], !o.no_oracle && i == 0, &r);
    if (rc != 0) return rc;
    runs.emplace_back(o.compare[i], std::move(r));
  }
  const auto markdown = write_comparison(o.out, runs);
  if (!markdown) return fail(markdown.error());
  std::cout << "\n" << *markdown << "wrote " << o.out << "/compare.json and compare.md\n";
  return 0;
}

// The table again from earlier runs: learners run apart (other machines,
// `merge`d shards) or a table written by an older corvid.
int compare_earlier(const std::string& out, const std::vector<std::string>& dirs) {
  const auto runs = read_runs(dirs);
  if (!runs) return fail("compare: " + runs.error());
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) return fail("compare: cannot create " + out + ": " + ec.message());
  const auto markdown = write_comparison(out, *runs);
  if (!markdown) return fail("compare: " + markdown.error());
  std::cout << *markdown << "wrote " << out << "/compare.json and compare.md\n";
  return 0;
}

// Shards of one experiment (the same world, protocol and corvid, disjoint
// seeds) into the result of one run over all their seeds.
int merge(const std::string& out_dir, const std::vector<std::string>& shards) {
  struct Shard {
    std::string dir;
    json results;
  };
  std::vector<Shard> read;
  for (const auto& dir : shards) {
    std::ifstream in(dir + "/results.json");
    if (!in) return fail("merge: cannot read " + dir + "/results.json");
    json j = json::parse(in, nullptr, false);
    if (j.is_discarded() || !j.is_object()) return fail("merge: " + dir + "/results.json is not JSON");
    read.push_back({dir, std::move(j)});
  }
  const Shard& first = read.front();
  std::map<std::uint64_t, std::pair<SeedResult, std::string>> seeds;
  for (const Shard& shard : read) {
    for (const char* field : {"world", "corvid_version", "protocol", "survey"}) {
      const json a = first.results.value(field, json()), b = shard.results.value(field, json());
      if (a == b) continue;
      std::string detail;
      if (a.is_object() && b.is_object()) {
        for (const auto& [key, value] : a.items()) {
          if (!b.contains(key) || b[key] != value) {
            detail = "." + key + ": " + value.dump() + " vs " + b.value(key, json()).dump();
            break;
          }
        }
      } else {
        detail = ": " + a.dump() + " vs " + b.dump();
      }
      return fail("merge: " + shard.dir + " differs from " + first.dir + " in " + field + detail);
    }
    for (const auto& seed : shard.results.value("seeds", json::array())) {
      const auto n = seed.get<std::uint64_t>();
      const std::string path = shard.dir + "/seed-" + std::to_string(n) + "/seed.json";
      if (auto seen = seeds.find(n); seen != seeds.end()) {
        return fail("merge: seed " + std::to_string(n) + " is in both " + seen->second.second + " and " + shard.dir);
      }
      std::ifstream in(path);
      const json j = in ? json::parse(in, nullptr, false) : json();
      auto result = seed_from_json(j);
      if (!result) return fail("merge: " + path + ": " + result.error());
      seeds.emplace(n, std::make_pair(std::move(*result), shard.dir));
    }
  }
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  std::vector<SeedResult> results;
  for (auto& [n, entry] : seeds) {
    results.push_back(std::move(entry.first));
    const std::filesystem::path from = entry.second + "/seed-" + std::to_string(n);
    const std::filesystem::path to = out_dir + "/seed-" + std::to_string(n);
    if (std::filesystem::equivalent(from.parent_path(), to.parent_path(), ec)) continue;
    std::filesystem::copy(
        from, to, std::filesystem::copy_options::recursive | std::filesystem::copy_options::overwrite_existing, ec);
    if (ec) return fail("merge: cannot copy " + from.string() + " to " + to.string() + ": " + ec.message());
  }
  const RunDescription run{first.results.value("world", ""), first.results.value("protocol", json()),
                           first.results.value("survey", json())};
  std::cout << "merged " << results.size() << " seeds from " << read.size() << " shards\n";
  return write_results(out_dir, run, results) ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"corvid-sim: the simulated Corvid robot"};
  app.name("corvid-sim");
  app.require_subcommand(1);
  Options o;
  add_experiment_subcommand(app, o);
  CLI::App* sur = add_survey_subcommand(app, o);
  std::string merged;
  std::vector<std::string> shards;
  CLI::App* mer = app.add_subcommand("merge", "merge experiment outputs over disjoint seeds into one");
  mer->add_option("OUT", merged, "output directory")->required();
  mer->add_option("DIR", shards, "shard output directories")->required()->expected(1, 10000);
  std::string compared;
  std::vector<std::string> earlier;
  CLI::App* cmp =
      app.add_subcommand("compare", "one table of learners from earlier experiments' outputs (the first the baseline)");
  cmp->add_option("OUT", compared, "where compare.{json,md} go")->required();
  cmp->add_option("DIR", earlier, "experiment output directories, each with results.json")
      ->required()
      ->expected(1, 100);
  FaultsOptions faults_options;
  CLI::App* fau = add_faults_subcommand(app, faults_options);
  RenderOptions render_options;
  CLI::App* render = add_render_subcommand(app, render_options);
  CLI11_PARSE(app, argc, argv);
  if (render->parsed()) return run_render(render_options);
  if (mer->parsed()) {
    try {
      return merge(merged, shards);
    } catch (const std::exception& e) {
      return fail(std::string("merge: ") + e.what());
    }
  }
  if (cmp->parsed()) return compare_earlier(compared, earlier);
  if (sur->parsed() && sur->count("--out") == 0) o.out.clear();
  try {
    if (fau->parsed()) return run_faults(faults_options);
    if (sur->parsed()) return survey(o);
    if (!o.compare.empty()) return compare(o);
    return experiment(o, o.learner, o.out, !o.no_oracle, nullptr);
  } catch (const std::exception& e) {
    return fail(e.what());
  }
}
