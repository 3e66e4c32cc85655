#include "corvid/base64.hpp"

namespace corvid {
namespace {

constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

int value_of(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

}  // namespace

std::string base64_encode(const std::uint8_t* data, std::size_t size) {
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  for (std::size_t i = 0; i < size; i += 3) {
    const std::size_t left = size - i;
    const std::uint32_t b = (std::uint32_t{data[i]} << 16U) | (left > 1 ? std::uint32_t{data[i + 1]} << 8U : 0U) |
                            (left > 2 ? std::uint32_t{data[i + 2]} : 0U);
    out += kAlphabet[(b >> 18U) & 63U];
    out += kAlphabet[(b >> 12U) & 63U];
    out += left > 1 ? kAlphabet[(b >> 6U) & 63U] : '=';
    out += left > 2 ? kAlphabet[b & 63U] : '=';
  }
  return out;
}

Result<std::vector<std::uint8_t>> base64_decode(std::string_view text) {
  if (text.size() % 4 != 0) return Error{"base64 length " + std::to_string(text.size()) + " is not a multiple of 4"};
  std::vector<std::uint8_t> out;
  out.reserve(text.size() / 4 * 3);
  for (std::size_t i = 0; i < text.size(); i += 4) {
    const bool last = i + 4 == text.size();
    const int pad = last ? (text[i + 3] == '=' ? (text[i + 2] == '=' ? 2 : 1) : 0) : 0;
    std::uint32_t b = 0;
    for (std::size_t k = 0; k < 4; ++k) {
      const int v = k >= 4U - static_cast<std::size_t>(pad) ? 0 : value_of(text[i + k]);
      if (v < 0) return Error{"not base64 at character " + std::to_string(i + k)};
      b = (b << 6U) | static_cast<std::uint32_t>(v);
    }
    out.push_back(static_cast<std::uint8_t>(b >> 16U));
    if (pad < 2) out.push_back(static_cast<std::uint8_t>(b >> 8U));
    if (pad < 1) out.push_back(static_cast<std::uint8_t>(b));
  }
  return out;
}

}  // namespace corvid
