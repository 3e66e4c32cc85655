// The experience-log reader and the writer's crash recovery on arbitrary
// segment bytes: no crash, every record read back passes its checks, and
// recovery leaves a segment the reader accepts in full.
#include "corvid/experience_log.hpp"

#include <linux/magic.h>
#include <sys/vfs.h>
#include <unistd.h>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

namespace fs = std::filesystem;

// Every input is written, read, recovered and appended to: on a disk that
// is millions of writes a run. /dev/shm is a tmpfs on Linux; where it is
// not, TMPDIR says where to go instead, and the run says it is on disk.
const fs::path& scratch() {
  static const fs::path dir = [] {
    fs::path base = fs::temp_directory_path();
    struct statfs shm {};
    if (std::getenv("TMPDIR") == nullptr && ::statfs("/dev/shm", &shm) == 0 && shm.f_type == TMPFS_MAGIC) {
      base = "/dev/shm";
    }
    struct statfs where {};
    if (::statfs(base.c_str(), &where) != 0 || where.f_type != TMPFS_MAGIC) {
      std::fprintf(stderr, "fuzz_log: %s is not a tmpfs: every input goes to disk\n", base.c_str());
    }
    return base / ("corvid-fuzz-log-" + std::to_string(::getpid()));
  }();
  return dir;
}

std::uint64_t read_all(const fs::path& dir) {
  auto reader = corvid::ExperienceLogReader::open(dir.string());
  if (!reader) return 0;
  corvid::ExperienceRecord r;
  std::uint64_t n = 0;
  while (reader->next(r)) {
    if (static_cast<int>(r.goal) >= corvid::kGoalCount || static_cast<int>(r.action) >= corvid::kActionCount) {
      std::abort();
    }
    ++n;
  }
  return n;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const fs::path& dir = scratch();
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    std::ofstream out(dir / "experience-0000000001.log", std::ios::binary);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  const std::uint64_t before = read_all(dir);
  auto writer = corvid::ExperienceLogWriter::open(dir.string(), {});
  if (writer) {
    // Recovery only cuts a torn tail or sets a bad segment aside: every
    // record that read before still reads, and appending works.
    corvid::ExperienceRecord r;
    if (!(*writer)->append(r)) std::abort();
    writer->reset();
    const std::uint64_t after = read_all(dir);
    if (after != before + 1) std::abort();
  }
  return 0;
}
