// The taught goals' file (taught-goals.bin): a file that parses is exactly
// what saving its goals writes (nothing else gets past the checks), every
// example in range; everything else is refused with a message.
#include "corvid/taught_goals_file.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto goals = corvid::parse_taught_goals(data, size, "fuzz.bin");
  if (!goals) {
    if (goals.error().empty()) std::abort();
    return 0;
  }
  for (int g = 0; g < goals->size(); ++g) {
    const corvid::TaughtGoal& goal = goals->at(g);
    if (goal.examples() < 1 || corvid::TaughtGoal::name_error(goal.name()) != nullptr) std::abort();
    // The reward of an example's own readings is the best there is: 0.
    if (goal.reward(goal.example(0).mean_m) != 0.0F) std::abort();
  }
  const auto bytes = corvid::serialize_taught_goals(*goals);
  if (bytes.size() != size || std::memcmp(bytes.data(), data, size) != 0) std::abort();
  return 0;
}
