// The configuration loader: whatever is typed over SSH must come back as a
// configuration or a located error, never a crash. A configuration that
// loads must describe itself as one that loads again to the same values
// (the text itself differs where keys were defaulted: those are marked).
#include "config.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto config = corvid::parse_config(text, "fuzz.toml");
  if (!config) {
    if (config.error().empty()) std::abort();
    return 0;
  }
  const std::string described = corvid::describe(*config);
  auto again = corvid::parse_config(described, "fuzz.toml");
  if (!again || corvid::config_json(*again) != corvid::config_json(*config)) std::abort();
  return 0;
}
