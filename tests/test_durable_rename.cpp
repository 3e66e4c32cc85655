// Renames that must survive a power cut: the directory is fsync'ed after
// each. fsync(2) is interposed for the test binary so that a test can see
// which directories were synced; it forwards to the system call.
#include "model_store.hpp"

#include "corvid/file_io.hpp"

#include "test_support.hpp"

#include <catch2/catch.hpp>

#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>
#include <atomic>
#include <chrono>
#include <climits>
#include <fstream>
#include <future>
#include <mutex>
#include <string>
#include <vector>

namespace {

std::atomic<bool> g_recording{false};
std::mutex g_synced_mutex;
std::vector<std::string> g_synced_directories;

// The directories fsync'ed while `body` ran.
template <typename Body>
std::vector<std::string> directories_synced_by(Body body) {
  {
    std::lock_guard<std::mutex> lock(g_synced_mutex);
    g_synced_directories.clear();
  }
  g_recording = true;
  body();
  g_recording = false;
  std::lock_guard<std::mutex> lock(g_synced_mutex);
  return g_synced_directories;
}

}  // namespace

extern "C" int fsync(int fd) {
  if (g_recording.load()) {
    struct stat st {};
    char path[PATH_MAX] = {};
    const std::string link = "/proc/self/fd/" + std::to_string(fd);
    if (::fstat(fd, &st) == 0 && S_ISDIR(st.st_mode) && ::readlink(link.c_str(), path, sizeof path - 1) > 0) {
      std::lock_guard<std::mutex> lock(g_synced_mutex);
      g_synced_directories.emplace_back(path);
    }
  }
  return static_cast<int>(::syscall(SYS_fsync, fd));
}

using namespace corvid;

using test::filled;

TEST_CASE("durable_rename renames and syncs the directory, and says which paths failed") {
  const auto dir = test::scratch_dir("durable_rename");
  { std::ofstream(dir / "a") << "x"; }
  const auto synced =
      directories_synced_by([&] { REQUIRE(durable_rename((dir / "a").string(), (dir / "b").string())); });
  CHECK(std::filesystem::exists(dir / "b"));
  CHECK(std::count(synced.begin(), synced.end(), std::filesystem::canonical(dir).string()) == 1);
  const Status missing = durable_rename((dir / "a").string(), (dir / "c").string());
  REQUIRE_FALSE(missing);
  CHECK_THAT(missing.error(), Catch::Contains("cannot rename " + (dir / "a").string() + " to " + (dir / "c").string() +
                                              ": No such file or directory"));
}

TEST_CASE("a rollback syncs the state directory after each of its three renames") {
  const auto dir = test::scratch_dir("durable_rollback");
  ModelStore store(dir.string());
  REQUIRE(store.save_and_publish({std::make_shared<ForwardEnsemble>(filled(1.0F)), {}, {}}));
  REQUIRE(store.save_and_publish({std::make_shared<ForwardEnsemble>(filled(2.0F)), {}, {}}));
  const auto synced = directories_synced_by([&] { REQUIRE(store.rollback()); });
  CHECK(std::count(synced.begin(), synced.end(), std::filesystem::canonical(dir).string()) == 3);
}

TEST_CASE("a rollback waits for a gate decision in progress") {
  const auto dir = test::scratch_dir("rollback_gate");
  ModelStore store(dir.string());
  REQUIRE(store.save_and_publish({std::make_shared<ForwardEnsemble>(filled(1.0F)), {}, {}}));
  REQUIRE(store.save_and_publish({std::make_shared<ForwardEnsemble>(filled(2.0F)), {}, {}}));
  std::unique_lock<std::mutex> gate = store.gate();  // as the trainer holds it from judging to saving
  auto rollback = std::async(std::launch::async, [&] { return static_cast<bool>(store.rollback()); });
  // Blocked for as long as the gate is held (a bounded look, not a proof).
  CHECK(rollback.wait_for(std::chrono::milliseconds(300)) == std::future_status::timeout);
  CHECK(store.current().models->member(0).output_bias()(0) == 2.0F);
  gate.unlock();
  REQUIRE(rollback.wait_for(std::chrono::seconds(10)) == std::future_status::ready);
  CHECK(rollback.get());
  CHECK(store.current().models->member(0).output_bias()(0) == 1.0F);
}
