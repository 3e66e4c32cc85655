// `corvid-sim render`: a world drawn as a PNG, its start poses, and with a
// survey, each goal's reward over the places the robot fits.
#pragma once

#include "corvid/result.hpp"
#include "corvid/reward.hpp"
#include "corvid/sim/world.hpp"
#include "corvid/taught_goal.hpp"

#include <optional>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace corvid::sim {

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // rows top to bottom, 3 bytes a pixel
  Image(int w, int h) : width(w), height(h), rgb(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3U, 255) {}
  void set(int x, int y, std::array<std::uint8_t, 3> colour);
};

// 8-bit RGB, unfiltered rows, zlib-compressed: what every viewer reads.
Status write_png(const Image& image, const std::string& path);

// Each goal's reward on a grid over the world's bounding box, the best over
// `headings` evenly spaced headings (a robot that can turn on the spot gets
// that much there), from the noiseless sonar model; NaN where the robot's
// footprint does not fit.
struct RewardSurvey {
  double cell_m = 0.05;
  int columns = 0, rows = 0;  // row 0 at world.min.y
  std::array<std::vector<float>, kGoalCount> best;
  std::vector<float> taught;  // a taught goal's, when one was given
  float at(Goal goal, int column, int row) const {
    return best[static_cast<std::size_t>(goal)][static_cast<std::size_t>(row * columns + column)];
  }
};
RewardSurvey survey_rewards(const World& world, double cell_m, int headings, const TaughtGoal* taught = nullptr);

// A place taught from the noiseless sonar model at teaching_poses(home).
TaughtGoal teach_noiseless(const World& world, const Pose& home);

// Where a taught goal aliases: the share of the cells the robot fits in,
// farther than 0.5 m from home, whose best reward is at least the median of
// the ring 0.25-0.35 m from home (where "home within 0.3 m" ends). A
// robot there may well think it is home.
struct Aliasing {
  double ring_reward = 0.0;
  double share = 0.0;
  int cells = 0;
};
Aliasing taught_aliasing(const RewardSurvey& survey, const World& world, const Pose& home);

// The world panel, then one heat-map panel per goal when `survey` is given
// (and the taught goal's last, home marked).
Image render_world(const World& world, const RewardSurvey* survey, int pixels_per_m,
                   const std::optional<Pose>& home = std::nullopt);

struct RenderOptions {
  std::string world;
  std::string out;  // default: <world name>.png
  bool survey = false;
  // "X,Y,DEG": teach a place there and add its reward map to the survey.
  std::vector<double> teach;
  double cell_m = 0.05;
  int pixels_per_m = 120;
};
CLI::App* add_render_subcommand(CLI::App& app, RenderOptions& options);
int run_render(const RenderOptions& options);

}  // namespace corvid::sim
