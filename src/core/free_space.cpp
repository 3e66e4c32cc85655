#include "corvid/free_space.hpp"

#include "corvid/backing.hpp"
#include "corvid/body.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace corvid {
namespace {

constexpr float kPi = 3.14159265F;
constexpr float kDegree = kPi / 180.0F;
constexpr float kHalfLength_m = static_cast<float>(kBodyLength_m) / 2.0F;
constexpr float kHalfWidth_m = static_cast<float>(kBodyWidth_m) / 2.0F;
constexpr float kUnknown = -std::numeric_limits<float>::infinity();
constexpr float kCentre_m = FreeSpace::kCells * FreeSpace::kCell_m / 2.0F;
// The robot may wander this far off the grid's centre before it is shifted.
constexpr float kRecentre_m = 0.4F;
// Half a cell's diagonal: a cell whose centre lies this far inside a region
// lies inside it whole.
const float kHalfDiagonal_m = FreeSpace::kCell_m * std::sqrt(0.5F);
// The footprint is taken backing::kLead_m short at either end, and the
// back path judged from backing::kSideIn_m in from either side, as the
// driven trail's are.
using backing::kLead_m;
using backing::kSideIn_m;
// The back path is sampled at this spacing, across and along, so that no
// cell it crosses is missed.
constexpr float kSample_m = FreeSpace::kCell_m / 2.0F;
// The clock is taken back by this much once it reaches twice it: float
// seconds keep 0.2 ms of resolution up to there.
constexpr float kRebase_s = 3600.0F;

}  // namespace

void FreeSpace::reset() {
  seen_s_.fill(kUnknown);
  x_m_ = y_m_ = kCentre_m;
  cos_h_ = 1.0F;
  sin_h_ = 0.0F;
  now_s_ = 0.0F;
  active_ = false;
}

void FreeSpace::to_grid(float x_m, float y_m, float& gx, float& gy) const {
  gx = x_m_ + cos_h_ * x_m - sin_h_ * y_m;
  gy = y_m_ + sin_h_ * x_m + cos_h_ * y_m;
}

float FreeSpace::seen(float gx, float gy) const {
  const int i = static_cast<int>(std::floor(gx / kCell_m)), j = static_cast<int>(std::floor(gy / kCell_m));
  if (i < 0 || j < 0 || i >= kCells || j >= kCells) return kUnknown;
  return seen_s_[static_cast<std::size_t>(j * kCells + i)];
}

void FreeSpace::recentre() {
  const int di = static_cast<int>(std::lround((x_m_ - kCentre_m) / kCell_m));
  const int dj = static_cast<int>(std::lround((y_m_ - kCentre_m) / kCell_m));
  if (std::abs(x_m_ - kCentre_m) <= kRecentre_m && std::abs(y_m_ - kCentre_m) <= kRecentre_m) return;
  // Cell (i, j) takes what (i + di, j + dj) held; the order of the walk
  // reads every source before it is overwritten.
  const int i0 = di >= 0 ? 0 : kCells - 1, i_step = di >= 0 ? 1 : -1;
  const int j0 = dj >= 0 ? 0 : kCells - 1, j_step = dj >= 0 ? 1 : -1;
  for (int j = j0; j >= 0 && j < kCells; j += j_step) {
    for (int i = i0; i >= 0 && i < kCells; i += i_step) {
      const int si = i + di, sj = j + dj;
      cell(i, j) = si >= 0 && sj >= 0 && si < kCells && sj < kCells ? cell(si, sj) : kUnknown;
    }
  }
  x_m_ -= static_cast<float>(di) * kCell_m;
  y_m_ -= static_cast<float>(dj) * kCell_m;
}

void FreeSpace::mark_footprint() {
  // A cell whose centre the body covers: the back path is judged 2 cm in
  // from either side (kSideIn_m), where such cells hold it.
  const float a = kHalfLength_m - kLead_m, b = kHalfWidth_m;
  const float reach = std::hypot(kHalfLength_m, kHalfWidth_m);
  const int i_lo = std::max(0, static_cast<int>((x_m_ - reach) / kCell_m));
  const int i_hi = std::min(kCells - 1, static_cast<int>((x_m_ + reach) / kCell_m));
  const int j_lo = std::max(0, static_cast<int>((y_m_ - reach) / kCell_m));
  const int j_hi = std::min(kCells - 1, static_cast<int>((y_m_ + reach) / kCell_m));
  for (int j = j_lo; j <= j_hi; ++j) {
    for (int i = i_lo; i <= i_hi; ++i) {
      const float dx = (static_cast<float>(i) + 0.5F) * kCell_m - x_m_;
      const float dy = (static_cast<float>(j) + 0.5F) * kCell_m - y_m_;
      // Into the robot's frame.
      const float u = cos_h_ * dx + sin_h_ * dy, v = -sin_h_ * dx + cos_h_ * dy;
      if (std::abs(u) <= a && std::abs(v) <= b) cell(i, j) = now_s_;
    }
  }
}

namespace {

// Narrows [lo, hi] to where a * dx >= c (a half-plane across a row). An
// edge nearly along the row is left to the exact test: c / a would carry
// that test's rounding, magnified.
void narrow(float a, float c, float& lo, float& hi) {
  constexpr float kFlat = 1e-3F;
  if (a > kFlat) {
    lo = std::max(lo, c / a);
  } else if (a < -kFlat) {
    hi = std::min(hi, c / a);
  }
}

}  // namespace

// Visits the cells whose centres lie in sonar `sonar`'s cone between
// `near_m` and `far_m` from it, `inset_m` inside both edges.
template <typename Visit>
void for_cone_cells(float sx, float sy, float axis_cos, float axis_sin, float near_m, float far_m, float inset_m,
                    Visit&& visit) {
  const float half = static_cast<float>(kSonarCone_deg) * kDegree / 2.0F;
  const float ch = std::cos(half), sh = std::sin(half);
  // The edges' directions and the wedge's bounding box.
  const float lx = axis_cos * ch - axis_sin * sh, ly = axis_sin * ch + axis_cos * sh;
  const float rx = axis_cos * ch + axis_sin * sh, ry = axis_sin * ch - axis_cos * sh;
  const float xs[4] = {sx, sx + far_m * lx, sx + far_m * rx, sx + far_m * axis_cos};
  const float ys[4] = {sy, sy + far_m * ly, sy + far_m * ry, sy + far_m * axis_sin};
  const float pad = FreeSpace::kCell_m;
  const int i_lo = std::max(0, static_cast<int>((*std::min_element(xs, xs + 4) - pad) / FreeSpace::kCell_m));
  const int i_hi =
      std::min(FreeSpace::kCells - 1, static_cast<int>((*std::max_element(xs, xs + 4) + pad) / FreeSpace::kCell_m));
  const int j_lo = std::max(0, static_cast<int>((*std::min_element(ys, ys + 4) - pad) / FreeSpace::kCell_m));
  const int j_hi =
      std::min(FreeSpace::kCells - 1, static_cast<int>((*std::max_element(ys, ys + 4) + pad) / FreeSpace::kCell_m));
  for (int j = j_lo; j <= j_hi; ++j) {
    const float dy = (static_cast<float>(j) + 0.5F) * FreeSpace::kCell_m - sy;
    // Only the row's cells that can pass the tests below: the far circle
    // and the two edges bound dx, and a cell of slack each side leaves the
    // tests to decide, so the cells marked are those a scan of the whole
    // box marks (bench/README.md, "What the collisions come from": 10 %
    // of the governor's step).
    const float chord2 = far_m * far_m - dy * dy;
    if (chord2 < 0.0F) continue;
    float dx_lo = -std::sqrt(chord2), dx_hi = -dx_lo;
    narrow(ly, inset_m + lx * dy, dx_lo, dx_hi);
    narrow(-ry, inset_m - rx * dy, dx_lo, dx_hi);
    if (dx_lo > dx_hi) continue;
    const int row_lo = std::max(i_lo, static_cast<int>(std::floor((sx + dx_lo) / FreeSpace::kCell_m)) - 1);
    const int row_hi = std::min(i_hi, static_cast<int>(std::floor((sx + dx_hi) / FreeSpace::kCell_m)) + 1);
    for (int i = row_lo; i <= row_hi; ++i) {
      const float dx = (static_cast<float>(i) + 0.5F) * FreeSpace::kCell_m - sx;
      const float d2 = dx * dx + dy * dy;
      if (d2 > far_m * far_m || d2 < near_m * near_m) continue;
      if (ly * dx - lx * dy < inset_m || rx * dy - ry * dx < inset_m) continue;
      if (dx * axis_cos + dy * axis_sin <= 0.0F) continue;
      visit(i, j);
    }
  }
}

void FreeSpace::mark_cone(int sonar, float free_m) {
  const SonarPlacement& p = kSonarPlacements[static_cast<std::size_t>(sonar)];
  float sx = 0.0F, sy = 0.0F;
  to_grid(static_cast<float>(p.x_m), static_cast<float>(p.y_m), sx, sy);
  const float axis = static_cast<float>(p.axis_deg) * kDegree;
  const float ac = std::cos(axis), as = std::sin(axis);
  // The whole cell nearer than free_m: its centre a half diagonal nearer.
  for_cone_cells(sx, sy, cos_h_ * ac - sin_h_ * as, sin_h_ * ac + cos_h_ * as, 0.0F, free_m - kHalfDiagonal_m,
                 kHalfDiagonal_m, [this](int i, int j) { cell(i, j) = now_s_; });
}

void FreeSpace::mark_echo(int sonar, float range_m, bool from_body) {
  const SonarPlacement& p = kSonarPlacements[static_cast<std::size_t>(sonar)];
  float sx = 0.0F, sy = 0.0F;
  to_grid(static_cast<float>(p.x_m), static_cast<float>(p.y_m), sx, sy);
  const float axis = static_cast<float>(p.axis_deg) * kDegree;
  const float ac = std::cos(axis), as = std::sin(axis);
  // Somewhere on the arc, edges included: any cell the arc touches.
  const float near_m = from_body ? 0.0F : std::max(0.0F, range_m - kHeardPast_m - kHalfDiagonal_m);
  for_cone_cells(sx, sy, cos_h_ * ac - sin_h_ * as, sin_h_ * ac + cos_h_ * as, near_m, range_m + kHalfDiagonal_m,
                 -kHalfDiagonal_m, [this](int i, int j) { cell(i, j) = kUnknown; });
}

void FreeSpace::update(const Frame& frame, MotorState commanded, float dt_s, const SafetyParams& params) {
  if (!params.enabled || params.back_evidence_s <= 0.0F) {
    if (active_) reset();
    return;
  }
  active_ = true;
  if (!std::isfinite(dt_s) || !std::isfinite(commanded.forward) || !std::isfinite(commanded.turn)) {
    // No motion to reckon with: nothing known stays where it was.
    reset();
    active_ = true;
    return;
  }
  now_s_ += ground_age_s(commanded, dt_s, params);
  if (now_s_ >= 2.0F * kRebase_s) {
    now_s_ -= kRebase_s;
    for (float& t : seen_s_) t -= kRebase_s;
  }
  const FrameMotion motion(commanded, dt_s, params);
  x_m_ += motion.advance_m * cos_h_;
  y_m_ += motion.advance_m * sin_h_;
  // A right turn (positive) turns the heading clockwise.
  const float c = cos_h_ * motion.c + sin_h_ * motion.s, s = sin_h_ * motion.c - cos_h_ * motion.s;
  const float norm = std::hypot(c, s);
  cos_h_ = c / norm;
  sin_h_ = s / norm;
  recentre();

  mark_footprint();
  for (int i = 0; i < kSensorCount; ++i) {
    const auto slot = static_cast<std::size_t>(i);
    if (frame.status[slot] != SensorStatus::ok || frame.distances_m(i) < params.inside_minimum_answer_m) continue;
    const float free_m = std::min(frame.distances_m(i) - kHeardPast_m, kReach_m);
    if (free_m > kHalfDiagonal_m) mark_cone(i, free_m);
  }
  // An echo outweighs another sonar's free: what one cone heard, another
  // may have missed at a grazing angle.
  for (int i = 0; i < kSensorCount; ++i) {
    const auto slot = static_cast<std::size_t>(i);
    if (!carries_distance(frame.status[slot])) continue;
    const bool too_close =
        frame.status[slot] == SensorStatus::below_minimum || frame.distances_m(i) < params.inside_minimum_answer_m;
    if (too_close) {
      // Something anywhere from the body's edge out to the reading: the
      // whole near cone is unknown.
      mark_echo(i, std::max(frame.distances_m(i), params.inside_minimum_answer_m), true);
    } else if (frame.distances_m(i) <= kReach_m + kHeardPast_m) {
      mark_echo(i, frame.distances_m(i), false);
    }
  }
}

void FreeSpace::undo(float advance_m, float over_s) {
  if (!active_) return;
  x_m_ -= advance_m * cos_h_;
  y_m_ -= advance_m * sin_h_;
  const float since = now_s_ - over_s;
  for (float& t : seen_s_) {
    if (t >= since) t = kUnknown;
  }
  mark_footprint();
}

float FreeSpace::behind_free_m(const SafetyParams& params) const {
  const float since = now_s_ - params.back_evidence_s;
  const float stopping_m = params.full_speed_mps * params.turn_lookahead_s;
  const float half_m = kHalfWidth_m - kSideIn_m;
  const int across = static_cast<int>(std::ceil(2.0F * half_m / kSample_m));
  for (float depth = 0.0F; depth < stopping_m; depth += kSample_m) {
    const float x = -kHalfLength_m - depth - kSample_m / 2.0F;
    for (int k = 0; k <= across; ++k) {
      const float y = -half_m + 2.0F * half_m * static_cast<float>(k) / static_cast<float>(across);
      float gx = 0.0F, gy = 0.0F;
      to_grid(x, y, gx, gy);
      // The sample stands for the band from depth to depth + kSample_m;
      // half of it is all a rotated grid's cell edge can be trusted for.
      if (!(seen(gx, gy) >= since)) return std::max(0.0F, depth - kSample_m / 2.0F);
    }
  }
  return stopping_m;
}

float FreeSpace::back_limit(const SafetyParams& params) const {
  if (!params.enabled || params.back_evidence_s <= 0.0F) return 1.0F;
  return backing::keeping_on(behind_free_m(params), params);
}

int FreeSpace::free_cells(float within_s) const {
  const float since = now_s_ - within_s;
  return static_cast<int>(std::count_if(seen_s_.begin(), seen_s_.end(), [since](float t) { return t >= since; }));
}

}  // namespace corvid
