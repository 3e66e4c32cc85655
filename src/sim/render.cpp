// The drawing behind `corvid-sim render`: rooms as the simulator sees them,
// with the start poses, and each goal's reward as a heat map.
#include "corvid/sim/render.hpp"

#include "corvid/rng.hpp"
#include "corvid/sim/homing.hpp"
#include "corvid/sim/robot.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace corvid::sim {

namespace {

using Colour = std::array<std::uint8_t, 3>;
constexpr Colour kWall{20, 20, 20};
constexpr Colour kOutside{200, 200, 200};      // beyond the walls and inside obstacles
constexpr Colour kUnreachable{235, 235, 235};  // free, but the footprint does not fit
constexpr Colour kStart{200, 30, 30};
constexpr int kMarginPx = 12;
constexpr double kPi = 3.14159265358979323846;

// Viridis at five stops (matplotlib's values), interpolated: dark is low
// reward, yellow high, and it stays readable in grey.
Colour viridis(double t) {
  static constexpr std::array<std::array<double, 3>, 5> stops{
      {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}}};
  t = std::clamp(t, 0.0, 1.0) * 4.0;
  const auto i = std::min<std::size_t>(static_cast<std::size_t>(t), 3);
  const double f = t - static_cast<double>(i);
  Colour c{};
  for (std::size_t k = 0; k < 3; ++k) {
    c[k] = static_cast<std::uint8_t>(std::lround(stops[i][k] + f * (stops[i + 1][k] - stops[i][k])));
  }
  return c;
}

// World metres to one panel's pixels, north up.
struct Panel {
  const World& world;
  int left, pixels_per_m, height;
  int x(double wx) const { return left + kMarginPx + static_cast<int>(std::lround((wx - world.min.x) * pixels_per_m)); }
  int y(double wy) const {
    return height - 1 - kMarginPx - static_cast<int>(std::lround((wy - world.min.y) * pixels_per_m));
  }
  Vec2 at(int px, int py) const {
    return {world.min.x + (px - left - kMarginPx + 0.5) / pixels_per_m,
            world.min.y + (height - 1 - kMarginPx - py + 0.5) / pixels_per_m};
  }
};

void line(Image& image, int x0, int y0, int x1, int y1, Colour colour, int thickness) {
  const int steps = std::max({std::abs(x1 - x0), std::abs(y1 - y0), 1});
  for (int s = 0; s <= steps; ++s) {
    const int x = x0 + (x1 - x0) * s / steps, y = y0 + (y1 - y0) * s / steps;
    for (int dy = -thickness / 2; dy <= thickness / 2; ++dy)
      for (int dx = -thickness / 2; dx <= thickness / 2; ++dx) image.set(x + dx, y + dy, colour);
  }
}

void disc(Image& image, int cx, int cy, int radius, Colour colour) {
  for (int dy = -radius; dy <= radius; ++dy)
    for (int dx = -radius; dx <= radius; ++dx)
      if (dx * dx + dy * dy <= radius * radius) image.set(cx + dx, cy + dy, colour);
}

void draw_segments(Image& image, const Panel& p) {
  for (const Segment& s : p.world.segments) line(image, p.x(s.a.x), p.y(s.a.y), p.x(s.b.x), p.y(s.b.y), kWall, 3);
}

}  // namespace

RewardSurvey survey_rewards(const World& world, double cell_m, int headings, const TaughtGoal* taught) {
  RewardSurvey s;
  s.cell_m = cell_m;
  s.columns = static_cast<int>(std::ceil((world.max.x - world.min.x) / cell_m));
  s.rows = static_cast<int>(std::ceil((world.max.y - world.min.y) / cell_m));
  const auto cells = static_cast<std::size_t>(s.columns) * static_cast<std::size_t>(s.rows);
  for (auto& b : s.best) b.assign(cells, std::numeric_limits<float>::quiet_NaN());
  if (taught != nullptr) s.taught.assign(cells, std::numeric_limits<float>::quiet_NaN());
  const RobotParams body;
  const SonarParams sonar;
  SimRobot robot(world, body, sonar, 1);
  const RewardParams params;
  for (int row = 0; row < s.rows; ++row) {
    for (int column = 0; column < s.columns; ++column) {
      const double x = world.min.x + (column + 0.5) * cell_m, y = world.min.y + (row + 0.5) * cell_m;
      const auto cell = static_cast<std::size_t>(row * s.columns + column);
      for (int h = 0; h < headings; ++h) {
        if (!robot.set_pose({x, y, 2.0 * kPi * h / headings})) continue;
        Distances d;
        // No echo reads as the maximum range, as on the robot.
        for (int i = 0; i < kSensorCount; ++i) {
          d(i) = static_cast<float>(robot.true_range_m(i).value_or(sonar.max_range_m));
        }
        for (Goal goal : kAllGoals) {
          float& best = s.best[static_cast<std::size_t>(goal)][cell];
          const float r = reward(goal, d, params);
          if (std::isnan(best) || r > best) best = r;
        }
        if (taught != nullptr) {
          float& best = s.taught[cell];
          const float r = taught->reward(d);
          if (std::isnan(best) || r > best) best = r;
        }
      }
    }
  }
  return s;
}

TaughtGoal teach_noiseless(const World& world, const Pose& home) {
  SimRobot robot(world, RobotParams{}, SonarParams{}, 1);
  const SonarParams sonar;
  TaughtGoal goal("home");
  for (const Pose& pose : teaching_poses(home)) {
    if (!robot.set_pose(pose)) continue;
    Frame f;
    for (int i = 0; i < kSensorCount; ++i) {
      const auto range = robot.true_range_m(i);
      f.distances_m(i) = static_cast<float>(range.value_or(sonar.max_range_m));
      f.status[static_cast<std::size_t>(i)] = range ? SensorStatus::ok : SensorStatus::no_echo;
    }
    static_cast<void>(goal.teach(&f, 1));
  }
  return goal;
}

Aliasing taught_aliasing(const RewardSurvey& survey, const World& world, const Pose& home) {
  Aliasing a;
  std::vector<float> ring, far;
  for (int row = 0; row < survey.rows; ++row) {
    for (int column = 0; column < survey.columns; ++column) {
      const float v = survey.taught[static_cast<std::size_t>(row * survey.columns + column)];
      if (std::isnan(v)) continue;
      const double x = world.min.x + (column + 0.5) * survey.cell_m, y = world.min.y + (row + 0.5) * survey.cell_m;
      const double d = std::hypot(x - home.x, y - home.y);
      if (d >= 0.25 && d <= 0.35) ring.push_back(v);
      if (d > 0.5) far.push_back(v);
    }
  }
  if (ring.empty()) return a;
  std::nth_element(ring.begin(), ring.begin() + static_cast<std::ptrdiff_t>(ring.size() / 2), ring.end());
  a.ring_reward = static_cast<double>(ring[ring.size() / 2]);
  a.cells = static_cast<int>(far.size());
  const auto above =
      std::count_if(far.begin(), far.end(), [&](float v) { return static_cast<double>(v) >= a.ring_reward; });
  a.share = far.empty() ? 0.0 : static_cast<double>(above) / static_cast<double>(far.size());
  return a;
}

Image render_world(const World& world, const RewardSurvey* survey, int pixels_per_m, const std::optional<Pose>& home) {
  const int panel_w = static_cast<int>(std::ceil((world.max.x - world.min.x) * pixels_per_m)) + 2 * kMarginPx;
  const int panel_h = static_cast<int>(std::ceil((world.max.y - world.min.y) * pixels_per_m)) + 2 * kMarginPx;
  const bool taught = survey != nullptr && !survey->taught.empty();
  const int panels = survey != nullptr ? 1 + kGoalCount + (taught ? 1 : 0) : 1;
  Image image(panel_w * panels, panel_h);
  for (int n = 0; n < panels; ++n) {
    const Panel p{world, n * panel_w, pixels_per_m, panel_h};
    float lo = 0.0F, hi = 1.0F;
    const std::vector<float>* values = nullptr;
    if (n > 0) {
      values = n > kGoalCount ? &survey->taught : &survey->best[static_cast<std::size_t>(n - 1)];
      const auto& b = *values;
      lo = std::numeric_limits<float>::max();
      hi = std::numeric_limits<float>::lowest();
      for (float v : b) {
        if (std::isnan(v)) continue;
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
    for (int py = 0; py < panel_h; ++py) {
      for (int px = p.left; px < p.left + panel_w; ++px) {
        const Vec2 w = p.at(px, py);
        if (!world.free(w)) {
          image.set(px, py, kOutside);
          continue;
        }
        if (n == 0) continue;
        const int column = static_cast<int>(std::floor((w.x - world.min.x) / survey->cell_m));
        const int row = static_cast<int>(std::floor((w.y - world.min.y) / survey->cell_m));
        if (column < 0 || row < 0 || column >= survey->columns || row >= survey->rows) continue;
        const float v = (*values)[static_cast<std::size_t>(row * survey->columns + column)];
        image.set(px, py,
                  std::isnan(v) ? kUnreachable : viridis(hi > lo ? static_cast<double>((v - lo) / (hi - lo)) : 0.5));
      }
    }
    draw_segments(image, p);
    for (const auto& [name, pose] : world.starts) {
      const int x = p.x(pose.x), y = p.y(pose.y);
      disc(image, x, y, pixels_per_m / 20 + 2, kStart);
      line(image, x, y, p.x(pose.x + 0.25 * std::cos(pose.heading)), p.y(pose.y + 0.25 * std::sin(pose.heading)),
           kStart, 3);
    }
    if (n > kGoalCount && home) {
      const int x = p.x(home->x), y = p.y(home->y);
      const double r = 0.3 * pixels_per_m;  // "home within 0.3 m"
      for (int a = 0; a < 720; ++a) {
        const double t = kPi * a / 360.0;
        disc(image, x + static_cast<int>(std::lround(r * std::cos(t))),
             y + static_cast<int>(std::lround(r * std::sin(t))), 1, kStart);
      }
      line(image, x, y, p.x(home->x + 0.25 * std::cos(home->heading)), p.y(home->y + 0.25 * std::sin(home->heading)),
           kStart, 3);
    }
  }
  return image;
}

}  // namespace corvid::sim
