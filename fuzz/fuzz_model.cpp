// The model file loader: a file that loads is exactly what saving its model
// (one member or an ensemble) writes (nothing else gets past the checks), everything else is refused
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
  // Every member, and as many as the file says (one: version 1).
  if (saved->ensemble.empty()) std::abort();
  for (int m = 0; m < saved->ensemble.size(); ++m) {
    if (!saved->ensemble.member(m).finite()) std::abort();
  }
  const auto bytes = corvid::serialize_model(saved->ensemble, saved->metadata);
  if (bytes.size() != size || std::memcmp(bytes.data(), data, size) != 0) std::abort();
  return 0;
}
