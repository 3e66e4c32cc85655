#include "run_state.hpp"

#include "config.hpp"

#include "corvid/file_io.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>
#include <cerrno>
#include <cstring>
#include <sstream>

namespace corvid {
namespace {

constexpr std::size_t kMaxRecordBytes = 4096;

Status write_text(const std::string& path, const std::string& text) {
  return atomic_write_file(path, std::vector<std::uint8_t>(text.begin(), text.end()));
}

// "key=value" from a record's words, or empty.
std::string field(const std::string& record, const std::string& key) {
  std::istringstream words(record);
  for (std::string w; words >> w;) {
    if (w.rfind(key + "=", 0) == 0) return w.substr(key.size() + 1);
  }
  return {};
}

}  // namespace

InstanceLock::~InstanceLock() {
  if (fd_ >= 0) ::close(fd_);
}

std::string InstanceLock::acquire(const std::string& state_directory) {
  const std::string path = state_directory + "/corvidd.lock";
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) return errno_text("cannot open " + path);
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    char pid[32] = {};
    const ssize_t n = ::pread(fd, pid, sizeof pid - 1, 0);
    ::close(fd);
    if (err != EWOULDBLOCK) return path + ": cannot lock: " + std::strerror(err);
    std::string holder = n > 0 ? std::string(pid, static_cast<std::size_t>(n)) : std::string();
    while (!holder.empty() && (holder.back() == '\n' || holder.back() == ' ')) holder.pop_back();
    return "another corvidd (pid " + (holder.empty() ? std::string("unknown") : holder) + ") holds " + path +
           ": it owns the motor driver, the sonars and the control socket; stop it first";
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    const std::string why = errno_text("cannot write the pid into " + path);
    ::close(fd);
    return why;
  }
  fd_ = fd;
  return {};
}

std::string run_state_path(const std::string& state_directory) {
  return state_directory + "/run-state";
}

StartMode start_mode(const std::string& state_directory, ControlMode configured) {
  const std::string path = run_state_path(state_directory);
  if (::access(path.c_str(), F_OK) != 0 && errno == ENOENT) return {configured, {}};
  auto bytes = read_whole_file(path, kMaxRecordBytes);
  if (!bytes) return {ControlMode::paused, "the record of the last run is unreadable (" + bytes.error() + ")"};
  const std::string record(bytes->begin(), bytes->end());
  if (record.rfind("stopped ", 0) == 0) {
    const auto mode = mode_from_string(field(record, "mode"));
    const auto then = mode_from_string(field(record, "configured"));
    if (mode && then) return {*then == configured ? *mode : configured, {}};
  } else if (record.rfind("running ", 0) == 0) {
    const std::string pid = field(record, "pid");
    return {ControlMode::paused, "the last run (pid " + (pid.empty() ? std::string("unknown") : pid) +
                                     ") did not stop cleanly: a crash, a watchdog kill or a power cut; set a mode "
                                     "to drive again"};
  }
  return {ControlMode::paused, "the record of the last run (" + path + ") is not one corvidd writes"};
}

Status mark_running(const std::string& state_directory) {
  return write_text(run_state_path(state_directory), "running pid=" + std::to_string(::getpid()) + "\n");
}

Status mark_stopped(const std::string& state_directory, ControlMode mode, ControlMode configured) {
  return write_text(run_state_path(state_directory),
                    std::string("stopped mode=") + to_string(mode) + " configured=" + to_string(configured) + "\n");
}

}  // namespace corvid
