// Encoding of sensorimotor states for the forward model (thesis 5.4.1 and the
// original implementation): distances normalised to [0, 1] over 0-3 m, motor
// values as they are, and the target as the distance change in 10 cm units.
#pragma once

#include "corvid/types.hpp"

namespace corvid {

inline constexpr float kInputDistanceScale_m = 3.0F;
inline constexpr float kOutputChangeScale_m = 0.10F;
inline constexpr float kMinPredicted_m = 0.10F;
inline constexpr float kMaxPredicted_m = 6.00F;

// The 22 inputs from the last two frames and a candidate next motor state.
ModelInput encode_input(const Frame& previous, const Frame& last, MotorState candidate);
// A layout's inputs: the 22, then what the layout adds. `oldest` is the
// frame before `previous`, read by a layout with three frames; the
// two-frame form gives such a layout `previous` again (a run's first pair).
LayoutInput encode_input(const Frame& oldest, const Frame& previous, const Frame& last, MotorState candidate,
                         const InputLayout& layout);
LayoutInput encode_input(const Frame& previous, const Frame& last, MotorState candidate, const InputLayout& layout);

// The thesis's 22, written into a caller's column (for batches built
// without copies); a layout's change inputs go in with encode_change_into.
template <typename Column>
void encode_input_into(const Frame& previous, const Frame& last, MotorState candidate, Column&& out);

// The 8 training targets: change from `last` to `next`, x10, clamped to [-1, 1].
ModelOutput encode_target(const Distances& last_m, const Distances& next_m);

// The change inputs: S(t) - S(t-1) in the targets' units (x10, clamped),
// where a 1 cm step is 0.1 rather than the 0.003 that two frames over 3 m
// show the network.
inline ModelOutput encode_change(const Distances& previous_m, const Distances& last_m) {
  return encode_target(previous_m, last_m);
}

// Predicted distances from the last distances and a model output.
Distances decode_prediction(const Distances& last_m, const ModelOutput& output);

// --- implementation of the template ---
namespace detail {
template <typename Segment>
void encode_frame(const Frame& frame, Segment&& out) {
  out(0) = frame.motors.forward;
  out(1) = frame.motors.turn;
  out.template tail<kSensorCount>() =
      (frame.distances_m.array() / kInputDistanceScale_m).cwiseMax(0.0F).cwiseMin(1.0F).matrix();
}
}  // namespace detail

template <typename Column>
void encode_input_into(const Frame& previous, const Frame& last, MotorState candidate, Column&& out) {
  detail::encode_frame(previous, out.template segment<kFrameInputs>(0));
  detail::encode_frame(last, out.template segment<kFrameInputs>(kFrameInputs));
  out(2 * kFrameInputs) = candidate.forward;
  out(2 * kFrameInputs + 1) = candidate.turn;
}

}  // namespace corvid
