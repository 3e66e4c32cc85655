// `corvid-sim render WORLD [--out FILE.png] [--survey]`: the command line
// around render.cpp. The PNG carries no text, so what each panel shows and
// its reward range are printed.
#include "corvid/sim/render.hpp"

#include <CLI/CLI.hpp>

#include <cmath>
#include <iomanip>
#include <iostream>
#include <limits>

namespace corvid::sim {

CLI::App* add_render_subcommand(CLI::App& app, RenderOptions& options) {
  auto* sub = app.add_subcommand("render", "draw a world and its start poses as a PNG; --survey adds reward heat maps");
  sub->add_option("WORLD", options.world, "world file")->required();
  sub->add_option("--out", options.out, "PNG to write (default: the world's name .png)");
  sub->add_flag("--survey", options.survey, "add a heat map of each goal's reward over the free space");
  sub->add_option("--teach", options.teach,
                  "X,Y,DEG: teach a place there (the noiseless readings where the robot stands, turned every 30 "
                  "degrees, and 5 cm around) and add its reward map to the survey, with the share of the room that "
                  "sounds like home")
      ->delimiter(',')
      ->expected(3);
  sub->add_option("--cell", options.cell_m, "survey cell size, metres")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 1.0));
  sub->add_option("--pixels-per-m", options.pixels_per_m, "scale")->capture_default_str()->check(CLI::Range(10, 1000));
  return sub;
}

int run_render(const RenderOptions& options) {
  auto world = load_world(options.world);
  if (!world) {
    std::cerr << "corvid-sim render: " << world.error() << "\n";
    return 1;
  }
  const std::string out = options.out.empty() ? world->name + ".png" : options.out;
  // 16 headings: every 22.5 degrees, finer than the 40-degree sonar cone.
  std::optional<Pose> home;
  std::optional<TaughtGoal> taught;
  if (options.teach.size() == 3) {
    home = Pose{options.teach[0], options.teach[1], options.teach[2] * 3.14159265358979323846 / 180.0};
    taught = teach_noiseless(*world, *home);
    if (taught->examples() == 0) {
      std::cerr << "corvid-sim render: --teach " << home->x << "," << home->y << ": the robot does not fit there\n";
      return 1;
    }
  }
  const bool survey_on = options.survey || taught;
  const RewardSurvey survey =
      survey_on ? survey_rewards(*world, options.cell_m, 16, taught ? &*taught : nullptr) : RewardSurvey{};
  const Image image = render_world(*world, survey_on ? &survey : nullptr, options.pixels_per_m, home);
  if (const Status written = write_png(image, out); !written) {
    std::cerr << "corvid-sim render: " << written.error() << "\n";
    return 1;
  }
  std::cout << "wrote " << out << " (" << image.width << " x " << image.height << "): " << world->name
            << ", walls black, obstacles and outside grey, start poses red";
  for (const auto& [name, pose] : world->starts) {
    std::cout << "\n  start " << name << " at " << pose.x << ", " << pose.y << " m, "
              << std::lround(pose.heading * 180.0 / 3.14159265358979323846) << " deg";
  }
  std::cout << "\n";
  if (!survey_on) return 0;
  std::cout << std::fixed << std::setprecision(2);
  for (Goal goal : kAllGoals) {
    float lo = std::numeric_limits<float>::max(), hi = std::numeric_limits<float>::lowest();
    for (float v : survey.best[static_cast<std::size_t>(goal)]) {
      if (std::isnan(v)) continue;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    std::cout << "  panel " << 2 + static_cast<int>(goal) << ": " << to_string(goal)
              << ", best reward over 16 headings, " << lo << " (dark) to " << hi << " (yellow)\n";
  }
  if (taught) {
    float lo = std::numeric_limits<float>::max();
    for (float v : survey.taught) lo = std::isnan(v) ? lo : std::min(lo, v);
    const Aliasing a = taught_aliasing(survey, *world, *home);
    std::cout << "  panel " << 2 + kGoalCount << ": the place taught at " << home->x << ", " << home->y << " m ("
              << taught->examples() << " examples), best reward over 16 headings, " << lo
              << " (dark) to 0 (yellow); home circled, 0.3 m\n"
              << "  aliasing: " << std::setprecision(1) << 100.0 * a.share << " % of the " << a.cells
              << " cells farther than 0.5 m from home score at least the 0.3 m ring's median (" << std::setprecision(3)
              << a.ring_reward << ")\n"
              << std::setprecision(2);
  }
  std::cout << "  light grey in the room: the robot's footprint does not fit there\n";
  return 0;
}

}  // namespace corvid::sim
