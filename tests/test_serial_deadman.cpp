// The dead-man end to end: corvidd --sim drives a simulated Sabertooth in
// this process over a UNIX socket, on the wall clock, at the robot's own
// pace (time scale 1). corvidd is killed with SIGKILL, once after a plain
// run and once after the motor driver lost power while corvidd drove; the
// time from the kill to stopped tracks is measured and reported.
#include "daemon_harness.hpp"
#include "test_support.hpp"

#include "corvid/clock.hpp"
#include "corvid/sim/sim_sabertooth.hpp"

#include <atomic>
#include <mutex>
#include <thread>

using namespace corvid;
using namespace corvid::test;

namespace {

// The far side of the serial line: outlives a killed corvidd.
class RemoteSabertooth {
 public:
  explicit RemoteSabertooth(const fs::path& path) : path_(path), listen_fd_(bound_socket(SOCK_STREAM, path)) {
    REQUIRE(::listen(listen_fd_, 2) == 0);
    device_.keep_bytes(false);
    REQUIRE(device_.open().ok());
    reader_ = std::thread([this] { serve(); });
  }
  ~RemoteSabertooth() {
    done_ = true;
    reader_.join();
    if (client_fd_ >= 0) ::close(client_fd_);
    ::close(listen_fd_);
    ::unlink(path_.c_str());
  }
  std::string port() const { return "unix:" + path_.string(); }
  bool running() {
    std::lock_guard<std::mutex> lock(mutex_);
    return device_.motor1() != 0.0F || device_.motor2() != 0.0F;
  }
  int timeout_units() {
    std::lock_guard<std::mutex> lock(mutex_);
    return device_.serial_timeout_units();
  }
  void power_cycle() {
    std::lock_guard<std::mutex> lock(mutex_);
    device_.power_cycle();
  }
  // Polls `done` every millisecond until `timeout`; how long it took, or
  // nothing.
  template <typename Predicate>
  std::optional<std::chrono::milliseconds> time_until(Predicate done, std::chrono::milliseconds timeout) {
    const auto start = std::chrono::steady_clock::now();
    while (!done()) {
      if (std::chrono::steady_clock::now() - start > timeout) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - start);
  }

 private:
  void serve() {
    std::uint8_t buffer[256];
    while (!done_) {
      pollfd p{client_fd_ >= 0 ? client_fd_ : listen_fd_, POLLIN, 0};
      if (::poll(&p, 1, 10) <= 0) continue;
      if (client_fd_ < 0) {
        client_fd_ = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
        continue;
      }
      const ssize_t n = ::read(client_fd_, buffer, sizeof buffer);
      if (n <= 0) {
        ::close(client_fd_);
        client_fd_ = -1;
        continue;
      }
      std::lock_guard<std::mutex> lock(mutex_);
      device_.write(buffer, static_cast<std::size_t>(n), 0);
    }
  }

  fs::path path_;
  int listen_fd_ = -1;
  int client_fd_ = -1;
  MonotonicClock clock_;
  std::mutex mutex_;
  sim::SimSabertooth device_{clock_};
  std::atomic<bool> done_{false};
  std::thread reader_;
};

}  // namespace

TEST_CASE("after SIGKILL the tracks stop within the serial timeout, also after the motor driver lost power") {
  std::string config = replace(shipped_config(), "mode = \"curriculum\"", "mode = \"explore\"");
  config = replace(config, "port = \"/dev/ttyO0\"", "port = \"PORT\"");
  for (bool power_cycled : {false, true}) {
    INFO("power cycled: " << power_cycled);
    const auto dir = scratch_dir(power_cycled ? "deadman_power_cycled" : "deadman");
    RemoteSabertooth tracks(dir / "sabertooth.sock");
    SimDaemon d(dir, replace(config, "PORT", tracks.port()), {"--real-motor-driver"}, {}, "1");
    REQUIRE(tracks.time_until([&] { return tracks.running(); }, std::chrono::seconds(60)));
    if (power_cycled) {
      // A brownout of the Sabertooth alone: corvidd's port stays open and
      // it cannot tell; the driver forgets its timeout.
      tracks.power_cycle();
      REQUIRE(tracks.timeout_units() == 0);
      REQUIRE(tracks.time_until([&] { return tracks.running(); }, std::chrono::seconds(60)));
    }
    CHECK(tracks.timeout_units() == 10);
    d.child->signal(SIGKILL);
    const auto stopped = tracks.time_until([&] { return !tracks.running(); }, std::chrono::seconds(5));
    CHECK(d.child->wait(std::chrono::seconds(20)) == 128 + SIGKILL);
    REQUIRE(stopped.has_value());
    // timeout_s = 1.0, counted from the last command (at most a step before
    // the kill), plus this poll's millisecond.
    CHECK(stopped->count() <= 1100);
    WARN("SIGKILL to stopped tracks" << (power_cycled ? " after a motor driver power cycle" : "") << ": "
                                     << stopped->count() << " ms");
  }
}
