// Crash-safe file primitives shared by corvid's own file formats.
#pragma once

#include "corvid/result.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace corvid {

// Replaces `path` so that a reader (or the next boot after a power cut)
// sees either the old contents or the new, never a mix: write a temporary
// file beside it, fsync it, rename it over `path`, fsync the directory.
Status atomic_write_file(const std::string& path, const std::vector<std::uint8_t>& bytes);

// rename(2), then fsync(2) of the directory (both are in `to`'s, as
// rename(2) cannot cross file systems): until then a power cut may undo the
// rename. Errors carry both paths and errno text.
Status durable_rename(const std::string& from, const std::string& to);

// Reads a whole file of at most `max_bytes`; errors carry path and errno text.
Result<std::vector<std::uint8_t>> read_whole_file(const std::string& path, std::size_t max_bytes);

// "<what>: <strerror(errno)>" for the current errno.
std::string errno_text(const std::string& what);

// Little-endian field access: the model file and the experience log are the
// same bytes on the x86 workstation and the ARM robot.
void put_u32(std::vector<std::uint8_t>& out, std::uint32_t value);
void put_u64(std::vector<std::uint8_t>& out, std::uint64_t value);
void put_f32(std::vector<std::uint8_t>& out, float value);
// In-place stores, for fixed-size records built without allocating.
void store_u32(std::uint8_t* p, std::uint32_t value);
void store_u64(std::uint8_t* p, std::uint64_t value);
void store_f32(std::uint8_t* p, float value);
std::uint32_t get_u32(const std::uint8_t* p);
std::uint64_t get_u64(const std::uint8_t* p);
float get_f32(const std::uint8_t* p);

// CRC-32 (IEEE 802.3, zlib's) of a byte range.
std::uint32_t crc32_of(const std::uint8_t* data, std::size_t size);

}  // namespace corvid
