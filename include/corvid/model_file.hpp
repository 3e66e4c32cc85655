// The forward model on disk: a versioned little-endian binary file with a
// CRC-32 over everything before it. A file that is truncated, bit-flipped,
// of another format or version is refused whole, never half-loaded.
//
// Layout (version 1), all little-endian:
//   0  char[8] magic "CVDMODEL"
//   8  u32     format version
//  12  u32     input size (22)     16  u32 output size (8)
//  20  u32     hidden units H      24  u64 training sample count
//  32  f32     validation direction accuracy (0..1; NaN = not measured)
//  36  u64     creation time, seconds since the Unix epoch
//  44  u32     number of weights W = H*22 + H + 8*H + 8
//  48  f32[W]  input weights (row by row), hidden biases, output weights
//              (row by row), output biases
//  48+4W u32   CRC-32 of bytes [0, 48+4W)
#pragma once

#include "corvid/forward_model.hpp"
#include "corvid/result.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace corvid {

inline constexpr std::uint32_t kModelFormatVersion = 1;
inline constexpr std::size_t kModelHeaderSize = 48;

struct ModelMetadata {
  std::uint64_t sample_count = 0;
  float validation_direction_accuracy = 0.0F;
  std::int64_t created_unix_s = 0;
};

struct SavedModel {
  ForwardModel model;
  ModelMetadata metadata;
};

std::vector<std::uint8_t> serialize_model(const ForwardModel& model, const ModelMetadata& metadata);
// `name` (usually the path) is put in front of every error message.
Result<SavedModel> parse_model(const std::uint8_t* data, std::size_t size, const std::string& name);

Status save_model(const std::string& path, const ForwardModel& model, const ModelMetadata& metadata);
Result<SavedModel> load_model(const std::string& path);

}  // namespace corvid
