// Base64 (RFC 4648, with padding): a model file travels inside one line of
// the control socket's JSON protocol.
#pragma once

#include "corvid/result.hpp"

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace corvid {

// Four characters for every three bytes or part of three.
constexpr std::size_t base64_encoded_size(std::size_t bytes) {
  return (bytes + 2U) / 3U * 4U;
}

std::string base64_encode(const std::uint8_t* data, std::size_t size);
// Refuses anything but the standard alphabet with correct padding.
Result<std::vector<std::uint8_t>> base64_decode(std::string_view text);

}  // namespace corvid
