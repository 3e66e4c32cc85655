// Vocabulary of the thesis: a frame is one 0.3 s time step's sensorimotor
// state, S(t) (eight sonar distances) together with M(t) (two motor values).
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>

namespace corvid {

inline constexpr int kSensorCount = 8;
// Two frames of history [forward, turn, d0/3 .. d7/3] plus the candidate
// [forward, turn] (thesis 5.4.1).
inline constexpr int kFrameInputs = 2 + kSensorCount;
inline constexpr int kInputSize = 2 * kFrameInputs + 2;
inline constexpr int kOutputSize = kSensorCount;
// Beyond the thesis (issue 23): the per-sonar change S(t) - S(t-1) in the
// output's units, after the thesis's 22 inputs; and a third frame of
// history, S(t-2) and M(t-2), after those.
inline constexpr int kChangeInputs = kSensorCount;
inline constexpr int kChangeOffset = kInputSize;
inline constexpr int kThesisHistoryFrames = 2;
inline constexpr int kMaxHistoryFrames = 3;
inline constexpr int kMaxInputSize = kInputSize + kChangeInputs + kFrameInputs;

// Which inputs a forward model reads. Layouts nest: each one's inputs
// begin with the thesis's 22 in the thesis's order, then the change
// inputs, then the oldest frame, each part present or not. A set of pairs
// encoded for a richer layout serves a thinner one through its rows
// (Dataset::rows_for); where the thinner one reads a prefix, the first rows.
struct InputLayout {
  bool change_inputs = false;         // kChangeInputs more, at kChangeOffset
  int frames = kThesisHistoryFrames;  // frames of history: 2, or 3 with the oldest at oldest_offset()
  constexpr bool oldest_frame() const { return frames == kMaxHistoryFrames; }
  constexpr int oldest_offset() const { return kInputSize + (change_inputs ? kChangeInputs : 0); }
  constexpr int input_size() const { return oldest_offset() + (oldest_frame() ? kFrameInputs : 0); }
  constexpr bool valid() const { return frames == kThesisHistoryFrames || frames == kMaxHistoryFrames; }
  constexpr bool thesis() const { return !change_inputs && frames == kThesisHistoryFrames; }
  // Whether pairs encoded for this layout carry every input of `thinner`.
  constexpr bool covers(const InputLayout& thinner) const {
    return (change_inputs || !thinner.change_inputs) && frames >= thinner.frames;
  }
  constexpr bool operator==(const InputLayout& o) const {
    return change_inputs == o.change_inputs && frames == o.frames;
  }
  constexpr bool operator!=(const InputLayout& o) const { return !(*this == o); }
};

using Distances = Eigen::Matrix<float, kSensorCount, 1>;
// The thesis layout's inputs, and any layout's (sized at run time, never
// on the heap).
using ModelInput = Eigen::Matrix<float, kInputSize, 1>;
using LayoutInput = Eigen::Matrix<float, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxInputSize, 1>;
using ModelOutput = Eigen::Matrix<float, kOutputSize, 1>;

// Sensor indices, clockwise seen from above (original implementation).
inline constexpr int kFrontRight = 0;
inline constexpr int kFrontLeft = 7;
inline constexpr std::array<int, 4> kFrontBackSensors{0, 7, 3, 4};
inline constexpr std::array<int, 4> kSideSensors{1, 2, 5, 6};

// Health of one sonar reading. Only `ok` carries a distance that may be
// trusted; the safety governor treats everything else as an obstacle.
enum class SensorStatus : std::uint8_t {
  ok = 0,
  no_echo = 1,        // nothing within range: reported as the maximum range
  below_minimum = 2,  // echo inside the transducer's ringing time
  bus_error = 3,
  stale = 4,   // no new reading this step
  failed = 5,  // too many consecutive failures, being re-probed
  stuck = 6,   // the same reading for many steps while the robot moved
  // The forward model's residuals on this sonar stay far outside their
  // usual size (fault_detection.hpp): an offset, a frozen value, swapped
  // wires. Treated like failed.
  suspect = 7,
};

// What the governor and its obstacle memory take as an echo off something
// at the reading's distance: a below-minimum reading is something very
// close (its distance is the minimum range), an obstacle like a valid one.
constexpr bool carries_distance(SensorStatus s) {
  return s == SensorStatus::ok || s == SensorStatus::below_minimum;
}
inline constexpr SensorStatus kLastSensorStatus = SensorStatus::suspect;

const char* to_string(SensorStatus status);

// The robot's own motor state: unitless, full speed = 1 (thesis 5.4).
// Positive turn turns right.
struct MotorState {
  float forward = 0.0F;
  float turn = 0.0F;
};

struct Frame {
  std::int64_t timestamp_ms = 0;
  MotorState motors;
  Distances distances_m = Distances::Constant(6.0F);
  std::array<SensorStatus, kSensorCount> status{};

  bool valid(int sensor) const { return status[static_cast<std::size_t>(sensor)] == SensorStatus::ok; }
};

}  // namespace corvid
