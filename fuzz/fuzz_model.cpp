// The model file loader: a file that loads is exactly what saving its model
// writes (nothing else gets past the checks), everything else is refused
// with a message.
#include "corvid/model_file.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto saved = corvid::parse_model(data, size, "fuzz.bin");
  if (!saved) {
    if (saved.error().empty()) std::abort();
    return 0;
  }
  if (!saved->model.finite()) std::abort();
  const auto bytes = corvid::serialize_model(saved->model, saved->metadata);
  if (bytes.size() != size || std::memcmp(bytes.data(), data, size) != 0) std::abort();
  return 0;
}
