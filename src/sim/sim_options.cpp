#include "sim_options.hpp"

#include "corvid/obstacle_memory.hpp"
#include "corvid/sim/experiment.hpp"
#include "corvid/taught_goal.hpp"

#include <CLI/CLI.hpp>

#include <string>

namespace corvid::sim {

void SettingFlags::apply(const World& world, SimConfig& config) const {
  apply_world_settings(world, config);
  for (const auto& [setting, flag] : flags) {
    if (flag->count() > 0) value_in(config, *setting) = value_in(given, *setting);
  }
}

void add_setting_options(CLI::App* app, SettingFlags& flags, bool with_tracks) {
  for (const SimSetting& s : sim_settings()) {
    if (s.group == SettingGroup::tracks && !with_tracks) continue;
    // The table's own rule, so that a flag and a world file refuse alike.
    const CLI::Validator in_range(
        [&s](std::string& text) {
          try {
            return refusal(s, std::stod(text));
          } catch (const std::exception&) {
            return std::string();  // not a number: the conversion says so
          }
        },
        "", "in range");
    CLI::Option* flag =
        app->add_option(flag_name(s), value_in(flags.given, s), s.help)->capture_default_str()->check(in_range);
    flags.flags.emplace_back(&s, flag);
  }
}

CLI::App* add_experiment_subcommand(CLI::App& app, Options& o) {
  CLI::App* exp = app.add_subcommand("experiment", "the thesis's learning phases and evaluations, per seed");
  exp->add_option("--world", o.world, "world file")->capture_default_str();
  exp->add_option("--seeds", o.seeds, "number of seeds")->capture_default_str()->check(CLI::Range(1, 1000));
  exp->add_option("--first-seed", o.first_seed, "first seed")->capture_default_str();
  exp->add_option("--jobs", o.jobs, "threads: seeds run in parallel, a seed's trainings on what is left over")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  exp->add_option("--out", o.out, "output directory")->capture_default_str();
  exp->add_flag("--quick", o.quick, "short evaluations and logs, small model selections (tests)");
  exp->add_option("--restarts", o.restarts, "model selection restarts per hidden size (default 3)");
  exp->add_option("--max-iterations", o.max_iterations, "RPROP iterations per training at most");
  exp->add_option("--learner", o.learner, std::string("the learner: ") + learner_options_help())->capture_default_str();
  exp->add_option("--compare", o.compare,
                  "run these learners (comma-separated, the first the baseline) on the same seeds into OUT/<learner>/ "
                  "and write OUT/compare.{json,md}")
      ->delimiter(',')
      ->excludes("--learner");
  exp->add_flag("--lifetime", o.lifetime,
                "two phases more, at 20000 and 50000 exploration steps: where accuracy and rewards stop growing "
                "(a thesis-learner seed's training grows about tenfold)");
  exp->add_option("--homing", o.homing,
                  "teach a place at a random pose of each seed's room, and after every phase home to it from this many "
                  "random starts; beside a random walk and the oracle on the same starts (0: none)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100));
  exp->add_option("--homing-steps", o.homing_steps, "steps a homing run may take")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  exp->add_option("--teach-programmed", o.teach_programmed,
                  "teach each of the three goals by this many examples, the test log's frames where its programmed "
                  "reward is highest; after every phase pursue it and score it on the programmed reward, beside the "
                  "programmed goal and a random walk from the same start (0: none)")
      ->capture_default_str()
      ->check(CLI::Range(0, kMaxTaughtExamples));
  exp->add_flag("--no-generalization", o.no_generalization,
                "skip the generalisation analysis (most of a seed's training time)");
  exp->add_option(
      "--collision-log", o.collision_log,
      "diagnosis: a JSON line per collision (test log as phase 0, learning, evaluation) in DIR/collisions-seed-N.jsonl "
      "(commands, room, memory, contact)");
  exp->add_flag("--no-oracle", o.no_oracle, "skip the oracle's evaluations (the limit of the architecture)");
  exp->add_option("--oracle-depths", o.oracle_depths,
                  "also evaluate the exact oracle with the planner's tree this deep (comma-separated, 3..4; depth 4's "
                  "625 leaves about double a seed without generalisation). Depth 2, the thesis's, always runs: the "
                  "gain share is against it")
      ->delimiter(',')
      ->check(CLI::Range(3, kMaxPlanDepth));
  exp->add_option("--oracle-held", o.oracle_held,
                  "the exact oracle planning each action held for this many steps, each a row (comma-separated, "
                  "1..4; default 4, as far ahead as depth 4; 0: none)")
      ->delimiter(',')
      ->check(CLI::Range(0, kMaxPlanDepth));
  exp->add_option("--memory-points", o.safety.memory_points,
                  "the governor's obstacle memory: points kept at most, 0 = off (safety.memory_points)")
      ->capture_default_str()
      ->check(CLI::Range(0, ObstacleMemory::kCapacity));
  exp->add_option("--memory-timeout-s", o.safety.memory_timeout_s,
                  "seconds a remembered point is kept (safety.memory_timeout_s)")
      ->capture_default_str()
      ->check(CLI::Range(0.0F, 600.0F));
  exp->add_option("--memory-side-margin-m", o.safety.memory_side_margin_m,
                  "how far beside the body's path a point limits driving (safety.memory_side_margin_m)")
      ->capture_default_str()
      ->check(CLI::Range(0.0F, 1.0F));
  exp->add_option("--memory-turn-margin-m", o.safety.memory_turn_margin_m,
                  "how far short of a point a turn on the spot stops (safety.memory_turn_margin_m)")
      ->capture_default_str()
      ->check(CLI::Range(0.0F, 1.0F));
  exp->add_option("--memory-drift-share", o.safety.memory_drift_share,
                  "share of the motion since a point was placed that it may have drifted; a sonar clears it only "
                  "with all of that inside its cone (safety.memory_drift_share)")
      ->capture_default_str()
      ->check(CLI::Range(0.0F, 1.0F));
  exp->add_option("--back-over-trail-s", o.safety.back_over_trail_s,
                  "backing only over ground driven within this long, 0 = anywhere (safety.back_over_trail_s)")
      ->capture_default_str()
      ->check(CLI::Range(0.0F, 600.0F));
  exp->add_option("--back-evidence-s", o.safety.back_evidence_s,
                  "backing only over ground a sonar measured free or the body covered within this long, 0 = off "
                  "(safety.back_evidence_s)")
      ->capture_default_str()
      ->check(CLI::Range(0.0F, 600.0F));
  exp->add_option("--escape-trail-s", o.safety.escape_trail_s,
                  "backing over ground driven within this long stays allowed when the sides and the memory forbid "
                  "it, 0 = no escape (safety.escape_trail_s)")
      ->capture_default_str()
      ->check(CLI::Range(0.0F, 600.0F));
  exp->add_option("--escape-after-s", o.safety.escape_after_s,
                  "blocked this long, the step backs out over that ground by itself, 0 = never "
                  "(safety.escape_after_s)")
      ->capture_default_str()
      ->check(CLI::Range(0.0F, 600.0F));
  exp->add_flag("--no-stall-detection", o.no_stall_detection,
                "the governor without its stall detector (safety.stall_detection = false)");
  exp->add_flag("--ground-ages-standing", o.safety.ground_ages_standing,
                "the governor's free-space grid and driven trail age by the clock, standing too, as before "
                "2026-12-25 (safety.ground_ages_standing = true)");
  add_setting_options(exp, o.settings, true);
  exp->add_flag("--envelope", o.envelope,
                "each seed's tracks and sonars drawn from the envelope's ranges (worlds/README.md), overriding "
                "the sonar's and the tracks' settings, the world file's and the flags'");
  return exp;
}

CLI::App* add_survey_subcommand(CLI::App& app, Options& o) {
  CLI::App* sur =
      app.add_subcommand("survey", "what a world allows: each goal's reward at standing poses, no-echo share");
  sur->add_option("WORLD", o.world, "world file")->required();
  sur->add_option("--poses", o.poses, "random free standing poses")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  sur->add_option("--seed", o.survey_seed, "seed of the poses and the untrained robot")->capture_default_str();
  add_setting_options(sur, o.settings, false);
  sur->add_option("--out", o.out, "also write the figures as JSON to this file");
  return sur;
}

}  // namespace corvid::sim
