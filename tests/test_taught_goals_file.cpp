// The taught goals' file (taught_goals_file.hpp) against bytes written by
// hand, and every corruption refused with the file left as it was.
#include "corvid/taught_goals_file.hpp"

#include "hand_bytes.hpp"
#include "test_support.hpp"

#include <catch2/catch.hpp>

#include <fstream>
#include <iterator>

using namespace corvid;
using namespace corvid::test;

namespace {

// "dock", one example of 3 frames: means 0.5, 0.6, ... 1.2 m, spreads
// 0.01 .. 0.08 m; then "door-2" with two examples, all 1.0 m, spreads 0.
Bytes hand_made_goals() {
  Bytes b;
  text(b, "CVDGOALS");              // 0 magic
  b.insert(b.end(), {1, 0, 0, 0});  // 8 format version 1
  b.insert(b.end(), {2, 0, 0, 0});  // 12 two goals
  text(b, "dock");                  // 16 name, NUL-padded to 32
  b.insert(b.end(), 28, 0);
  b.insert(b.end(), {1, 0, 0, 0});                                          // 48 one example
  b.insert(b.end(), {3, 0, 0, 0});                                          // 52 of 3 frames
  for (int i = 0; i < 8; ++i) f32(b, 0.5F + 0.1F * static_cast<float>(i));  // 56 means
  for (int i = 0; i < 8; ++i) f32(b, 0.01F * static_cast<float>(i + 1));    // 88 spreads
  text(b, "door-2");                                                        // 120
  b.insert(b.end(), 26, 0);
  b.insert(b.end(), {2, 0, 0, 0});  // 152 two examples
  for (int k = 0; k < 2; ++k) {
    b.insert(b.end(), {1, 0, 0, 0});
    for (int i = 0; i < 8; ++i) b.insert(b.end(), {0x00, 0x00, 0x80, 0x3f});  // 1.0
    b.insert(b.end(), 32, 0);                                                 // 0.0
  }
  REQUIRE(b.size() == 156 + 2 * 68);
  crc_of_all(b);  // CRC-32 of every byte before
  return b;
}

TaughtGoals the_goals() {
  TaughtGoals goals;
  TaughtExample dock;
  dock.frames = 3;
  for (int i = 0; i < 8; ++i) {
    dock.mean_m(i) = 0.5F + 0.1F * static_cast<float>(i);
    dock.spread_m(i) = 0.01F * static_cast<float>(i + 1);
  }
  REQUIRE((*goals.find_or_add("dock"))->add(dock));
  TaughtExample door;
  door.frames = 1;
  door.mean_m.setConstant(1.0F);
  TaughtGoal* second = *goals.find_or_add("door-2");
  REQUIRE(second->add(door));
  REQUIRE(second->add(door));
  return goals;
}

Bytes file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes((std::istreambuf_iterator<char>(in)), {});
}

}  // namespace

TEST_CASE("taught goals: written as the hand-made bytes, and read back from them") {
  CHECK(serialize_taught_goals(the_goals()) == hand_made_goals());
  const Bytes b = hand_made_goals();
  const auto parsed = parse_taught_goals(b.data(), b.size(), "hand");
  REQUIRE(parsed);
  REQUIRE(parsed->size() == 2);
  const TaughtGoal* dock = parsed->find("dock");
  REQUIRE(dock != nullptr);
  CHECK(dock->examples() == 1);
  CHECK(dock->example(0).frames == 3);
  CHECK(dock->example(0).mean_m(7) == 0.5F + 0.1F * 7.0F);
  CHECK(dock->example(0).spread_m(0) == 0.01F);
  CHECK(dock->reward(dock->example(0).mean_m) == 0.0F);
  CHECK(parsed->find("door-2")->examples() == 2);
  CHECK(parsed->find("kitchen") == nullptr);
  // An empty set is the header and the checksum.
  CHECK(serialize_taught_goals(TaughtGoals{}).size() == 20);
}

TEST_CASE("taught goals: every corruption is refused with its reason") {
  const Bytes good = hand_made_goals();
  auto refused = [](Bytes b, bool fix_crc) {
    if (fix_crc) {
      b.resize(b.size() - 4);
      crc_of_all(b);
    }
    const auto r = parse_taught_goals(b.data(), b.size(), "bad.bin");
    REQUIRE_FALSE(r);
    CHECK(r.error().rfind("taught goals file bad.bin: ", 0) == 0);
    return r.error();
  };
  Bytes b = good;
  b[0] = 'X';
  CHECK(refused(b, true).find("bad magic") != std::string::npos);
  b = good;
  b[60] ^= 0x01;  // a reading flipped, checksum not
  CHECK(refused(b, false).find("checksum") != std::string::npos);
  CHECK(refused(Bytes(good.begin(), good.begin() + 10), false).find("truncated") != std::string::npos);
  b = good;
  b[8] = 2;
  CHECK(refused(b, true).find("format version 2") != std::string::npos);
  b = good;
  b[12] = 9;
  CHECK(refused(b, true).find("9 goals") != std::string::npos);
  b = good;
  b[12] = 3;  // one goal more than the bytes hold
  CHECK(refused(b, true).find("truncated") != std::string::npos);
  b = good;
  b[48] = 0;
  CHECK(refused(b, true).find("0 examples") != std::string::npos);
  b = good;
  b[17] = 'O';  // "dOck": not a name
  CHECK(refused(b, true).find("goal 0") != std::string::npos);
  b = good;
  b[30] = 'x';  // a byte after the name's end
  CHECK(refused(b, true).find("NUL-padded") != std::string::npos);
  b = good;
  std::copy(good.begin() + 16, good.begin() + 48, b.begin() + 120);  // "dock" twice
  CHECK(refused(b, true).find("dock twice") != std::string::npos);
  b = good;
  b[59] = 0x41;  // dock's first mean 0.5 -> 8 m, past the cap
  CHECK(refused(b, true).find("[0, 2.5]") != std::string::npos);
  b = good;
  b[55] = 0x80;  // dock's example of 2^31 + 3 frames
  CHECK(refused(b, true).find("2147483651 frames") != std::string::npos);
  b = good;
  b.insert(b.end() - 4, {0, 0});
  CHECK(refused(b, true).find("2 bytes past") != std::string::npos);
}

TEST_CASE("taught goals on disk: none before the first, a save read back, a corrupt file refused and left") {
  const auto dir = scratch_dir("taught_goals_file");
  const std::string path = (dir / "taught-goals.bin").string();
  const auto none = load_taught_goals(path);
  REQUIRE(none);
  CHECK(none->size() == 0);
  REQUIRE(save_taught_goals(path, the_goals()));
  CHECK(file_bytes(path) == hand_made_goals());
  const auto back = load_taught_goals(path);
  REQUIRE(back);
  CHECK(back->size() == 2);
  Bytes torn = hand_made_goals();
  torn.resize(100);
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(torn.data()), static_cast<std::streamsize>(torn.size()));
  }
  const auto refused = load_taught_goals(path);
  REQUIRE_FALSE(refused);
  CHECK(refused.error().find("checksum") != std::string::npos);
  CHECK(file_bytes(path) == torn);
}

TEST_CASE("the set of taught goals: at most 8, names checked, forgotten in place") {
  TaughtGoals goals;
  CHECK_FALSE(goals.find_or_add("Bad Name"));
  for (int i = 0; i < kMaxTaughtGoals; ++i) REQUIRE(goals.find_or_add("g" + std::to_string(i)));
  const auto full = goals.find_or_add("one-more");
  REQUIRE_FALSE(full);
  CHECK(full.error().find("forget one first") != std::string::npos);
  REQUIRE(goals.find_or_add("g3"));  // an existing one is found, not added
  CHECK(goals.size() == kMaxTaughtGoals);
  CHECK(goals.forget("g3"));
  CHECK_FALSE(goals.forget("g3"));
  CHECK(goals.size() == kMaxTaughtGoals - 1);
  CHECK(goals.at(3).name() == "g4");
  CHECK(goals.find("g7") != nullptr);
  REQUIRE(goals.find_or_add("one-more"));
}
