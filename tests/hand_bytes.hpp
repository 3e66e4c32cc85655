// Bytes written by hand for the file-format tests (test_file_formats.cpp,
// test_model_file_layout.cpp): little-endian fields, a CRC-32 computed bit
// by bit rather than by zlib as the library does, and model weights that
// each say where they sit, so that an order or offset error shows as a
// wrong value.
#pragma once

#include <cstdint>
#include <cstring>
#include <vector>

namespace corvid::test {

using Bytes = std::vector<std::uint8_t>;

// CRC-32 as in ISO-HDLC / zlib / PNG: reflected polynomial 0xEDB88320,
// initial value and final xor 0xFFFFFFFF.
inline std::uint32_t reference_crc32(const std::uint8_t* data, std::size_t size) {
  std::uint32_t crc = 0xFFFFFFFFU;
  for (std::size_t i = 0; i < size; ++i) {
    crc ^= data[i];
    for (int bit = 0; bit < 8; ++bit) crc = (crc >> 1U) ^ ((crc & 1U) != 0U ? 0xEDB88320U : 0U);
  }
  return crc ^ 0xFFFFFFFFU;
}

inline void u32(Bytes& b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
inline void u64(Bytes& b, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
// IEEE 754 binary32, little-endian.
inline void f32(Bytes& b, float v) {
  std::uint32_t bits = 0;
  std::memcpy(&bits, &v, 4);
  u32(b, bits);
}
inline void text(Bytes& b, const char* s) {
  for (; *s != '\0'; ++s) b.push_back(static_cast<std::uint8_t>(*s));
}
inline void crc_of_all(Bytes& b) {
  u32(b, reference_crc32(b.data(), b.size()));
}

// A model's weights: input-to-hidden, hidden biases, hidden-to-output,
// output biases.
inline float w1(int r, int c) {
  return static_cast<float>(r * 100 + c);
}
inline float b1(int r) {
  return static_cast<float>(1000 + r);
}
inline float w2(int r, int c) {
  return static_cast<float>(2000 + 10 * r + c);
}
inline float b2(int r) {
  return static_cast<float>(3000 + r);
}

}  // namespace corvid::test
