// Sensor-fault detection from the model's residuals: false alarms on a
// long fault-free run, detection delay of each injected fault.
#include "faults_main.hpp"

#include "corvid/file_io.hpp"
#include "corvid/sim/world.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <iostream>
#include <map>
#include <vector>

namespace corvid::sim {

using nlohmann::json;

CLI::App* add_faults_subcommand(CLI::App& app, FaultsOptions& o) {
  CLI::App* fau = app.add_subcommand(
      "faults", "sensor-fault detection from the model's residuals: false alarms and detection delays");
  fau->add_option("WORLD", o.world, "world file")->required();
  fau->add_option("--steps", o.config.fault_free_steps, "fault-free steps (false alarms)")
      ->capture_default_str()
      ->check(CLI::Range(0, 10000000));
  fau->add_option("--trials", o.config.trials_per_fault, "trials of each fault")
      ->capture_default_str()
      ->check(CLI::Range(0, 10000));
  fau->add_option("--seed", o.seed, "seed")->capture_default_str();
  FaultDetectionParams& d = o.config.detection;
  fau->add_option("--score-rate", d.score_rate, "rate of the short-term mean of z^2")->capture_default_str();
  fau->add_option("--suspect-above", d.suspect_above, "suspect when that mean stays above this")->capture_default_str();
  fau->add_option("--clear-below", d.clear_below, "clear when it stays below this")->capture_default_str();
  fau->add_option("--z-clip", d.z_clip, "|z| counted at most this")->capture_default_str();
  fau->add_option("--suspect-after", d.suspect_after_steps, "consecutive steps above")->capture_default_str();
  fau->add_option("--agreement-below", d.suspect_agreement_below, "suspect when the direction agreement falls below")
      ->capture_default_str();
  fau->add_option("--agreement-rate", d.agreement_rate, "rate of the running direction agreement")
      ->capture_default_str();
  fau->add_option("--restarts", o.restarts, "model selection restarts per hidden size (default 3)");
  fau->add_option("--out", o.out, "also write the figures as JSON to this file");
  return fau;
}

int run_faults(const FaultsOptions& o) {
  auto fail = [](const std::string& message) {
    std::cerr << "corvid-sim faults: " << message << "\n";
    return 1;
  };
  auto world = load_world(o.world);
  if (!world) return fail(world.error());
  FaultExperimentConfig config = o.config;
  config.experiment = thesis_experiment(o.restarts);
  const FaultExperimentResult r = run_fault_experiment(*world, config, o.seed);
  json trials = json::array();
  std::map<std::string, std::vector<const FaultTrial*>> by_kind;
  for (const auto& t : r.trials) {
    trials.push_back({{"fault", to_string(t.fault)},
                      {"sonar", t.sonar},
                      {"other", t.other},
                      {"delay_steps", t.delay_steps},
                      {"by_stuck_rule", t.by_stuck_rule},
                      {"cleared", t.cleared}});
    by_kind[to_string(t.fault)].push_back(&t);
  }
  json summary;
  std::cout << "world " << world->name << ", seed " << r.seed << ": " << r.fault_free_steps << " fault-free steps ("
            << r.fault_free_steps * 0.3 / 3600.0 << " h): " << r.false_alarm_episodes << " false alarms ("
            << r.false_alarms_per_hour << " per hour), " << r.suspect_steps << " sonar-steps suspect\n";
  for (const auto& [kind, list] : by_kind) {
    std::vector<double> delays;
    int stuck = 0, cleared = 0;
    for (const FaultTrial* t : list) {
      if (t->delay_steps >= 0) delays.push_back(t->delay_steps);
      stuck += t->by_stuck_rule ? 1 : 0;
      cleared += t->cleared ? 1 : 0;
    }
    std::sort(delays.begin(), delays.end());
    const double median = delays.empty() ? -1.0 : delays[delays.size() / 2];
    const double worst = delays.empty() ? -1.0 : delays.back();
    summary[kind] = {{"trials", list.size()},    {"detected", delays.size()}, {"median_delay_steps", median},
                     {"max_delay_steps", worst}, {"by_stuck_rule", stuck},    {"cleared_after", cleared}};
    std::cout << "  " << kind << ": detected " << delays.size() << " / " << list.size() << ", delay median " << median
              << " steps, max " << worst << " (" << stuck << " by the stuck rule), cleared after the fault: " << cleared
              << "\n";
  }
  const json out{{"world", world->name},
                 {"seed", r.seed},
                 {"fault_free_steps", r.fault_free_steps},
                 {"false_alarm_episodes", r.false_alarm_episodes},
                 {"false_alarms_per_hour", r.false_alarms_per_hour},
                 {"suspect_sonar_steps", r.suspect_steps},
                 {"observe_steps", config.observe_steps},
                 {"offset_cm", config.offset_cm},
                 {"summary", summary},
                 {"trials", trials}};
  if (!o.out.empty()) {
    const std::string text = out.dump(2) + "\n";
    if (auto w = atomic_write_file(o.out, std::vector<std::uint8_t>(text.begin(), text.end())); !w) {
      return fail(w.error());
    }
    std::cout << "wrote " << o.out << "\n";
  }
  return 0;
}

}  // namespace corvid::sim
