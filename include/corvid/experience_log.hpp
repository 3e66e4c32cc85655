// The experience log: every frame the robot lives through, appended to
// fixed-size checksummed records in a directory of segments, so the
// learning phases can retrain from the robot's whole history and the
// history survives power cuts.
//
// Segment file `experience-<seq>.log` (little-endian):
//   header, 32 bytes: char[8] "CVDXPLOG", u32 format version, u32 record
//   size, u64 sequence number, u32 reserved (0), u32 CRC-32 of bytes 0..27
//   records, 68 bytes each:
//     0 u32 sync 0x52445643 ("CVDR")   4 i64 timestamp (ms)
//    12 f32 forward, f32 turn          20 f32[8] distances (m)
//    52 u8[8] sensor status            60 u8 goal, u8 action, u8 flags, u8 mode
//    64 u32 CRC-32 of bytes 0..63
//   goal: 0-2 the programmed goals, 3 a taught one (which, the log does not
//   say: a taught goal is the readings it was shown, not a rule to replay);
//   mode: ControlMode, 5 (manual) a step a person drove.
// A power cut mid-append leaves at most one torn record at the tail of the
// newest segment; opening the log for writing cuts it off and says so, and
// a reader skips any record whose checksum fails.
#pragma once

#include "corvid/actions.hpp"
#include "corvid/result.hpp"
#include "corvid/reward.hpp"
#include "corvid/types.hpp"

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

namespace corvid {

inline constexpr std::uint32_t kLogFormatVersion = 1;
inline constexpr std::size_t kLogHeaderSize = 32;
inline constexpr std::size_t kLogRecordSize = 68;

// What the controller was doing when the frame was recorded.
// manual: a person drives (StepCommand::manual), the governor still rules.
enum class ControlMode : std::uint8_t { explore = 0, goal = 1, curriculum = 2, paused = 3, evaluate = 4, manual = 5 };
const char* to_string(ControlMode mode);

struct ExperienceRecord {
  Frame frame;  // distances read this step, motors in force while they were measured
  Goal goal = Goal::hold_distance;
  Action action = Action::hold;  // the action chosen after this reading
  bool explored = false;
  ControlMode mode = ControlMode::explore;
};

void encode_record(const ExperienceRecord& record, std::uint8_t* out);
// False for a checksum mismatch, a bad sync word or an out-of-range field.
bool decode_record(const std::uint8_t* in, ExperienceRecord& record);
// A segment's header (kLogHeaderSize bytes, fewer if the file is shorter):
// empty when it is good, else why not.
std::string check_log_header(const std::uint8_t* header, std::size_t size);

struct LogOptions {
  // A segment of 1 MiB holds about 15,000 frames (77 minutes at 0.3 s).
  std::uint64_t segment_bytes = 1U << 20U;
  // The robot has 256 MB of flash: the oldest segments go past this cap.
  std::uint64_t max_total_bytes = 64U << 20U;
};

// What opening for append found and repaired.
struct LogRecovery {
  std::size_t segments = 0;
  std::uint64_t records = 0;             // complete, valid records found in the newest segment
  std::uint64_t dropped_tail_bytes = 0;  // torn or corrupt tail cut off the newest segment
  std::vector<std::string> quarantined;  // segments with an unreadable header, renamed *.corrupt
};

class ExperienceLogWriter {
 public:
  ~ExperienceLogWriter();
  ExperienceLogWriter(const ExperienceLogWriter&) = delete;
  ExperienceLogWriter& operator=(const ExperienceLogWriter&) = delete;

  // Creates the directory if needed and repairs the newest segment's tail.
  static Result<std::unique_ptr<ExperienceLogWriter>> open(const std::string& directory, const LogOptions& options);

  // One record; a failed write leaves the segment as it was before it.
  Status append(const ExperienceRecord& record);
  // Makes appended records durable (fdatasync).
  Status sync();

  const LogRecovery& recovery() const { return recovery_; }
  std::uint64_t appended() const { return appended_; }
  std::uint64_t deleted_segments() const { return deleted_segments_; }
  const std::string& directory() const { return directory_; }

 private:
  ExperienceLogWriter(std::string directory, const LogOptions& options);
  Status start_segment(std::uint64_t sequence);
  void enforce_cap();

  std::string directory_;
  LogOptions options_;
  int fd_ = -1;
  std::uint64_t sequence_ = 0;
  std::uint64_t segment_size_ = 0;
  std::uint64_t appended_ = 0;
  std::uint64_t deleted_segments_ = 0;
  LogRecovery recovery_;
};

struct LogReadReport {
  std::size_t segments = 0;
  std::uint64_t records = 0;
  std::uint64_t corrupt_records = 0;      // skipped: checksum or field check failed
  std::uint64_t dropped_tail_bytes = 0;   // partial record at a segment's end
  std::vector<std::string> bad_segments;  // unreadable header or file: skipped whole
};

// Streams records in order across segments, one buffer at a time.
class ExperienceLogReader {
 public:
  ~ExperienceLogReader();
  ExperienceLogReader(ExperienceLogReader&& other) noexcept;
  ExperienceLogReader& operator=(ExperienceLogReader&&) = delete;
  ExperienceLogReader(const ExperienceLogReader&) = delete;
  ExperienceLogReader& operator=(const ExperienceLogReader&) = delete;

  // Fails if the directory is missing or unreadable; an empty log is fine.
  // `newest_records` > 0: only the newest that many records (training
  // needs the recent past, and a bounded amount of it).
  static Result<ExperienceLogReader> open(const std::string& directory, std::uint64_t newest_records = 0);

  bool next(ExperienceRecord& record);
  const LogReadReport& report() const { return report_; }
  // How many records the segments hold past the skipped ones, by their
  // sizes (a torn or unreadable segment yields fewer): what a reader of
  // all of them may reserve room for at once instead of growing by doubling.
  std::uint64_t records_expected() const { return records_expected_; }

 private:
  explicit ExperienceLogReader(std::vector<std::string> segments);
  bool open_next_segment();

  std::vector<std::string> segments_;
  std::size_t next_segment_ = 0;
  std::FILE* file_ = nullptr;
  LogReadReport report_;
  std::uint64_t skip_records_ = 0;  // at the start of the first segment
  std::uint64_t records_expected_ = 0;
};

// Segment paths in the directory, oldest first.
Result<std::vector<std::string>> list_segments(const std::string& directory);

}  // namespace corvid
