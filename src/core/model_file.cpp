#include "corvid/model_file.hpp"

#include "corvid/file_io.hpp"

#include <cstring>

namespace corvid {
namespace {

constexpr char kMagic[8] = {'C', 'V', 'D', 'M', 'O', 'D', 'E', 'L'};

std::uint32_t weight_count(std::uint32_t hidden) {
  return hidden * kInputSize + hidden + kOutputSize * hidden + kOutputSize;
}

// Visits the active weights in file order; the same walk writes and reads.
template <typename Model, typename Visit>
void for_each_weight(Model& model, Visit&& visit) {
  const int h = model.hidden();
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < kInputSize; ++c) visit(model.input_weights()(r, c));
  for (int r = 0; r < h; ++r) visit(model.hidden_bias()(r));
  for (int r = 0; r < kOutputSize; ++r)
    for (int c = 0; c < h; ++c) visit(model.output_weights()(r, c));
  for (int r = 0; r < kOutputSize; ++r) visit(model.output_bias()(r));
}

}  // namespace

std::vector<std::uint8_t> serialize_model(const ForwardModel& model, const ModelMetadata& metadata) {
  const auto hidden = static_cast<std::uint32_t>(model.hidden());
  std::vector<std::uint8_t> out;
  out.reserve(kModelHeaderSize + 4U * weight_count(hidden) + 4U);
  // push_back rather than insert: GCC 12's -Wstringop-overflow misfires on
  // inserting into a freshly reserved vector.
  for (char c : kMagic) out.push_back(static_cast<std::uint8_t>(c));
  put_u32(out, kModelFormatVersion);
  put_u32(out, kInputSize);
  put_u32(out, kOutputSize);
  put_u32(out, hidden);
  put_u64(out, metadata.sample_count);
  put_f32(out, metadata.validation_direction_accuracy);
  put_u64(out, static_cast<std::uint64_t>(metadata.created_unix_s));
  put_u32(out, weight_count(hidden));
  for_each_weight(model, [&](float w) { put_f32(out, w); });
  put_u32(out, crc32_of(out.data(), out.size()));
  return out;
}

Result<SavedModel> parse_model(const std::uint8_t* data, std::size_t size, const std::string& name) {
  auto fail = [&](const std::string& what) { return Error{"model file " + name + ": " + what}; };
  if (size < sizeof kMagic || std::memcmp(data, kMagic, sizeof kMagic) != 0) {
    return fail(size < sizeof kMagic ? "truncated (" + std::to_string(size) + " bytes)"
                                     : "not a corvid model file (bad magic)");
  }
  if (size < kModelHeaderSize + 4) {
    return fail("truncated (" + std::to_string(size) + " bytes, the header alone is " +
                std::to_string(kModelHeaderSize) + ")");
  }
  const std::uint32_t version = get_u32(data + 8);
  if (version != kModelFormatVersion) {
    return fail("format version " + std::to_string(version) + ", this build reads version " +
                std::to_string(kModelFormatVersion));
  }
  // The shape before the layout that depends on it: a model trained for
  // other sensors or a bigger network is refused for what it is (a model
  // sent from a workstation), not as a corrupt file.
  if (get_u32(data + 12) != static_cast<std::uint32_t>(kInputSize) ||
      get_u32(data + 16) != static_cast<std::uint32_t>(kOutputSize)) {
    return fail("network shape " + std::to_string(get_u32(data + 12)) + "->" + std::to_string(get_u32(data + 16)) +
                " does not match this build's " + std::to_string(kInputSize) + "->" + std::to_string(kOutputSize));
  }
  const std::uint32_t hidden = get_u32(data + 20);
  if (hidden < static_cast<std::uint32_t>(kMinHidden) || hidden > static_cast<std::uint32_t>(kMaxHidden)) {
    return fail(std::to_string(hidden) + " hidden units, this build runs " + std::to_string(kMinHidden) + " to " +
                std::to_string(kMaxHidden));
  }
  const std::uint32_t count = get_u32(data + 44);
  if (count != weight_count(hidden)) {
    // Checked before the size so that a flipped bit here cannot make us
    // compute an absurd expected length.
    return fail("corrupt header (hidden units " + std::to_string(hidden) + ", weights " + std::to_string(count) + ")");
  }
  const std::size_t expected = kModelHeaderSize + 4U * count + 4U;
  if (size != expected) {
    return fail((size < expected ? "truncated (" : "trailing data (") + std::to_string(size) + " bytes, expected " +
                std::to_string(expected) + ")");
  }
  const std::uint32_t stored_crc = get_u32(data + expected - 4);
  if (crc32_of(data, expected - 4) != stored_crc) {
    return fail("checksum mismatch: the file is corrupt");
  }

  SavedModel saved{ForwardModel(static_cast<int>(hidden)), ModelMetadata{}};
  saved.metadata.sample_count = get_u64(data + 24);
  saved.metadata.validation_direction_accuracy = get_f32(data + 32);
  saved.metadata.created_unix_s = static_cast<std::int64_t>(get_u64(data + 36));
  const std::uint8_t* p = data + kModelHeaderSize;
  for_each_weight(saved.model, [&](float& w) {
    w = get_f32(p);
    p += 4;
  });
  if (!saved.model.finite()) {
    return fail("weights are not finite (NaN or infinity)");
  }
  return saved;
}

Status save_model(const std::string& path, const ForwardModel& model, const ModelMetadata& metadata) {
  if (!model.finite()) {
    return Error{"model file " + path + ": refusing to save a model with non-finite weights"};
  }
  auto written = atomic_write_file(path, serialize_model(model, metadata));
  if (!written) return Error{"model file " + path + ": " + written.error()};
  return success();
}

Result<SavedModel> load_model(const std::string& path) {
  // Generous bound: a 16-unit model is 2 KB; anything huge is not ours.
  auto bytes = read_whole_file(path, 1U << 20U);
  if (!bytes) return Error{"model file " + path + ": " + bytes.error()};
  return parse_model(bytes->data(), bytes->size(), path);
}

}  // namespace corvid
