// What corvidd survives: sonar, bus and serial faults on the simulated robot,
// signals, a stalled loop, killed writers, a full disk, corrupt files and a
// flooded control socket. Each test states the behaviour a user relies on.
#include "daemon_harness.hpp"
#include "test_support.hpp"

#include "corvid/experience_log.hpp"
#include "corvid/file_io.hpp"
#include "corvid/model_file.hpp"
#include "corvid/rng.hpp"
#include "corvid/sim/sim_sabertooth.hpp"

#include <sys/mount.h>
#include <sys/resource.h>
#include <algorithm>
#include <atomic>
#include <mutex>

using namespace corvid;
using namespace corvid::test;

namespace {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

std::string explore_config() {
  return replace(shipped_config(), "mode = \"curriculum\"", "mode = \"explore\"");
}

std::int64_t steps_of(const json& status) {
  return status.value("steps", std::int64_t{0});
}

// The status after each of the next `steps` steps, each checked by `check`.
template <typename Check>
void over_steps(SimDaemon& d, int steps, Check check) {
  std::int64_t seen = steps_of(d.status());
  for (int i = 0; i < steps; ++i) {
    const json s = d.status_when([&](const json& j) { return steps_of(j) > seen; });
    REQUIRE(steps_of(s) > seen);
    seen = steps_of(s);
    check(s);
  }
}

void write_bytes(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

std::vector<std::uint8_t> read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), {});
}

void check_kept_period(const json& status) {
  // Timing under an emulator means nothing.
  if (!under_emulator()) CHECK(status["loop"]["overruns"].get<int>() == 0);
}

}  // namespace

TEST_CASE(
    "a sonar that NACKs, hears nothing, sticks or disappears is reported, a failed one blocks motion towards it, and "
    "each comes back without a restart") {
  const auto dir = scratch_dir("faults_sonar");
  SimDaemon d(dir, explore_config());
  struct Case {
    std::string request;
    std::string status;  // what the sonar reports while faulted
    bool blocks_forward;
  };
  // A no-echo is not a failure: open space ahead sounds the same. The
  // governor holds the last reading for safety.no_echo_hold_s and then lets
  // the robot go (tests/test_safety.cpp); it must not halt the robot.
  const std::vector<Case> cases{
      {R"({"request":"fault","device":"sonar","position":0,"fault":"nack"})", "failed", true},
      {R"({"request":"fault","device":"sonar","position":0,"fault":"no_echo"})", "no_echo", false},
      {R"({"request":"fault","device":"sonar","position":0,"fault":"stuck","cm":123})", "stuck", true},
      {R"({"request":"fault","device":"sonar","position":0,"fault":"unplugged"})", "failed", true},
  };
  for (const Case& c : cases) {
    INFO(c.request);
    REQUIRE(d.ask(c.request)["ok"] == true);
    json s = d.status_when([&](const json& j) {
      return j["devices"]["sonars"][0]["status"] == c.status && j["last_step"]["status"][0] == c.status;
    });
    REQUIRE(s["devices"]["sonars"][0]["status"] == c.status);
    CHECK(s["devices"]["sonars"][0]["fault"] != "none");
    // Sonar 0 looks ahead: whatever the exploration picks, the governor
    // does not let the robot drive forward into what it cannot see.
    // The fault stays until cleared, and so does the sonar's status.
    over_steps(d, 10, [&](const json& j) {
      CHECK(j["last_step"]["status"][0] == c.status);
      if (c.blocks_forward) CHECK(j["last_step"]["motors"][0].get<double>() <= 0.0);
      CHECK(j["last_step"]["halted"] == false);
    });
    REQUIRE(d.ask(R"({"request":"fault","device":"sonar","position":0,"fault":"none"})")["ok"] == true);
    s = d.status_when([](const json& j) {
      return j["devices"]["sonars"][0]["status"] == "ok" && j["last_step"]["status"][0] == "ok";
    });
    CHECK(s["devices"]["sonars"][0]["status"] == "ok");
    CHECK(s["last_step"]["halted"] == false);
  }
  const json s = d.status();
  check_kept_period(s);
  CHECK(s["devices"]["sonars"][0]["errors"].get<int>() > 0);
  CHECK_THAT(d.log(), Catch::Contains("injecting fault: sonar nack at position 0"));
  CHECK(d.stop() == 0);
}

TEST_CASE(
    "when the whole I2C bus fails the tracks stop within one step, the bus is reopened with backoff, and "
    "service resumes by itself") {
  const auto dir = scratch_dir("faults_bus");
  SimDaemon d(dir, explore_config());
  // Let the robot get going first.
  d.status_when([](const json& j) { return j["devices"]["simulated_robot"]["motor_outputs"][0] != 0.0; });
  REQUIRE(d.ask(R"({"request":"fault","device":"bus","fault":"stuck"})")["ok"] == true);
  json s = d.status_when([](const json& j) { return j["last_step"]["halted"] == true; });
  REQUIRE(s["last_step"]["halted"] == true);
  // The fault lands at a step boundary, after step N; step N + 1, the
  // first to read the dead bus, is the one that stops.
  const auto after = s["devices"]["bus"]["fault_after_step"].get<std::int64_t>();
  CHECK(after > 0);
  CHECK(s["devices"]["bus"]["first_halted_step"].get<std::int64_t>() == after + 1);
  CHECK(s["last_step"]["motors"][0] == 0.0);
  CHECK(s["last_step"]["motors"][1] == 0.0);
  s = d.status_when([](const json& j) { return j["devices"]["simulated_robot"]["motor_outputs"][0] == 0.0; });
  CHECK(s["devices"]["simulated_robot"]["motor_outputs"][0] == 0.0);
  CHECK(s["devices"]["simulated_robot"]["motor_outputs"][1] == 0.0);
  s = d.status_when([](const json& j) { return j["devices"]["bus"]["reopens"].get<int>() >= 2; });
  CHECK(s["devices"]["bus"]["down"] == true);
  CHECK(s["devices"]["bus"]["reopens"].get<int>() >= 2);
  // Backoff: far fewer reopens than steps.
  const std::int64_t halted_steps = s["halted_steps"].get<std::int64_t>();
  CHECK(s["devices"]["bus"]["reopens"].get<std::int64_t>() * 2 < halted_steps);
  over_steps(d, 5, [](const json& j) { CHECK(j["last_step"]["motors"][0] == 0.0); });

  REQUIRE(d.ask(R"({"request":"fault","device":"bus","fault":"none"})")["ok"] == true);
  s = d.status_when(
      [](const json& j) { return j["devices"]["bus"]["down"] == false && j["last_step"]["halted"] == false; },
      std::chrono::seconds(60));
  CHECK(s["devices"]["bus"]["down"] == false);
  CHECK(s["last_step"]["halted"] == false);
  for (int i = 0; i < 8; ++i) CHECK(s["last_step"]["status"][i] != "failed");
  check_kept_period(s);
  // The driver's own reports, once each: not corvidd's "injecting fault" line.
  const std::string log = d.log();
  CHECK_THAT(log, Catch::Contains("sim-i2c: no sonar has answered for 3 cycles; reopening the bus with backoff"));
  CHECK_THAT(log, Catch::Contains("sim-i2c: sonars answering again (after "));
  CHECK(d.stop() == 0);
}

TEST_CASE("a vanished motor driver port is reconnected; meanwhile the Sabertooth's own timeout stops the tracks") {
  const auto dir = scratch_dir("faults_serial");
  SimDaemon d(dir, explore_config());
  json s = d.status_when([](const json& j) { return j["devices"]["simulated_robot"]["motor_outputs"][0] != 0.0; });
  const int connection = s["devices"]["motor_driver"]["connection"].get<int>();
  REQUIRE(d.ask(R"({"request":"fault","device":"motor_driver","fault":"unplugged"})")["ok"] == true);
  s = d.status_when([](const json& j) { return j["devices"]["motor_driver"]["open"] == false; });
  REQUIRE(s["devices"]["motor_driver"]["open"] == false);
  // No command reaches it now: after its serial timeout (1 s of robot time)
  // the driver itself stops both motors.
  s = d.status_when([](const json& j) { return j["devices"]["simulated_robot"]["serial_timed_out"] == true; });
  CHECK(s["devices"]["simulated_robot"]["serial_timed_out"] == true);
  CHECK(s["devices"]["simulated_robot"]["motor_outputs"][0] == 0.0);
  CHECK(s["devices"]["simulated_robot"]["motor_outputs"][1] == 0.0);
  s = d.status_when([](const json& j) { return j["devices"]["motor_driver"]["reconnect_attempts"].get<int>() >= 2; });
  CHECK(s["devices"]["motor_driver"]["reconnect_attempts"].get<int>() >= 2);
  const std::int64_t steps_while_gone = steps_of(s);
  over_steps(d, 3, [&](const json& j) { CHECK(steps_of(j) >= steps_while_gone); });

  REQUIRE(d.ask(R"({"request":"fault","device":"motor_driver","fault":"none"})")["ok"] == true);
  s = d.status_when(
      [&](const json& j) {
        return j["devices"]["motor_driver"]["open"] == true &&
               j["devices"]["motor_driver"]["connection"].get<int>() > connection &&
               j["devices"]["simulated_robot"]["serial_timed_out"] == false;
      },
      std::chrono::seconds(60));
  CHECK(s["devices"]["motor_driver"]["open"] == true);
  CHECK(s["devices"]["motor_driver"]["connection"].get<int>() > connection);
  CHECK(s["devices"]["simulated_robot"]["serial_timed_out"] == false);
  check_kept_period(s);
  CHECK(d.stop() == 0);
}

namespace {

// A simulated Sabertooth in the test process, on the far side of a UNIX
// socket: corvidd drives it as it would the real one, and it lives on when
// corvidd is killed.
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
  float motor(int output) {
    std::lock_guard<std::mutex> lock(mutex_);
    return output == 1 ? device_.motor1() : device_.motor2();
  }
  bool timed_out() {
    std::lock_guard<std::mutex> lock(mutex_);
    return device_.timed_out();
  }
  template <typename Predicate>
  bool wait_for(Predicate done, std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (!done()) {
      if (std::chrono::steady_clock::now() > until) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return true;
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

TEST_CASE("SIGTERM and SIGINT write the stop; after SIGKILL the Sabertooth stops by its serial timeout") {
  const std::string config = replace(explore_config(), "port = \"/dev/ttyO0\"", "port = \"PORT\"");
  for (int sig : {SIGTERM, SIGINT, SIGKILL}) {
    INFO("signal " << sig);
    const auto dir = scratch_dir("faults_signal_" + std::to_string(sig));
    RemoteSabertooth tracks(dir / "sabertooth.sock");
    SimDaemon d(dir, replace(config, "PORT", tracks.port()), {"--real-motor-driver"});
    // Driving: exploration has commanded some motion.
    REQUIRE(
        tracks.wait_for([&] { return tracks.motor(1) != 0.0F || tracks.motor(2) != 0.0F; }, std::chrono::seconds(60)));
    d.child->signal(sig);
    const int code = d.child->wait(std::chrono::seconds(20));
    if (sig == SIGKILL) {
      CHECK(code == 128 + SIGKILL);
      // Nothing told the driver to stop; the timeout corvidd set at start
      // (timeout_s = 1.0) does.
      CHECK(tracks.wait_for([&] { return tracks.timed_out(); }, std::chrono::seconds(5)));
      CHECK(tracks.motor(1) == 0.0F);
      CHECK(tracks.motor(2) == 0.0F);
    } else {
      CHECK(code == 0);
      // Stopped by command, well before any timeout.
      CHECK_FALSE(tracks.timed_out());
      CHECK(tracks.motor(1) == 0.0F);
      CHECK(tracks.motor(2) == 0.0F);
      CHECK_THAT(d.log(), Catch::Contains("tracks stopped"));
    }
  }
}

TEST_CASE("a stalled loop stops feeding the systemd watchdog, and feeding resumes with the loop") {
  const auto dir = scratch_dir("faults_watchdog");
  // 0.4 s: corvidd feeds it every 0.2 s.
  SimDaemon d(dir, explore_config(), {}, {"WATCHDOG_USEC=400000"});
  auto watchdog_times = [&] {
    std::vector<std::chrono::steady_clock::time_point> at;
    for (const auto& m : d.notify.messages)
      if (m.text.find("WATCHDOG=1") != std::string::npos) at.push_back(m.at);
    return at;
  };
  d.notify.wait_for("no such message", std::chrono::milliseconds(1200));
  REQUIRE(watchdog_times().size() >= 3);
  const auto stalled_at = std::chrono::steady_clock::now();
  REQUIRE(d.ask(R"({"request":"fault","device":"loop","fault":"stall","ms":1500})")["ok"] == true);
  d.notify.wait_for("no such message", std::chrono::milliseconds(2500));
  const auto at = watchdog_times();
  // The longest silence covers the stall: systemd would have killed us.
  std::chrono::steady_clock::duration longest{};
  std::size_t after_gap = 0;
  for (std::size_t i = 1; i < at.size(); ++i) {
    if (at[i] - at[i - 1] > longest && at[i - 1] >= stalled_at - std::chrono::milliseconds(300)) {
      longest = at[i] - at[i - 1];
      after_gap = at.size() - i;
    }
  }
  CHECK(longest >= std::chrono::milliseconds(1300));
  // And it is fed again once the loop runs.
  CHECK(after_gap >= 2);
  // The step that started late says so (simulated time does not see the
  // stall; the wall clock it is paced to does).
  const json s = d.status();
  CHECK(s["loop"]["jitter_us"]["max"].get<std::int64_t>() >= 1'000'000);
  CHECK(d.stop() == 0);
}

TEST_CASE("killed at random points while saving models and appending frames, nothing complete is lost") {
  const auto dir = scratch_dir("faults_kill");
  Rng rng(11);
  // One life of a child: `work(ready)` runs until killed, calling ready()
  // once it is under way (a child under an emulator needs a while to get
  // going), and is killed at a random point after that.
  auto life = [&](auto work, int max_delay_us) {
    int pipe_fds[2];
    REQUIRE(::pipe(pipe_fds) == 0);
    const pid_t pid = ::fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      ::close(pipe_fds[0]);
      bool told = false;
      work([&] {
        if (!told) (void)!::write(pipe_fds[1], "r", 1);
        told = true;
      });
      ::_exit(5);
    }
    ::close(pipe_fds[1]);
    pollfd p{pipe_fds[0], POLLIN, 0};
    REQUIRE(::poll(&p, 1, 60000) == 1);
    ::close(pipe_fds[0]);
    std::this_thread::sleep_for(std::chrono::microseconds(rng.below(static_cast<std::uint64_t>(max_delay_us))));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    return status;
  };
  SECTION("model saves") {
    const std::string path = (dir / "model.bin").string();
    Rng weights(5);
    const ForwardModel a = ForwardModel::random(8, weights);
    const ForwardModel b = ForwardModel::random(12, weights);
    ModelMetadata ma, mb;
    ma.sample_count = 1;
    mb.sample_count = 2;
    REQUIRE(save_model(path, a, ma).ok());
    int saw_new = 0;
    for (int cycle = 0; cycle < 40; ++cycle) {
      const int status = life(
          [&](auto ready) {
            for (int i = 0;; ++i) {
              (void)save_model(path, i % 2 == 0 ? b : a, i % 2 == 0 ? mb : ma);
              ready();
            }
          },
          15000);
      REQUIRE(WIFSIGNALED(status));
      auto loaded = load_model(path);
      REQUIRE(loaded.ok());
      const std::uint64_t which = loaded->metadata.sample_count;
      REQUIRE((which == 1 || which == 2));
      CHECK(loaded->ensemble.hidden() == (which == 1 ? 8 : 12));
      saw_new += which == 2 ? 1 : 0;
    }
    // Both outcomes happen: the kills really landed during saves.
    CHECK(saw_new > 0);
    CHECK(saw_new < 40);
  }
  SECTION("log appends") {
    const std::string log = (dir / "experience").string();
    // The directory exists before the first child could be killed.
    REQUIRE(ExperienceLogWriter::open(log, {}).ok());
    std::uint64_t survived = 0;
    for (int cycle = 0; cycle < 40; ++cycle) {
      const int status = life(
          [&](auto ready) {
            // As corvidd after a crash: reopen (cutting any torn tail), go on.
            LogOptions small;
            small.segment_bytes = 16 * 1024;  // rotations happen too
            auto writer = ExperienceLogWriter::open(log, small);
            if (!writer) ::_exit(3);
            for (auto i = static_cast<int>(survived);; ++i) {
              if (!(*writer)->append(record_at(1000 + i, i))) ::_exit(4);
              ready();
            }
          },
          8000);
      REQUIRE(WIFSIGNALED(status));
      auto reader = ExperienceLogReader::open(log);
      REQUIRE(reader.ok());
      ExperienceRecord r;
      std::uint64_t n = 0;
      bool in_order = true;
      while (reader->next(r)) {
        in_order = in_order && r.frame.timestamp_ms == 1000 + static_cast<std::int64_t>(n);
        ++n;
      }
      REQUIRE(in_order);
      // Every record a previous life completed is still there.
      REQUIRE(n >= survived);
      survived = n;
    }
    CHECK(survived > 100);
  }
}

TEST_CASE("a full state directory degrades logging, not control, and logging recovers when space returns") {
  const auto dir = scratch_dir("faults_disk");
  const fs::path state = dir / "state";
  fs::create_directories(state);
  // A small tmpfs where we may mount one (root); otherwise an injected write
  // error through the file-size limit.
  const bool tmpfs = ::geteuid() == 0 && ::mount("tmpfs", state.c_str(), "tmpfs", 0, "size=512k") == 0;
  struct Unmount {
    bool mounted;
    fs::path path;
    ~Unmount() {
      if (mounted) ::umount2(path.c_str(), MNT_DETACH);
    }
  } unmount{tmpfs, state};
  SimDaemon d(dir, explore_config());
  json s = d.status_when([](const json& j) { return j["experience_log"]["frames"].get<int>() > 10; });
  REQUIRE(s["experience_log"]["frames"].get<int>() > 10);
  const fs::path filler = state / "filler";
  if (tmpfs) {
    std::ofstream out(filler, std::ios::binary);
    const std::string block(4096, 'x');
    while (out.write(block.data(), static_cast<std::streamsize>(block.size()))) {
    }
  } else {
    rlimit limit{1, 1};
    REQUIRE(::prlimit(d.child->pid(), RLIMIT_FSIZE, &limit, nullptr) == 0);
  }
  INFO((tmpfs ? "tmpfs" : "RLIMIT_FSIZE"));
  s = d.status_when([](const json& j) { return j["experience_log"]["degraded"] == true; });
  REQUIRE(s["experience_log"]["degraded"] == true);
  const std::int64_t steps_full = steps_of(s);
  s = d.status_when([](const json& j) { return j["experience_log"]["errors"].get<int>() > 20; });
  CHECK(s["experience_log"]["errors"].get<int>() > 20);
  // Control carries on: steps, motion, its period.
  CHECK(steps_of(s) > steps_full + 10);
  CHECK(s["last_step"]["halted"] == false);
  check_kept_period(s);

  if (tmpfs) {
    fs::remove(filler);
  } else {
    rlimit limit{RLIM_INFINITY, RLIM_INFINITY};
    REQUIRE(::prlimit(d.child->pid(), RLIMIT_FSIZE, &limit, nullptr) == 0);
  }
  const int frames = s["experience_log"]["frames"].get<int>();
  s = d.status_when([&](const json& j) {
    return j["experience_log"]["degraded"] == false && j["experience_log"]["frames"].get<int>() > frames + 10;
  });
  CHECK(s["experience_log"]["degraded"] == false);
  CHECK(s["experience_log"]["frames"].get<int>() > frames + 10);
  CHECK(d.stop() == 0);
  const std::string log = d.log();
  if (tmpfs) {
    CHECK_THAT(log, Catch::Contains("experience log degraded") && Catch::Contains("No space left on device"));
    CHECK_THAT(log, Catch::Contains("experience log recovered"));
  }
  // Every frame that was logged reads back.
  auto reader = ExperienceLogReader::open((state / "experience").string());
  REQUIRE(reader.ok());
  ExperienceRecord r;
  int read = 0;
  while (reader->next(r)) ++read;
  CHECK(read >= frames + 10);
}

TEST_CASE("corrupt, truncated, wrong-version and non-finite state files are refused and left untouched") {
  const auto dir = scratch_dir("faults_files");
  const fs::path state = dir / "state";
  fs::create_directories(state / "experience");
  Rng rng(9);
  const ForwardModel good = ForwardModel::random(6, rng);
  ModelMetadata meta;
  meta.sample_count = 77;
  std::vector<std::uint8_t> bytes = serialize_model(good, meta);

  struct Case {
    std::string name;
    std::vector<std::uint8_t> current;  // model.bin
    std::string refusal;
  };
  std::vector<Case> cases;
  {
    auto flipped = bytes;
    flipped[100] ^= 0x10U;
    cases.push_back({"bit flip", flipped, "checksum mismatch"});
  }
  cases.push_back({"truncated", std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + 60), "truncated"});
  {
    auto version = bytes;
    version[8] = 9;
    store_u32(version.data() + version.size() - 4, crc32_of(version.data(), version.size() - 4));
    cases.push_back({"wrong version", version, "format version 9"});
  }
  {
    ForwardModel broken = good;
    broken.output_weights()(2, 3) = std::numeric_limits<float>::quiet_NaN();
    cases.push_back({"NaN weights", serialize_model(broken, meta), "not finite"});
  }
  std::vector<std::uint8_t> future_segment;
  {
    auto writer = ExperienceLogWriter::open((dir / "sample").string(), {});
    REQUIRE(writer.ok());
    REQUIRE((*writer)->append(record_at(1000, 1)).ok());
    writer->reset();
    for (const auto& e : fs::directory_iterator(dir / "sample")) future_segment = read_bytes(e.path());
    REQUIRE(future_segment.size() > 32);
    future_segment[8] = 9;
    store_u32(future_segment.data() + 28, crc32_of(future_segment.data(), 28));
  }
  for (const Case& c : cases) {
    INFO(c.name);
    write_bytes(state / "model.bin", c.current);
    ModelMetadata prev_meta;
    prev_meta.sample_count = 55;
    REQUIRE(save_model((state / "model.prev.bin").string(), good, prev_meta).ok());
    // A log segment that is not one, and one from a future version.
    const std::vector<std::uint8_t> garbage(200, 0x5A);
    write_bytes(state / "experience" / "experience-0000000001.log", garbage);
    write_bytes(state / "experience" / "experience-0000000002.log", future_segment);

    SimDaemon d(dir, explore_config());
    const json model = d.ask(R"({"request":"model_info"})");
    // The previous model, not the broken one, drives.
    CHECK(model["sample_count"] == 55);
    CHECK(d.stop() == 0);
    const std::string log = d.log();
    CHECK_THAT(log, Catch::Contains("model.bin") && Catch::Contains(c.refusal) && Catch::Contains("not used"));
    // Refused, never overwritten or deleted: a person can look at it.
    CHECK(read_bytes(state / "model.bin") == c.current);
    CHECK_THAT(log, Catch::Contains("experience-0000000001.log: not a corvid experience log"));
    CHECK_THAT(log, Catch::Contains("experience-0000000002.log: format version 9, this build reads version"));
    CHECK(read_bytes(state / "experience" / "experience-0000000001.log.corrupt") == garbage);
    CHECK(read_bytes(state / "experience" / "experience-0000000002.log.corrupt") == future_segment);
    fs::remove_all(state / "experience");
    fs::create_directories(state / "experience");
  }
}

TEST_CASE("a flood of clients and malformed or endless requests leaves memory bounded and the loop unaffected") {
  const auto dir = scratch_dir("faults_flood");
  SimDaemon d(dir, explore_config());
  auto rss_kib = [&] {
    std::ifstream in("/proc/" + std::to_string(d.child->pid()) + "/status");
    std::string line;
    while (std::getline(in, line))
      if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
    return 0L;
  };
  d.status_when([](const json& j) { return steps_of(j) > 20; });
  const long rss_before = rss_kib();
  const std::int64_t steps_before = steps_of(d.status());
  int refused = 0, answered = 0, cut_off = 0;
  for (int round = 0; round < 3; ++round) {
    std::vector<std::unique_ptr<Client>> flood;
    for (int i = 0; i < 40; ++i) flood.push_back(std::make_unique<Client>(dir / "control.sock"));
    for (std::size_t i = 0; i < flood.size(); ++i) {
      Client& c = *flood[i];
      if (!c.connected()) continue;
      if (i % 4 == 0) {
        // An endless line: answered once and hung up on.
        const json reply = c.ask(std::string(64 * 1024, '{'));
        if (reply.is_object() && reply.value("error", "").find("longer than") != std::string::npos) ++cut_off;
        if (reply.is_object() && reply.value("error", "") == "too many clients") ++refused;
        continue;
      }
      for (int k = 0; k < 20; ++k) {
        const json reply = c.ask(k % 2 == 0 ? "\x01\x02garbage" : R"({"request":"set_goal","goal":42})");
        if (reply.is_object() && reply.value("error", "") == "too many clients") {
          ++refused;
          break;
        }
        if (reply.is_object() && reply["ok"] == false) ++answered;
      }
    }
  }
  INFO("refused " << refused << ", answered " << answered << ", cut off " << cut_off);
  CHECK(refused > 0);
  CHECK(answered > 1000);
  CHECK(cut_off > 10);
  // The daemon's own client still works, and the robot kept going.
  const json s = d.status();
  REQUIRE(s.value("ok", false));
  CHECK(steps_of(s) > steps_before);
  check_kept_period(s);
  // Under an emulator the RSS is the emulator's; AddressSanitizer holds
  // freed memory in quarantine on purpose.
  if (!under_emulator() && !kSanitized) {
    const long growth = rss_kib() - rss_before;
    INFO("RSS grew by " << growth << " KiB");
    CHECK(growth < 2048);
  }
  CHECK(d.stop() == 0);
}

TEST_CASE("corvidd reports a suspect sonar once when it starts, shows it in status, and a new model ends it once") {
  const auto dir = scratch_dir("faults_suspect");
  fs::create_directories(dir / "state");
  Rng rng(5);
  REQUIRE(save_model((dir / "state" / "model.bin").string(), ForwardModel::random(8, rng), {}));
  REQUIRE(save_model((dir / "state" / "model.prev.bin").string(), ForwardModel::random(6, rng), {}));
  // A random model misses by decimetres; judged against a one-step
  // baseline at the sonar's own 1 cm resolution, the sonars it watches are
  // soon suspect: the robot's model, not its sonars, is what is wrong here,
  // but the daemon's side (log, status, a model swap) is the same.
  std::string config = replace(explore_config(), "fault_detection = false", "fault_detection = true");
  config = replace(config, "fault_warmup_steps = 300", "fault_warmup_steps = 1");
  // Never cleared by the monitor here: only the model swap may end it.
  config = replace(config, "fault_clear_after_steps = 30", "fault_clear_after_steps = 1000000");
  SimDaemon d(dir, config, {}, {}, "max");
  const json before = d.status_when([](const json& j) { return !j["fault_detection"]["suspect"].empty(); });
  REQUIRE_FALSE(before["fault_detection"]["suspect"].empty());
  CHECK(before["fault_detection"]["model_changes"] == 0);
  const int sonar = before["fault_detection"]["suspect"][0].get<int>();
  CHECK(before["devices"]["sonars"][sonar]["suspect"] == true);
  const std::string started = "sonar " + std::to_string(sonar) + " suspect: ";
  const std::string ended = "sonar " + std::to_string(sonar) + " no longer suspect";
  // The log writer drains the loop's reports on its own thread, after status saw them.
  auto logged = [&](const std::string& line) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (count_of(d.log(), line) == 0 && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return count_of(d.log(), line);
  };
  REQUIRE(logged(started) >= 1);
  // A hundred steps later it is still suspect and was told once.
  const auto steps = before["steps"].get<std::int64_t>();
  const json later = d.status_when([&](const json& j) { return j["steps"].get<std::int64_t>() > steps + 100; });
  const json& still = later["fault_detection"]["suspect"];
  CHECK(std::find(still.begin(), still.end(), json(sonar)) != still.end());
  CHECK(count_of(d.log(), started) == 1);
  CHECK(count_of(d.log(), ended) == 0);
  // For a person: the sonar's line and the faults.
  const std::string summary = output_of({CORVIDCTL_PATH, "--socket", (dir / "control.sock").string(), "status"});
  CHECK_THAT(summary, Catch::Contains(": suspect ") && Catch::Contains("sonar " + std::to_string(sonar) + " suspect"));

  // The previous model takes over: the loop forgets the baselines and the
  // suspicion ends, once.
  REQUIRE(d.ask(R"({"request":"model_rollback"})")["ok"] == true);
  const json after = d.status_when([](const json& j) { return j["fault_detection"]["model_changes"] == 1; });
  CHECK(after["fault_detection"]["model_changes"] == 1);
  REQUIRE(logged(ended) >= 1);
  const std::string log = d.log();
  // Told once each way for this episode: one start before its end (a new
  // episode under the new model may follow, told once again).
  const std::string first_episode = log.substr(0, log.find(ended));
  CHECK(count_of(first_episode, started) == 1);
  CHECK(count_of(log, ended) <= count_of(log, started));
  CHECK(d.stop() == 0);
}
