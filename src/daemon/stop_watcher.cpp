#include "stop_watcher.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <vector>

extern char** environ;

namespace corvid {

namespace {

// The descriptor the watcher reads; any fixed number above stderr.
constexpr int kWatchFd = 3;

}  // namespace

Result<pid_t> start_stop_watcher(const std::string& config_path) {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return Error{"no stop watcher: cannot find corvidd's own path: " + ec.message()};
  const std::string helper = (self.parent_path() / "corvid-stop").string();
  int ends[2];
  // Close-on-exec, so that no other program corvidd might start holds the
  // writing end open after corvidd has died.
  if (::pipe2(ends, O_CLOEXEC) != 0) return Error{std::string("no stop watcher: pipe: ") + std::strerror(errno)};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  // dup2 onto the same number clears close-on-exec too (glibc 2.29 on).
  posix_spawn_file_actions_adddup2(&actions, ends[0], kWatchFd);
  const std::string fd_text = std::to_string(kWatchFd);
  std::vector<std::string> args{helper, "--config", config_path, "--watch-fd", fd_text};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  // corvidd's threads run with its control signals blocked and SIGPIPE
  // ignored; the watcher starts with neither.
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  sigset_t none, all;
  sigemptyset(&none);
  sigfillset(&all);
  posix_spawnattr_setsigmask(&attributes, &none);
  posix_spawnattr_setsigdefault(&attributes, &all);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  pid_t pid = -1;
  const int spawned = posix_spawn(&pid, helper.c_str(), &actions, &attributes, argv.data(), environ);
  posix_spawnattr_destroy(&attributes);
  posix_spawn_file_actions_destroy(&actions);
  ::close(ends[0]);
  if (spawned != 0) {
    ::close(ends[1]);
    return Error{"no stop watcher: cannot start " + helper + ": " + std::strerror(spawned)};
  }
  // ends[1] stays open, unwritten, until the kernel closes it with corvidd.
  return pid;
}

}  // namespace corvid
