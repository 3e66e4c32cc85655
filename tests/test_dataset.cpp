#include "corvid/dataset.hpp"

#include "corvid/encoding.hpp"
#include "test_support.hpp"

#include <catch2/catch.hpp>

using namespace corvid;
using corvid::test::record_at;

namespace {
Dataset build(const std::vector<std::int64_t>& timestamps, DatasetBuilder& builder) {
  int i = 0;
  for (std::int64_t t : timestamps) builder.add(record_at(t, i++));
  return builder.finish();
}
std::vector<std::int64_t> steady(std::int64_t start, int n, std::int64_t step = 300) {
  std::vector<std::int64_t> out;
  for (int i = 0; i < n; ++i) out.push_back(start + step * i);
  return out;
}
}  // namespace

TEST_CASE("one steady run of n frames gives n - 2 pairs") {
  DatasetBuilder builder;
  const Dataset d = build(steady(0, 12), builder);
  CHECK(d.size() == 10);
  CHECK(builder.report().runs == 1);
  CHECK(builder.report().pairs == 10);
  CHECK(builder.report().kept_frames() == 12);
}

TEST_CASE("a gap outside 250-350 ms splits runs; short runs are dropped") {
  // 12 frames, a 500 ms gap, 15 frames, a 200 ms gap, 5 frames (too short).
  auto t = steady(0, 12);
  auto second = steady(t.back() + 500, 15, 260);
  t.insert(t.end(), second.begin(), second.end());
  auto third = steady(t.back() + 200, 5, 340);
  t.insert(t.end(), third.begin(), third.end());
  DatasetBuilder builder;
  const Dataset d = build(t, builder);
  CHECK(d.size() == 10 + 13);
  CHECK(builder.report().runs == 2);
  CHECK(builder.report().short_runs == 1);
  CHECK(builder.report().short_run_frames == 5);
}

TEST_CASE("bounds are inclusive and configurable") {
  DatasetBuilder strict(FilterParams{290, 310, 10, true, true, true, {}});
  CHECK(build({0, 300, 600, 900, 1200, 1500, 1800, 2100, 2400, 2700, 3011, 3311}, strict).size() == 8);
  // The original code's 300 +/- 150 keeps it as one run.
  DatasetBuilder loose(FilterParams{150, 450, 10, true, true, true, {}});
  CHECK(build({0, 300, 600, 900, 1200, 1500, 1800, 2100, 2400, 2700, 3011, 3311}, loose).size() == 10);
  DatasetBuilder edges;
  CHECK(build({0, 250, 600, 850, 1200, 1450, 1800, 2050, 2400, 2650}, edges).size() == 8);
}

TEST_CASE("duplicate readings are dropped and counted") {
  DatasetBuilder builder;
  for (int i = 0; i < 12; ++i) builder.add(record_at(300 * i, i));
  // Frame 12 repeats frame 11's distances: dropped, and the 600 ms step to
  // frame 13 then splits the run.
  builder.add(record_at(300 * 12, 11));
  for (int i = 13; i < 25; ++i) builder.add(record_at(300 * i, i));
  const Dataset d = builder.finish();
  CHECK(builder.report().duplicates == 1);
  CHECK(builder.report().runs == 2);
  CHECK(d.size() == 10 + 10);
}

TEST_CASE("invalid sensors and evaluation frames are dropped and counted") {
  DatasetBuilder builder;
  for (int i = 0; i < 10; ++i) builder.add(record_at(300 * i, i));
  ExperienceRecord bad = record_at(3000, 10);
  bad.frame.status[3] = SensorStatus::bus_error;
  builder.add(bad);
  ExperienceRecord eval = record_at(3300, 11);
  eval.mode = ControlMode::evaluate;
  builder.add(eval);
  ExperienceRecord no_echo = record_at(3600, 12);
  no_echo.frame.status[2] = SensorStatus::no_echo;  // a real reading: kept
  builder.add(no_echo);
  const Dataset d = builder.finish();
  CHECK(builder.report().invalid == 1);
  CHECK(builder.report().evaluation == 1);
  CHECK(builder.report().short_run_frames == 1);
  CHECK(d.size() == 8);
}

TEST_CASE("pairs are the encoded history, the next motors and the change") {
  DatasetBuilder builder(FilterParams{250, 350, 3, true, true, true, {}});
  const Dataset d = build({0, 300, 600}, builder);
  REQUIRE(d.size() == 1);
  const ExperienceRecord a = record_at(0, 0), b = record_at(300, 1), c = record_at(600, 2);
  CHECK(d.inputs.col(0).isApprox(encode_input(a.frame, b.frame, c.frame.motors)));
  CHECK(d.targets.col(0).isApprox(encode_target(b.frame.distances_m, c.frame.distances_m)));
  CHECK(d.changes_m(0, 0) == Approx(0.01F));
}
