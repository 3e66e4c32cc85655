#include "corvid/experience_log.hpp"

#include "corvid/file_io.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

namespace corvid {
namespace fs = std::filesystem;
namespace {

constexpr char kMagic[8] = {'C', 'V', 'D', 'X', 'P', 'L', 'O', 'G'};
constexpr std::uint32_t kSync = 0x52445643U;  // "CVDR" in little-endian bytes
constexpr std::uint8_t kFlagExplored = 0x01U;
constexpr const char* kPrefix = "experience-";
constexpr const char* kSuffix = ".log";

std::string segment_name(std::uint64_t sequence) {
  char name[64];
  std::snprintf(name, sizeof name, "%s%010llu%s", kPrefix, static_cast<unsigned long long>(sequence), kSuffix);
  return name;
}

bool parse_sequence(const std::string& name, std::uint64_t& sequence) {
  const std::string prefix = kPrefix;
  const std::string suffix = kSuffix;
  if (name.size() <= prefix.size() + suffix.size() || name.compare(0, prefix.size(), prefix) != 0 ||
      name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
    return false;
  }
  const std::string digits = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
  if (digits.empty() || !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return false;
  }
  sequence = std::stoull(digits);
  return true;
}

std::vector<std::uint8_t> encode_header(std::uint64_t sequence) {
  std::vector<std::uint8_t> h;
  h.reserve(kLogHeaderSize);
  for (char c : kMagic) h.push_back(static_cast<std::uint8_t>(c));
  put_u32(h, kLogFormatVersion);
  put_u32(h, kLogRecordSize);
  put_u64(h, sequence);
  put_u32(h, 0);
  put_u32(h, crc32_of(h.data(), h.size()));
  return h;
}

// `path` names the file only if the write fails, so a good append builds
// no string.
template <typename Path>
Status write_all(int fd, const std::uint8_t* data, std::size_t size, const Path& path) {
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd, data + done, size - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return Error{errno_text("cannot write " + path())};
    }
    done += static_cast<std::size_t>(n);
  }
  return success();
}

}  // namespace

const char* to_string(ControlMode mode) {
  switch (mode) {
    case ControlMode::explore: return "explore";
    case ControlMode::goal: return "goal";
    case ControlMode::curriculum: return "curriculum";
    case ControlMode::paused: return "paused";
    case ControlMode::evaluate: return "evaluate";
    case ControlMode::manual: return "manual";
  }
  return "unknown";
}

void encode_record(const ExperienceRecord& r, std::uint8_t* out) {
  store_u32(out, kSync);
  store_u64(out + 4, static_cast<std::uint64_t>(r.frame.timestamp_ms));
  store_f32(out + 12, r.frame.motors.forward);
  store_f32(out + 16, r.frame.motors.turn);
  for (int i = 0; i < kSensorCount; ++i) {
    store_f32(out + 20 + 4 * i, r.frame.distances_m(i));
    out[52 + i] = static_cast<std::uint8_t>(r.frame.status[static_cast<std::size_t>(i)]);
  }
  out[60] = static_cast<std::uint8_t>(r.goal);
  out[61] = static_cast<std::uint8_t>(r.action);
  out[62] = r.explored ? kFlagExplored : 0U;
  out[63] = static_cast<std::uint8_t>(r.mode);
  store_u32(out + 64, crc32_of(out, 64));
}

bool decode_record(const std::uint8_t* in, ExperienceRecord& r) {
  if (get_u32(in) != kSync || crc32_of(in, 64) != get_u32(in + 64)) return false;
  if (in[60] > static_cast<std::uint8_t>(Goal::taught) || in[61] >= kActionCount ||
      in[63] > static_cast<std::uint8_t>(ControlMode::manual) || (in[62] & ~kFlagExplored) != 0) {
    return false;
  }
  for (int i = 0; i < kSensorCount; ++i) {
    if (in[52 + i] > static_cast<std::uint8_t>(kLastSensorStatus)) return false;
  }
  r.frame.timestamp_ms = static_cast<std::int64_t>(get_u64(in + 4));
  r.frame.motors.forward = get_f32(in + 12);
  r.frame.motors.turn = get_f32(in + 16);
  for (int i = 0; i < kSensorCount; ++i) {
    r.frame.distances_m(i) = get_f32(in + 20 + 4 * i);
    r.frame.status[static_cast<std::size_t>(i)] = static_cast<SensorStatus>(in[52 + i]);
  }
  r.goal = static_cast<Goal>(in[60]);
  r.action = static_cast<Action>(in[61]);
  r.explored = (in[62] & kFlagExplored) != 0;
  r.mode = static_cast<ControlMode>(in[63]);
  return true;
}

std::string check_log_header(const std::uint8_t* h, std::size_t size) {
  if (size < kLogHeaderSize) return "header truncated (" + std::to_string(size) + " bytes)";
  if (std::memcmp(h, kMagic, sizeof kMagic) != 0) return "not a corvid experience log (bad magic)";
  if (crc32_of(h, 28) != get_u32(h + 28)) return "header checksum mismatch";
  if (get_u32(h + 8) != kLogFormatVersion) {
    return "format version " + std::to_string(get_u32(h + 8)) + ", this build reads version " +
           std::to_string(kLogFormatVersion);
  }
  if (get_u32(h + 12) != kLogRecordSize) return "record size " + std::to_string(get_u32(h + 12));
  return {};
}

Result<std::vector<std::string>> list_segments(const std::string& directory) {
  std::error_code ec;
  if (!fs::is_directory(directory, ec)) {
    return Error{"experience log " + directory + ": " +
                 (fs::exists(directory) ? "not a directory" : "no such directory")};
  }
  std::vector<std::pair<std::uint64_t, std::string>> found;
  for (fs::directory_iterator it(directory, ec), end; !ec && it != end; it.increment(ec)) {
    std::uint64_t sequence = 0;
    if (it->is_regular_file(ec) && parse_sequence(it->path().filename().string(), sequence)) {
      found.emplace_back(sequence, it->path().string());
    }
  }
  if (ec) return Error{"experience log " + directory + ": " + ec.message()};
  std::sort(found.begin(), found.end());
  std::vector<std::string> paths;
  for (auto& f : found) paths.push_back(std::move(f.second));
  return paths;
}

// --- writer ---

ExperienceLogWriter::ExperienceLogWriter(std::string directory, const LogOptions& options)
    : directory_(std::move(directory)), options_(options) {}

ExperienceLogWriter::~ExperienceLogWriter() {
  if (fd_ >= 0) {
    ::fdatasync(fd_);
    ::close(fd_);
  }
}

Result<std::unique_ptr<ExperienceLogWriter>> ExperienceLogWriter::open(const std::string& directory,
                                                                       const LogOptions& options) {
  if (options.segment_bytes < kLogHeaderSize + kLogRecordSize || options.max_total_bytes < options.segment_bytes) {
    return Error{"experience log " + directory + ": segment size must hold a record and fit under the size cap"};
  }
  std::error_code ec;
  fs::create_directories(directory, ec);
  if (ec) return Error{"experience log " + directory + ": cannot create directory: " + ec.message()};
  auto segments = list_segments(directory);
  if (!segments) return Error{segments.error()};

  std::unique_ptr<ExperienceLogWriter> writer(new ExperienceLogWriter(directory, options));
  LogRecovery& rec = writer->recovery_;
  rec.segments = segments->size();

  // Only the newest segment can have been written when the power went.
  while (!segments->empty()) {
    const std::string path = segments->back();
    std::uint64_t sequence = 0;
    parse_sequence(fs::path(path).filename().string(), sequence);
    auto bytes = read_whole_file(path, options.segment_bytes + (1U << 20U));
    const std::string problem = bytes ? check_log_header(bytes->data(), bytes->size()) : bytes.error();
    if (!problem.empty()) {
      // Keep it for a person to look at, but never append to it.
      const std::string aside = path + ".corrupt";
      ::rename(path.c_str(), aside.c_str());
      rec.quarantined.push_back(path + ": " + problem);
      writer->sequence_ = std::max(writer->sequence_, sequence);
      segments->pop_back();
      continue;
    }
    std::size_t good_end = kLogHeaderSize;
    ExperienceRecord scratch;
    for (std::size_t at = kLogHeaderSize; at + kLogRecordSize <= bytes->size(); at += kLogRecordSize) {
      if (decode_record(bytes->data() + at, scratch)) {
        good_end = at + kLogRecordSize;
        ++rec.records;
      }
    }
    rec.dropped_tail_bytes = bytes->size() - good_end;
    if (rec.dropped_tail_bytes > 0 && ::truncate(path.c_str(), static_cast<off_t>(good_end)) != 0) {
      return Error{errno_text("experience log: cannot cut the torn tail off " + path)};
    }
    writer->sequence_ = sequence;
    if (good_end < options.segment_bytes) {
      writer->fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
      if (writer->fd_ < 0) return Error{errno_text("experience log: cannot open " + path)};
      writer->segment_size_ = good_end;
    }
    break;
  }
  if (writer->fd_ < 0) {
    auto started = writer->start_segment(writer->sequence_ + 1);
    if (!started) return Error{started.error()};
  }
  writer->enforce_cap();
  return writer;
}

Status ExperienceLogWriter::start_segment(std::uint64_t sequence) {
  if (fd_ >= 0) {
    ::fdatasync(fd_);
    ::close(fd_);
    fd_ = -1;
  }
  const std::string path = (fs::path(directory_) / segment_name(sequence)).string();
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) return Error{errno_text("experience log: cannot create " + path)};
  const auto header = encode_header(sequence);
  auto written = write_all(fd, header.data(), header.size(), [&] { return path; });
  if (!written || ::fdatasync(fd) != 0) {
    const std::string message = written ? errno_text("cannot sync " + path) : written.error();
    ::close(fd);
    ::unlink(path.c_str());
    return Error{"experience log: " + message};
  }
  // The new name must survive a power cut too.
  const int dir = ::open(directory_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    ::fsync(dir);
    ::close(dir);
  }
  fd_ = fd;
  sequence_ = sequence;
  segment_size_ = kLogHeaderSize;
  return success();
}

void ExperienceLogWriter::enforce_cap() {
  auto segments = list_segments(directory_);
  if (!segments) return;
  std::uint64_t total = 0;
  std::vector<std::uint64_t> sizes;
  for (const auto& s : *segments) {
    std::error_code ec;
    sizes.push_back(fs::file_size(s, ec));
    total += sizes.back();
  }
  // Never the newest (the one being written).
  for (std::size_t i = 0; i + 1 < segments->size() && total > options_.max_total_bytes; ++i) {
    if (::unlink((*segments)[i].c_str()) == 0) {
      total -= sizes[i];
      ++deleted_segments_;
    }
  }
}

Status ExperienceLogWriter::append(const ExperienceRecord& record) {
  if (fd_ < 0 || segment_size_ + kLogRecordSize > options_.segment_bytes) {
    auto started = start_segment(sequence_ + 1);
    if (!started) return started;
    enforce_cap();
  }
  std::uint8_t bytes[kLogRecordSize];
  encode_record(record, bytes);
  auto written =
      write_all(fd_, bytes, sizeof bytes, [&] { return (fs::path(directory_) / segment_name(sequence_)).string(); });
  if (!written) {
    // A short write (disk full) must not leave half a record for the next
    // append to land behind.
    if (::ftruncate(fd_, static_cast<off_t>(segment_size_)) != 0) {
      // The reader would still skip the torn record; start afresh anyway.
      ::close(fd_);
      fd_ = -1;
    }
    return Error{"experience log: " + written.error()};
  }
  segment_size_ += kLogRecordSize;
  ++appended_;
  return success();
}

Status ExperienceLogWriter::sync() {
  if (fd_ >= 0 && ::fdatasync(fd_) != 0) return Error{errno_text("experience log: cannot sync")};
  return success();
}

}  // namespace corvid
