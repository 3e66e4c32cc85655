#include "corvid/encoding.hpp"

namespace corvid {

ModelInput encode_input(const Frame& previous, const Frame& last, MotorState candidate) {
  ModelInput input;
  encode_input_into(previous, last, candidate, input);
  return input;
}

LayoutInput encode_input(const Frame& oldest, const Frame& previous, const Frame& last, MotorState candidate,
                         const InputLayout& layout) {
  LayoutInput input(layout.input_size());
  encode_input_into(previous, last, candidate, input.head<kInputSize>());
  if (layout.change_inputs) {
    input.segment<kChangeInputs>(kChangeOffset) = encode_change(previous.distances_m, last.distances_m);
  }
  if (layout.oldest_frame()) detail::encode_frame(oldest, input.segment<kFrameInputs>(layout.oldest_offset()));
  return input;
}

LayoutInput encode_input(const Frame& previous, const Frame& last, MotorState candidate, const InputLayout& layout) {
  return encode_input(previous, previous, last, candidate, layout);
}

ModelOutput encode_target(const Distances& last_m, const Distances& next_m) {
  return ((next_m - last_m) / kOutputChangeScale_m).cwiseMax(-1.0F).cwiseMin(1.0F);
}

Distances decode_prediction(const Distances& last_m, const ModelOutput& output) {
  return (last_m + output * kOutputChangeScale_m).cwiseMax(kMinPredicted_m).cwiseMin(kMaxPredicted_m);
}

const char* to_string(SensorStatus status) {
  switch (status) {
    case SensorStatus::ok: return "ok";
    case SensorStatus::no_echo: return "no_echo";
    case SensorStatus::below_minimum: return "below_minimum";
    case SensorStatus::bus_error: return "bus_error";
    case SensorStatus::stale: return "stale";
    case SensorStatus::failed: return "failed";
    case SensorStatus::stuck: return "stuck";
    case SensorStatus::suspect: return "suspect";
  }
  return "unknown";
}

}  // namespace corvid
