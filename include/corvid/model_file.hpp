// The forward model on disk: a versioned little-endian binary file with a
// CRC-32 over everything before it. A file that is truncated, bit-flipped,
// of another format or version is refused whole, never half-loaded.
//
// Layout (version 1: one model), all little-endian:
//   0  char[8] magic "CVDMODEL"
//   8  u32     format version (1)
//  12  u32     input size (22)     16  u32 output size (8)
//  20  u32     hidden units H      24  u64 training sample count
//  32  f32     validation direction accuracy (0..1; NaN = not measured)
//  36  u64     creation time, seconds since the Unix epoch
//  44  u32     number of weights W = H*22 + H + 8*H + 8
//  48  f32[W]  input weights (row by row), hidden biases, output weights
//              (row by row), output biases
//  48+4W u32   CRC-32 of bytes [0, 48+4W)
//
// Layout (version 2: an ensemble of K members, beyond the thesis). The
// header is version 1's but for the version and offset 44; the metadata
// describes the ensemble as a whole:
//   0..43      as version 1, version 2, H the hidden units of every member
//  44  u32     member count K, 1..8 (kMaxEnsemble)
//  48  K times, one member after the other, member k at 48 + k*(8+4W):
//        u32     hidden units (must equal H: members share one size)
//        u32     number of weights W, as version 1
//        f32[W]  weights in version 1's order
//  48+K(8+4W) u32  CRC-32 of every byte before it (one CRC over all)
//
// Layout (version 3: any input layout, beyond the thesis, issue 23). The
// header records which inputs the members read (types.hpp, InputLayout):
//   0..47      as version 2, version 3, offset 12 the layout's input size I
//  48  u32     input flags: bit 0 = the change inputs; other bits 0
//  52  u32     frames of history: 2, or 3 with the oldest frame's 10 inputs
//              after the change inputs (types.hpp, InputLayout)
//  56  K times, as version 2's members, with W = H*I + H + 8*H + 8 and the
//              input weights row by row over I columns
//  56+K(8+4W) u32  CRC-32 of every byte before it
//
// The writer writes a model of the thesis's layout as version 1 (one
// member), byte for byte what corvid 0.1 wrote, so that an older corvidd
// and every tool still read it, or version 2 (K >= 2); only another layout
// gets version 3. The reader takes all three.
#pragma once

#include "corvid/ensemble.hpp"
#include "corvid/forward_model.hpp"
#include "corvid/result.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace corvid {

inline constexpr std::uint32_t kModelFormatVersion = 1;          // one model
inline constexpr std::uint32_t kEnsembleModelFormatVersion = 2;  // K >= 2 members
inline constexpr std::uint32_t kLayoutModelFormatVersion = 3;    // any input layout
inline constexpr std::size_t kModelHeaderSize = 48;
inline constexpr std::size_t kLayoutModelHeaderSize = 56;
inline constexpr std::uint32_t kChangeInputsFlag = 1U;

// The layout above as arithmetic, so that whatever must hold a model file
// (the control socket's request line) is sized from it.
constexpr std::uint32_t model_weight_count(std::uint32_t hidden, std::uint32_t inputs = kInputSize) {
  return hidden * inputs + hidden + kOutputSize * hidden + kOutputSize;
}
constexpr std::size_t model_file_bytes(std::uint32_t hidden, std::uint32_t members, const InputLayout& layout = {}) {
  const auto inputs = static_cast<std::uint32_t>(layout.input_size());
  const std::size_t weights = 4U * std::size_t{model_weight_count(hidden, inputs)};
  if (!layout.thesis()) return kLayoutModelHeaderSize + members * (8U + weights) + 4U;
  return kModelHeaderSize + (members == 1 ? weights : members * (8U + weights)) + 4U;
}
// The largest file this build loads: learning.hidden_sizes and
// learning.ensemble_members at the top of their ranges in the key table,
// with the richest layout.
inline constexpr std::size_t kMaxModelFileBytes =
    model_file_bytes(static_cast<std::uint32_t>(kMaxHidden), static_cast<std::uint32_t>(kMaxEnsemble),
                     InputLayout{true, kMaxHistoryFrames});

struct ModelMetadata {
  std::uint64_t sample_count = 0;
  float validation_direction_accuracy = 0.0F;
  std::int64_t created_unix_s = 0;
};

struct SavedModel {
  ForwardEnsemble ensemble;  // one member from a version 1 file
  ModelMetadata metadata;
};

// Version 1 for one member, version 2 for more, version 3 for a layout
// other than the thesis's. An empty ensemble is the caller's error
// (std::invalid_argument).
std::vector<std::uint8_t> serialize_model(const ForwardEnsemble& ensemble, const ModelMetadata& metadata);
std::vector<std::uint8_t> serialize_model(const ForwardModel& model, const ModelMetadata& metadata);
// `name` (usually the path) is put in front of every error message.
Result<SavedModel> parse_model(const std::uint8_t* data, std::size_t size, const std::string& name);

Status save_model(const std::string& path, const ForwardEnsemble& ensemble, const ModelMetadata& metadata);
Status save_model(const std::string& path, const ForwardModel& model, const ModelMetadata& metadata);
Result<SavedModel> load_model(const std::string& path);

}  // namespace corvid
