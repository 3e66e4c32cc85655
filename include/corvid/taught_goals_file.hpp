// The taught goals' file in corvidd's state directory (taught-goals.bin),
// little-endian:
//   0 char[8] "CVDGOALS"   8 u32 format version (1)   12 u32 goals (0..8)
//   each goal: char[32] name, NUL-padded; u32 examples (1..16); each
//     example: u32 frames, f32[8] mean readings (m), f32[8] spreads (m)
//   last: u32 CRC-32 of every byte before it
// Replaced whole (atomic_write_file): a power cut leaves the old goals or
// the new, never a mix.
#pragma once

#include "corvid/result.hpp"
#include "corvid/taught_goal.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace corvid {

inline constexpr std::uint32_t kTaughtGoalsFormatVersion = 1;
inline constexpr std::size_t kTaughtGoalNameBytes = kMaxTaughtNameLength + 1;
inline constexpr std::size_t kTaughtExampleBytes = 4 + 2 * 4 * kSensorCount;
inline constexpr std::size_t kMaxTaughtGoalsFileBytes =
    16 + kMaxTaughtGoals * (kTaughtGoalNameBytes + 4 + kMaxTaughtExamples * kTaughtExampleBytes) + 4;

std::vector<std::uint8_t> serialize_taught_goals(const TaughtGoals& goals);
// Refuses, with `name` and the reason, anything but a whole file of this
// format: magic, version, checksum, counts, names, readings in range.
Result<TaughtGoals> parse_taught_goals(const std::uint8_t* data, std::size_t size, const std::string& name);

Status save_taught_goals(const std::string& path, const TaughtGoals& goals);
// A file that does not exist is no goals taught yet.
Result<TaughtGoals> load_taught_goals(const std::string& path);

}  // namespace corvid
