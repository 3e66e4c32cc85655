#include "corvid/taught_goals_file.hpp"

#include "corvid/file_io.hpp"

#include <sys/stat.h>
#include <algorithm>
#include <cerrno>
#include <cstring>

namespace corvid {

namespace {

constexpr char kMagic[8] = {'C', 'V', 'D', 'G', 'O', 'A', 'L', 'S'};

}  // namespace

std::vector<std::uint8_t> serialize_taught_goals(const TaughtGoals& goals) {
  std::vector<std::uint8_t> out;
  out.reserve(kMaxTaughtGoalsFileBytes);
  for (char c : kMagic) out.push_back(static_cast<std::uint8_t>(c));
  put_u32(out, kTaughtGoalsFormatVersion);
  put_u32(out, static_cast<std::uint32_t>(goals.size()));
  for (int g = 0; g < goals.size(); ++g) {
    const TaughtGoal& goal = goals.at(g);
    const std::string_view name = goal.name();
    for (std::size_t i = 0; i < kTaughtGoalNameBytes; ++i) {
      out.push_back(i < name.size() ? static_cast<std::uint8_t>(name[i]) : std::uint8_t{0});
    }
    put_u32(out, static_cast<std::uint32_t>(goal.examples()));
    for (int k = 0; k < goal.examples(); ++k) {
      const TaughtExample& e = goal.example(k);
      put_u32(out, static_cast<std::uint32_t>(e.frames));
      for (int i = 0; i < kSensorCount; ++i) put_f32(out, e.mean_m(i));
      for (int i = 0; i < kSensorCount; ++i) put_f32(out, e.spread_m(i));
    }
  }
  put_u32(out, crc32_of(out.data(), out.size()));
  return out;
}

Result<TaughtGoals> parse_taught_goals(const std::uint8_t* data, std::size_t size, const std::string& name) {
  auto fail = [&](const std::string& what) { return Error{"taught goals file " + name + ": " + what}; };
  if (size < 16 + 4) return fail("truncated (" + std::to_string(size) + " bytes)");
  if (std::memcmp(data, kMagic, sizeof kMagic) != 0) return fail("not a corvid taught goals file (bad magic)");
  if (crc32_of(data, size - 4) != get_u32(data + size - 4)) return fail("checksum mismatch (torn or corrupt)");
  const std::uint32_t version = get_u32(data + 8);
  if (version != kTaughtGoalsFormatVersion) {
    return fail("format version " + std::to_string(version) + ", this build reads " +
                std::to_string(kTaughtGoalsFormatVersion));
  }
  const std::uint32_t count = get_u32(data + 12);
  if (count > static_cast<std::uint32_t>(kMaxTaughtGoals)) {
    return fail(std::to_string(count) + " goals, at most " + std::to_string(kMaxTaughtGoals));
  }
  TaughtGoals goals;
  std::size_t at = 16;
  const std::size_t end = size - 4;
  for (std::uint32_t g = 0; g < count; ++g) {
    if (end - at < kTaughtGoalNameBytes + 4) return fail("truncated in goal " + std::to_string(g));
    const char* raw = reinterpret_cast<const char*>(data + at);
    const std::size_t length = ::strnlen(raw, kTaughtGoalNameBytes);
    const std::string goal_name(raw, length);
    for (std::size_t i = length; i < kTaughtGoalNameBytes; ++i) {
      if (data[at + i] != 0) return fail("goal " + std::to_string(g) + "'s name is not NUL-padded");
    }
    if (length == kTaughtGoalNameBytes) return fail("goal " + std::to_string(g) + "'s name has no end");
    if (goals.find(goal_name) != nullptr) return fail("goal " + goal_name + " twice");
    auto goal = goals.find_or_add(goal_name);
    if (!goal) return fail("goal " + std::to_string(g) + ": " + goal.error());
    at += kTaughtGoalNameBytes;
    const std::uint32_t examples = get_u32(data + at);
    at += 4;
    if (examples == 0 || examples > static_cast<std::uint32_t>(kMaxTaughtExamples)) {
      return fail("goal " + goal_name + " has " + std::to_string(examples) + " examples (1.." +
                  std::to_string(kMaxTaughtExamples) + ")");
    }
    if ((end - at) / kTaughtExampleBytes < examples) return fail("truncated in goal " + goal_name);
    for (std::uint32_t k = 0; k < examples; ++k) {
      TaughtExample e;
      // corvidd teaches a few frames at a time; a count past 2^30 is not
      // one it wrote (read as int it would turn negative).
      const std::uint32_t frames = get_u32(data + at);
      if (frames > (1U << 30U)) {
        return fail("goal " + goal_name + ": an example of " + std::to_string(frames) + " frames (at most 2^30)");
      }
      e.frames = static_cast<int>(frames);
      for (int i = 0; i < kSensorCount; ++i) e.mean_m(i) = get_f32(data + at + 4 + 4 * static_cast<std::size_t>(i));
      for (int i = 0; i < kSensorCount; ++i) e.spread_m(i) = get_f32(data + at + 36 + 4 * static_cast<std::size_t>(i));
      at += kTaughtExampleBytes;
      if (auto added = (*goal)->add(e); !added) return fail("goal " + goal_name + ": " + added.error());
    }
  }
  if (at != end) return fail(std::to_string(end - at) + " bytes past the last goal");
  return goals;
}

Status save_taught_goals(const std::string& path, const TaughtGoals& goals) {
  return atomic_write_file(path, serialize_taught_goals(goals));
}

Result<TaughtGoals> load_taught_goals(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 && errno == ENOENT) return TaughtGoals{};
  auto bytes = read_whole_file(path, kMaxTaughtGoalsFileBytes);
  if (!bytes) return Error{bytes.error()};
  return parse_taught_goals(bytes->data(), bytes->size(), path);
}

}  // namespace corvid
