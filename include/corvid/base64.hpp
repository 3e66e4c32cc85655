// Base64 (RFC 4648, with padding): a model file travels inside one line of
// the control socket's JSON protocol.
#pragma once

#include "corvid/result.hpp"

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace corvid {

std::string base64_encode(const std::uint8_t* data, std::size_t size);
// Refuses anything but the standard alphabet with correct padding.
Result<std::vector<std::uint8_t>> base64_decode(std::string_view text);

}  // namespace corvid
