#include "corvid/experience_log.hpp"

#include "test_support.hpp"

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

using namespace corvid;
using corvid::test::record_at;
using corvid::test::scratch_dir;
namespace fs = std::filesystem;

namespace {
std::vector<ExperienceRecord> read_all(const fs::path& dir, LogReadReport* report = nullptr) {
  auto reader = ExperienceLogReader::open(dir.string());
  REQUIRE(reader.ok());
  std::vector<ExperienceRecord> out;
  ExperienceRecord r;
  while (reader->next(r)) out.push_back(r);
  if (report != nullptr) *report = reader->report();
  return out;
}

void write_records(const fs::path& dir, int n, int first = 0, LogOptions options = {}) {
  auto writer = ExperienceLogWriter::open(dir.string(), options);
  REQUIRE(writer.ok());
  for (int i = first; i < first + n; ++i) REQUIRE((*writer)->append(record_at(300 * i, i)).ok());
}

fs::path only_segment(const fs::path& dir) {
  auto segments = list_segments(dir.string());
  REQUIRE(segments.ok());
  REQUIRE(segments->size() == 1);
  return segments->front();
}
}  // namespace

TEST_CASE("records round-trip through the log with every field") {
  const auto dir = scratch_dir("log_roundtrip");
  ExperienceRecord special = record_at(123456789012LL, 3);
  special.frame.status[5] = SensorStatus::no_echo;
  special.frame.motors = {-0.6F, 0.0F};
  special.goal = Goal::keep_forward_distance;
  special.action = Action::turn_left;
  special.mode = ControlMode::evaluate;
  {
    auto writer = ExperienceLogWriter::open(dir.string(), {});
    REQUIRE(writer.ok());
    REQUIRE((*writer)->append(special).ok());
  }
  const auto back = read_all(dir);
  REQUIRE(back.size() == 1);
  const ExperienceRecord& r = back[0];
  CHECK(r.frame.timestamp_ms == 123456789012LL);
  CHECK(r.frame.motors.forward == -0.6F);
  CHECK(r.frame.distances_m == special.frame.distances_m);
  CHECK(r.frame.status[5] == SensorStatus::no_echo);
  CHECK(r.frame.status[0] == SensorStatus::ok);
  CHECK(r.goal == Goal::keep_forward_distance);
  CHECK(r.action == Action::turn_left);
  CHECK(r.explored == special.explored);
  CHECK(r.mode == ControlMode::evaluate);
  CHECK(fs::file_size(only_segment(dir)) == kLogHeaderSize + kLogRecordSize);
}

TEST_CASE("reopening appends after the existing records") {
  const auto dir = scratch_dir("log_reopen");
  write_records(dir, 5);
  write_records(dir, 4, 5);
  const auto back = read_all(dir);
  REQUIRE(back.size() == 9);
  for (int i = 0; i < 9; ++i) CHECK(back[static_cast<std::size_t>(i)].frame.timestamp_ms == 300 * i);
}

TEST_CASE("every truncation point recovers exactly the complete records before it") {
  const auto dir = scratch_dir("log_truncate_src");
  const int n = 4;
  write_records(dir, n);
  const fs::path segment = only_segment(dir);
  std::vector<char> bytes(fs::file_size(segment));
  std::ifstream(segment, std::ios::binary).read(bytes.data(), static_cast<std::streamsize>(bytes.size()));

  for (std::size_t len = 0; len <= bytes.size(); ++len) {
    const auto cut = scratch_dir("log_truncate_cut");
    {
      std::ofstream out(cut / segment.filename(), std::ios::binary);
      out.write(bytes.data(), static_cast<std::streamsize>(len));
    }
    const std::size_t complete = len < kLogHeaderSize ? 0 : (len - kLogHeaderSize) / kLogRecordSize;
    INFO("length " << len);
    LogReadReport report;
    const auto back = read_all(cut, &report);
    REQUIRE(back.size() == complete);
    if (len >= kLogHeaderSize) CHECK(report.dropped_tail_bytes == (len - kLogHeaderSize) % kLogRecordSize);

    // Opening for append cuts the torn tail and reports it; appending then
    // continues right after the last complete record.
    if (len >= kLogHeaderSize) {
      auto writer = ExperienceLogWriter::open(cut.string(), {});
      REQUIRE(writer.ok());
      CHECK((*writer)->recovery().dropped_tail_bytes == (len - kLogHeaderSize) % kLogRecordSize);
      CHECK((*writer)->recovery().records == complete);
      REQUIRE((*writer)->append(record_at(99999, 99)).ok());
      writer->reset();
      const auto after = read_all(cut);
      REQUIRE(after.size() == complete + 1);
      CHECK(after.back().frame.timestamp_ms == 99999);
    }
  }
}

TEST_CASE("a corrupt record is skipped, the rest survive") {
  const auto dir = scratch_dir("log_flip");
  write_records(dir, 5);
  const fs::path segment = only_segment(dir);
  {
    std::fstream f(segment, std::ios::binary | std::ios::in | std::ios::out);
    f.seekp(static_cast<std::streamoff>(kLogHeaderSize + 2 * kLogRecordSize + 30));
    f.put('\x7f');
  }
  LogReadReport report;
  const auto back = read_all(dir, &report);
  CHECK(back.size() == 4);
  CHECK(report.corrupt_records == 1);
  CHECK(back[2].frame.timestamp_ms == 900);
}

TEST_CASE("segments rotate and the oldest are deleted past the cap") {
  const auto dir = scratch_dir("log_rotate");
  LogOptions options;
  options.segment_bytes = kLogHeaderSize + 10 * kLogRecordSize;  // 10 records a segment
  options.max_total_bytes = 3 * options.segment_bytes;
  write_records(dir, 45, 0, options);
  auto segments = list_segments(dir.string());
  REQUIRE(segments.ok());
  CHECK(segments->size() == 3);
  const auto back = read_all(dir);
  // Segments of 10, 10 and 5 remain: the newest 25 records, in order.
  REQUIRE(back.size() == 25);
  CHECK(back.front().frame.timestamp_ms == 300 * 20);
  CHECK(back.back().frame.timestamp_ms == 300 * 44);
}

TEST_CASE("reading only the newest records reads just those, in order") {
  const auto dir = scratch_dir("log_newest");
  LogOptions options;
  options.segment_bytes = kLogHeaderSize + 10 * kLogRecordSize;  // 10 records a segment
  write_records(dir, 45, 0, options);
  auto reader = ExperienceLogReader::open(dir.string(), 12);
  REQUIRE(reader.ok());
  // What a dataset reserves room for before it reads them.
  CHECK(reader->records_expected() == 12);
  CHECK(ExperienceLogReader::open(dir.string())->records_expected() == 45);
  CHECK(ExperienceLogReader::open(dir.string(), 1000)->records_expected() == 45);
  std::vector<ExperienceRecord> back;
  ExperienceRecord r;
  while (reader->next(r)) back.push_back(r);
  // Segments of 10, 10, 10, 10 and 5: the newest 12 are the last 2 of the
  // fourth segment and the fifth.
  REQUIRE(back.size() == 12);
  CHECK(back.front().frame.timestamp_ms == 300 * 33);
  CHECK(back.back().frame.timestamp_ms == 300 * 44);
  auto all = ExperienceLogReader::open(dir.string(), 1000);
  REQUIRE(all.ok());
  std::size_t n = 0;
  while (all->next(r)) ++n;
  CHECK(n == 45);
}

TEST_CASE("log errors are clear") {
  CHECK_THAT(ExperienceLogReader::open("/nonexistent/corvid-log").error(), Catch::Contains("no such directory"));
  const auto dir = scratch_dir("log_badheader");
  { std::ofstream(dir / "experience-0000000001.log") << "this is not a log at all, no sir, not at all"; }
  LogReadReport report;
  CHECK(read_all(dir, &report).empty());
  REQUIRE(report.bad_segments.size() == 1);
  CHECK_THAT(report.bad_segments[0], Catch::Contains("bad magic"));
  // The writer sets such a segment aside rather than appending to it.
  auto writer = ExperienceLogWriter::open(dir.string(), {});
  REQUIRE(writer.ok());
  CHECK((*writer)->recovery().quarantined.size() == 1);
  CHECK(fs::exists(dir / "experience-0000000001.log.corrupt"));
  REQUIRE((*writer)->append(record_at(1, 1)).ok());
}
