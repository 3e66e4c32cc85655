#include "corvid/model_file.hpp"

#include "corvid/file_io.hpp"

#include <array>
#include <cstring>
#include <stdexcept>

namespace corvid {
namespace {

constexpr char kMagic[8] = {'C', 'V', 'D', 'M', 'O', 'D', 'E', 'L'};

constexpr std::uint32_t weight_count(std::uint32_t hidden, const InputLayout& layout) {
  return model_weight_count(hidden, static_cast<std::uint32_t>(layout.input_size()));
}

// Visits the active weights in file order; the same walk writes and reads.
template <typename Model, typename Visit>
void for_each_weight(Model& model, Visit&& visit) {
  const int h = model.hidden();
  const int inputs = model.input_size();
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < inputs; ++c) visit(model.input_weights()(r, c));
  for (int r = 0; r < h; ++r) visit(model.hidden_bias()(r));
  for (int r = 0; r < kOutputSize; ++r)
    for (int c = 0; c < h; ++c) visit(model.output_weights()(r, c));
  for (int r = 0; r < kOutputSize; ++r) visit(model.output_bias()(r));
}

}  // namespace

std::vector<std::uint8_t> serialize_model(const ForwardEnsemble& ensemble, const ModelMetadata& metadata) {
  if (ensemble.empty()) throw std::invalid_argument("serialize_model: an ensemble without members");
  const auto hidden = static_cast<std::uint32_t>(ensemble.hidden());
  const auto members = static_cast<std::uint32_t>(ensemble.size());
  const InputLayout layout = ensemble.layout();
  const bool thesis = layout.thesis();
  const bool single = members == 1 && thesis;
  const std::uint32_t weights = weight_count(hidden, layout);
  std::vector<std::uint8_t> out;
  out.reserve(model_file_bytes(hidden, members, layout));
  // push_back rather than insert: GCC 12's -Wstringop-overflow misfires on
  // inserting into a freshly reserved vector.
  for (char c : kMagic) out.push_back(static_cast<std::uint8_t>(c));
  put_u32(out, single ? kModelFormatVersion : thesis ? kEnsembleModelFormatVersion : kLayoutModelFormatVersion);
  put_u32(out, static_cast<std::uint32_t>(layout.input_size()));
  put_u32(out, kOutputSize);
  put_u32(out, hidden);
  put_u64(out, metadata.sample_count);
  put_f32(out, metadata.validation_direction_accuracy);
  put_u64(out, static_cast<std::uint64_t>(metadata.created_unix_s));
  if (single) {
    put_u32(out, weights);
    for_each_weight(ensemble.member(0), [&](float w) { put_f32(out, w); });
  } else {
    put_u32(out, members);
    if (!thesis) {
      put_u32(out, layout.change_inputs ? kChangeInputsFlag : 0U);
      put_u32(out, static_cast<std::uint32_t>(layout.frames));
    }
    for (int k = 0; k < ensemble.size(); ++k) {
      put_u32(out, hidden);
      put_u32(out, weights);
      for_each_weight(ensemble.member(k), [&](float w) { put_f32(out, w); });
    }
  }
  put_u32(out, crc32_of(out.data(), out.size()));
  return out;
}

std::vector<std::uint8_t> serialize_model(const ForwardModel& model, const ModelMetadata& metadata) {
  return serialize_model(ForwardEnsemble(model), metadata);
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
  if (version != kModelFormatVersion && version != kEnsembleModelFormatVersion &&
      version != kLayoutModelFormatVersion) {
    return fail("format version " + std::to_string(version) + ", this build reads versions " +
                std::to_string(kModelFormatVersion) + " to " + std::to_string(kLayoutModelFormatVersion));
  }
  // Versions 1 and 2 are the thesis's layout; version 3 says which.
  const bool layered = version == kLayoutModelFormatVersion;
  const std::size_t header = layered ? kLayoutModelHeaderSize : kModelHeaderSize;
  if (size < header + 4) {
    return fail("truncated (" + std::to_string(size) + " bytes, the header alone is " + std::to_string(header) + ")");
  }
  InputLayout layout;
  if (layered) {
    const std::uint32_t flags = get_u32(data + 48);
    const std::uint32_t frames = get_u32(data + 52);
    layout.change_inputs = (flags & kChangeInputsFlag) != 0U;
    layout.frames = static_cast<int>(frames);
    if ((flags & ~kChangeInputsFlag) != 0U || !layout.valid()) {
      return fail("unknown input layout (flags " + std::to_string(flags) + ", " + std::to_string(frames) +
                  " frames of history; this build reads the change inputs, flag 1, and 2 or 3 frames)");
    }
  }
  const auto inputs = static_cast<std::uint32_t>(layout.input_size());
  // The shape before the layout that depends on it: a model trained for
  // other sensors or a bigger network is refused for what it is (a model
  // sent from a workstation), not as a corrupt file.
  if (get_u32(data + 12) != inputs || get_u32(data + 16) != static_cast<std::uint32_t>(kOutputSize)) {
    return fail("network shape " + std::to_string(get_u32(data + 12)) + "->" + std::to_string(get_u32(data + 16)) +
                " does not match this build's " + std::to_string(inputs) + "->" + std::to_string(kOutputSize) +
                (layered ? " for its input layout" : ""));
  }
  const std::uint32_t hidden = get_u32(data + 20);
  if (hidden < static_cast<std::uint32_t>(kMinHidden) || hidden > static_cast<std::uint32_t>(kMaxHidden)) {
    return fail(std::to_string(hidden) + " hidden units, this build runs " + std::to_string(kMinHidden) + " to " +
                std::to_string(kMaxHidden));
  }
  const std::uint32_t weights = weight_count(hidden, layout);
  // Version 1 is one member without a member header; versions 2 and 3 count them.
  const bool single = version == kModelFormatVersion;
  const std::uint32_t members = single ? 1U : get_u32(data + 44);
  if (single && get_u32(data + 44) != weights) {
    // Checked before the size so that a flipped bit here cannot make us
    // compute an absurd expected length.
    return fail("corrupt header (hidden units " + std::to_string(hidden) + ", weights " +
                std::to_string(get_u32(data + 44)) + ")");
  }
  if (members < 1 || members > static_cast<std::uint32_t>(kMaxEnsemble)) {
    return fail(std::to_string(members) + " ensemble members, this build runs 1 to " + std::to_string(kMaxEnsemble));
  }
  auto member_name = [&](std::uint32_t k) { return "member " + std::to_string(k + 1) + ": "; };
  // The length follows each member's own header, so that a file whose
  // members differ in size is named for that below, not as a wrong length.
  std::array<std::uint32_t, kMaxEnsemble> member_hidden{};
  std::size_t expected = header + 4U;
  if (single) {
    member_hidden[0] = hidden;
    expected += 4U * std::size_t{weights};
  } else {
    for (std::uint32_t k = 0; k < members; ++k) {
      const std::size_t at = expected - 4U;
      if (size < at + 8U + 4U) {
        return fail("truncated (" + std::to_string(size) + " bytes, " + member_name(k) + "its header is missing)");
      }
      const std::uint32_t h = get_u32(data + at);
      if (h < static_cast<std::uint32_t>(kMinHidden) || h > static_cast<std::uint32_t>(kMaxHidden)) {
        return fail(member_name(k) + std::to_string(h) + " hidden units, this build runs " +
                    std::to_string(kMinHidden) + " to " + std::to_string(kMaxHidden));
      }
      if (get_u32(data + at + 4) != weight_count(h, layout)) {
        return fail(member_name(k) + "corrupt member header (hidden units " + std::to_string(h) + ", weights " +
                    std::to_string(get_u32(data + at + 4)) + ")");
      }
      member_hidden[k] = h;
      expected += 8U + 4U * std::size_t{weight_count(h, layout)};
    }
  }
  if (size != expected) {
    return fail((size < expected ? "truncated (" : "trailing data (") + std::to_string(size) + " bytes, expected " +
                std::to_string(expected) + ")");
  }
  const std::uint32_t stored_crc = get_u32(data + expected - 4);
  if (crc32_of(data, expected - 4) != stored_crc) {
    return fail("checksum mismatch: the file is corrupt");
  }
  // The CRC held, so this is what its writer meant: another program's
  // ensemble of several sizes, which the planner's split pass cannot run.
  for (std::uint32_t k = 0; k < members; ++k) {
    if (member_hidden[k] != hidden) {
      return fail(member_name(k) + std::to_string(member_hidden[k]) + " hidden units where the header says " +
                  std::to_string(hidden) + ": an ensemble's members share one hidden size");
    }
  }

  SavedModel saved;
  saved.metadata.sample_count = get_u64(data + 24);
  saved.metadata.validation_direction_accuracy = get_f32(data + 32);
  saved.metadata.created_unix_s = static_cast<std::int64_t>(get_u64(data + 36));
  const std::uint8_t* p = data + header;
  for (std::uint32_t k = 0; k < members; ++k) {
    if (!single) p += 8;  // the member header, checked above
    ForwardModel model(static_cast<int>(hidden), layout);
    for_each_weight(model, [&](float& w) {
      w = get_f32(p);
      p += 4;
    });
    if (!model.finite())
      return fail((single ? std::string() : member_name(k)) + "weights are not finite (NaN or infinity)");
    saved.ensemble.add(model);
  }
  return saved;
}

Status save_model(const std::string& path, const ForwardEnsemble& ensemble, const ModelMetadata& metadata) {
  if (ensemble.empty()) return Error{"model file " + path + ": refusing to save an ensemble without members"};
  for (int k = 0; k < ensemble.size(); ++k) {
    if (!ensemble.member(k).finite()) {
      return Error{"model file " + path + ": refusing to save a model with non-finite weights"};
    }
  }
  auto written = atomic_write_file(path, serialize_model(ensemble, metadata));
  if (!written) return Error{"model file " + path + ": " + written.error()};
  return success();
}

Status save_model(const std::string& path, const ForwardModel& model, const ModelMetadata& metadata) {
  return save_model(path, ForwardEnsemble(model), metadata);
}

Result<SavedModel> load_model(const std::string& path) {
  // Generous bound: a 16-unit model is 2 KB, eight of them 16 KB; anything
  // huge is not ours.
  auto bytes = read_whole_file(path, 1U << 20U);
  if (!bytes) return Error{"model file " + path + ": " + bytes.error()};
  return parse_model(bytes->data(), bytes->size(), path);
}

}  // namespace corvid
