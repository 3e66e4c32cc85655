// The experience log's reader (experience_log.hpp): segments oldest first,
// a corrupt record skipped and counted, a torn tail dropped.
#include "corvid/experience_log.hpp"

#include "corvid/file_io.hpp"

#include <cstdio>
#include <filesystem>

namespace corvid {
namespace fs = std::filesystem;

ExperienceLogReader::ExperienceLogReader(std::vector<std::string> segments) : segments_(std::move(segments)) {}

ExperienceLogReader::ExperienceLogReader(ExperienceLogReader&& other) noexcept
    : segments_(std::move(other.segments_)),
      next_segment_(other.next_segment_),
      file_(other.file_),
      report_(std::move(other.report_)),
      skip_records_(other.skip_records_),
      records_expected_(other.records_expected_) {
  other.file_ = nullptr;
}

ExperienceLogReader::~ExperienceLogReader() {
  if (file_ != nullptr) std::fclose(file_);
}

Result<ExperienceLogReader> ExperienceLogReader::open(const std::string& directory, std::uint64_t newest_records) {
  auto segments = list_segments(directory);
  if (!segments) return Error{segments.error()};
  auto records_in = [](const std::string& path) -> std::uint64_t {
    std::error_code ec;
    const std::uint64_t size = fs::file_size(path, ec);
    return !ec && size > kLogHeaderSize ? (size - kLogHeaderSize) / kLogRecordSize : 0;
  };
  if (newest_records > 0) {
    // Whole segments, newest first, until they hold enough records.
    std::uint64_t held = 0;
    std::size_t first = segments->size();
    while (first > 0 && held < newest_records) {
      --first;
      held += records_in((*segments)[first]);
    }
    segments->erase(segments->begin(), segments->begin() + static_cast<std::ptrdiff_t>(first));
    ExperienceLogReader reader(std::move(*segments));
    // The oldest segment taken is entered part way, so that about exactly
    // `newest_records` are read (a segment holds ~15000).
    reader.skip_records_ = held > newest_records ? held - newest_records : 0;
    reader.records_expected_ = held - reader.skip_records_;
    return reader;
  }
  std::uint64_t held = 0;
  for (const std::string& path : *segments) held += records_in(path);
  ExperienceLogReader reader(std::move(*segments));
  reader.records_expected_ = held;
  return reader;
}

bool ExperienceLogReader::open_next_segment() {
  while (next_segment_ < segments_.size()) {
    const std::string& path = segments_[next_segment_++];
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (f == nullptr) {
      report_.bad_segments.push_back(errno_text(path));
      continue;
    }
    // Buffered reads of many records at a time; the log is never loaded
    // whole. (setvbuf must come before the first read.)
    std::setvbuf(f, nullptr, _IOFBF, 64U * 1024U);
    std::uint8_t header[kLogHeaderSize];
    const std::size_t got = std::fread(header, 1, sizeof header, f);
    const std::string problem = check_log_header(header, got);
    if (!problem.empty()) {
      report_.bad_segments.push_back(path + ": " + problem);
      std::fclose(f);
      continue;
    }
    if (skip_records_ > 0) {
      std::fseek(f, static_cast<long>(kLogHeaderSize + skip_records_ * kLogRecordSize), SEEK_SET);
      skip_records_ = 0;
    }
    file_ = f;
    ++report_.segments;
    return true;
  }
  return false;
}

bool ExperienceLogReader::next(ExperienceRecord& record) {
  for (;;) {
    if (file_ == nullptr && !open_next_segment()) return false;
    std::uint8_t bytes[kLogRecordSize];
    const std::size_t got = std::fread(bytes, 1, sizeof bytes, file_);
    if (got == sizeof bytes) {
      if (decode_record(bytes, record)) {
        ++report_.records;
        return true;
      }
      ++report_.corrupt_records;
      continue;
    }
    report_.dropped_tail_bytes += got;
    std::fclose(file_);
    file_ = nullptr;
  }
}

}  // namespace corvid
