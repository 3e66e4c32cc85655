// What corvidd's state files survive: writers killed mid-save and
// mid-append, a full state directory, and corrupt, truncated, wrong-version
// or non-finite model and log files.
#include "fault_support.hpp"
#include "test_support.hpp"

#include "corvid/experience_log.hpp"
#include "corvid/file_io.hpp"
#include "corvid/model_file.hpp"
#include "corvid/rng.hpp"

#include <sys/mount.h>
#include <sys/resource.h>

using namespace corvid;
using namespace corvid::test;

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
  // Two models told apart by their sample count (1: the old, 2: the new).
  Rng weights(5);
  const ForwardModel a = ForwardModel::random(8, weights);
  const ForwardModel b = ForwardModel::random(12, weights);
  ModelMetadata ma, mb;
  ma.sample_count = 1;
  mb.sample_count = 2;
  SECTION("model saves") {
    const std::string path = (dir / "model.bin").string();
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
  SECTION("model saves cut off part way through their bytes") {
    // RLIMIT_FSIZE stops the child's writes at a byte drawn at random:
    // SIGXFSZ kills it inside the save's write, the bytes before the cut
    // written, as a crash mid-write leaves them (page cache and all). A save
    // that wrote the model in place would leave it torn; the old one must
    // be whole, and the torn bytes must be in a file of their own.
    const std::filesystem::path cut_dir = dir / "cut";
    std::filesystem::create_directories(cut_dir);
    const std::string path = (cut_dir / "model.bin").string();
    REQUIRE(save_model((dir / "sized.bin").string(), b, mb).ok());
    const auto full = static_cast<std::uint64_t>(std::filesystem::file_size(dir / "sized.bin"));
    REQUIRE(save_model(path, a, ma).ok());
    for (int cycle = 0; cycle < 20; ++cycle) {
      const std::uint64_t cut = 1 + rng.below(full - 1);
      INFO("cut after " << cut << " of " << full << " bytes");
      const pid_t pid = ::fork();
      REQUIRE(pid >= 0);
      if (pid == 0) {
        const rlimit limit{static_cast<rlim_t>(cut), static_cast<rlim_t>(cut)};
        if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) ::_exit(3);
        (void)save_model(path, b, mb);
        ::_exit(5);
      }
      int status = 0;
      ::waitpid(pid, &status, 0);
      REQUIRE(WIFSIGNALED(status));
      REQUIRE(WTERMSIG(status) == SIGXFSZ);
      auto loaded = load_model(path);
      REQUIRE(loaded.ok());
      CHECK(loaded->metadata.sample_count == 1U);
      CHECK(loaded->ensemble.hidden() == 8);
      int torn = 0;
      for (const auto& entry : std::filesystem::directory_iterator(cut_dir)) {
        if (entry.path().string() == path) continue;
        CHECK(entry.file_size() == cut);
        ++torn;
        std::filesystem::remove(entry.path());
      }
      CHECK(torn == 1);
    }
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
    for (const auto& e : fs::directory_iterator(dir / "sample")) future_segment = file_bytes(e.path());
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
    CHECK(file_bytes(state / "model.bin") == c.current);
    CHECK_THAT(log, Catch::Contains("experience-0000000001.log: not a corvid experience log"));
    CHECK_THAT(log, Catch::Contains("experience-0000000002.log: format version 9, this build reads version"));
    CHECK(file_bytes(state / "experience" / "experience-0000000001.log.corrupt") == garbage);
    CHECK(file_bytes(state / "experience" / "experience-0000000002.log.corrupt") == future_segment);
    fs::remove_all(state / "experience");
    fs::create_directories(state / "experience");
  }
}
