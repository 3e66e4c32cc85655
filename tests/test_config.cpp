// The configuration's one table of keys: defaults, errors at their own key
// and line, files that cannot be read, the previous release's file, the
// shipped file, the reload classification and the man page.
#include "config.hpp"

#include "daemon_harness.hpp"
#include "test_paths.hpp"
#include "test_support.hpp"

#include <catch2/catch.hpp>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <set>

using namespace corvid;
using namespace corvid::test;
namespace fs = std::filesystem;

namespace {

std::string data_file(const std::string& name) {
  return slurp(fs::path(corvid::test::test_data_dir()) / name);
}

// The error for `text`, which must not load.
std::string error_of(const std::string& text) {
  auto c = parse_config(text, "t.toml");
  REQUIRE_FALSE(c.ok());
  return c.error();
}

std::string at_line(const std::string& text, const std::string& needle) {
  return "t.toml:" + std::to_string(line_of(text, needle)) + ": ";
}

}  // namespace

TEST_CASE("an empty file is the defaults, and the shipped file writes every default out") {
  auto empty = parse_config("", "empty.toml");
  REQUIRE(empty.ok());
  auto shipped = parse_config(shipped_config(), "corvid.toml");
  REQUIRE(shipped.ok());
  // The shipped file is the defaults, spelled out: a user reads the value
  // a key left out would take.
  CHECK(config_json(*shipped) == config_json(*empty));
  CHECK(std::count(shipped->origins.begin(), shipped->origins.end(), KeyOrigin::file) ==
        static_cast<std::ptrdiff_t>(config_keys().size()));
  CHECK(std::count(empty->origins.begin(), empty->origins.end(), KeyOrigin::default_value) ==
        static_cast<std::ptrdiff_t>(config_keys().size()));
  CHECK(empty->planner.safety.no_echo_hold_s == SafetyParams{}.no_echo_hold_s);
  CHECK(empty->learning.max_frames == 20000);
  CHECK(empty->i2c_timeout_ms == 10);
}

TEST_CASE("the shipped file marks exactly the keys a reload applies [runtime]") {
  // Each key belongs to the comment block above it (keys in a row share one).
  std::istringstream lines(shipped_config());
  std::string table, block, line;
  bool block_closed = false;
  std::map<std::string, bool> marked;
  while (std::getline(lines, line)) {
    if (line.rfind("#", 0) == 0) {
      if (block_closed) block.clear();
      block_closed = false;
      block += line + "\n";
    } else if (line.rfind("[", 0) == 0) {
      table = line.substr(1, line.find(']') - 1);
      block.clear();
    } else if (line.find(" = ") != std::string::npos) {
      block_closed = true;
      marked[table + "." + line.substr(0, line.find(" = "))] = block.find("[runtime]") != std::string::npos;
    } else {
      block.clear();
    }
  }
  for (const KeyChange& k : config_keys()) {
    INFO(k.key);
    REQUIRE(marked.count(k.key) == 1);
    CHECK(marked[k.key] == (k.when != Reload::restart));
  }
  CHECK(marked.size() == config_keys().size());
}

TEST_CASE("the previous release's file loads, the keys added since taking their defaults") {
  const std::string previous = data_file("corvid-previous.toml");
  CHECK_THAT(previous, !Catch::Contains("max_frames") && !Catch::Contains("timeout_ms") &&
                           !Catch::Contains("ensemble_members") && !Catch::Contains("spread_penalty"));
  auto c = parse_config(previous, "corvid-previous.toml");
  REQUIRE(c.ok());
  CHECK(c->learning.max_frames == 20000);
  CHECK(c->i2c_timeout_ms == 10);
  CHECK(c->planner.safety.no_echo_hold_s == 1.5F);
  CHECK(c->learning.ensemble_members == 1);
  CHECK(c->planner.spread_penalty == 0.0F);

  // corvidd --check-config says which values were not in the file.
  const auto dir = scratch_dir("config_previous");
  { std::ofstream(dir / "corvid.toml") << previous; }
  Child check({corvid::test::corvidd_path(), "--check-config", (dir / "corvid.toml").string()}, {}, dir / "err.log",
              dir / "out.toml");
  REQUIRE(check.wait(std::chrono::seconds(20)) == 0);
  const std::string out = slurp(dir / "out.toml");
  CHECK_THAT(out, Catch::Contains("\ntimeout_ms = 10  # default\n"));
  CHECK_THAT(out, Catch::Contains("\nmax_frames = 20000  # default\n"));
  CHECK_THAT(out, Catch::Contains("\n[safety]\nno_echo_hold_s = 1.5  # default\n"));
  CHECK_THAT(out, Catch::Contains("\nensemble_members = 1  # default\n"));
  CHECK_THAT(out, Catch::Contains("\nspread_penalty = 0.0  # default\n"));
  CHECK_THAT(out, Catch::Contains("\n[exploration]\nmode = \"uniform\"  # default\n"));
  CHECK_THAT(out, Catch::Contains("\nlevel_weights = [1.0, 2.0, 3.0, 4.0]  # default\n"));
  CHECK_THAT(out, Catch::Contains("\nfault_detection = false  # default\n"));
  CHECK_THAT(out, Catch::Contains("\nexternal_timeout = false  # default\n"));
  CHECK_THAT(out, Catch::Contains("\nmemory_points = 128  # default\n"));
  CHECK_THAT(out, Catch::Contains("\nidle_timeout_s = 10  # default\n"));
  CHECK_THAT(out, Catch::Contains("\nchange_inputs = false  # default\n"));
  CHECK_THAT(out, Catch::Contains("\nhistory_frames = 2  # default\n"));
  CHECK_THAT(out, Catch::Contains("\narm_at_boot = false  # default\n"));
  // The three, the heading, the 16 ensemble, exploration, fault-detection,
  // level-weight and external-timeout keys, the idle timeout, the 5
  // obstacle-memory keys, learning.change_inputs, the driven trail's
  // safety.back_over_trail_s and learning.loss, huber_delta_m,
  // skip_no_echo, warm_start_pairs and history_frames,
  // controller.arm_at_boot, the escape's safety.escape_trail_s and
  // escape_after_s, safety.stall_detection and
  // safety.inside_minimum_answer_m, safety.back_evidence_s,
  // safety.memory_drift_share and safety.ground_ages_standing, and
  // learning.full_selection_every_frames and full_selection_after_rejections
  // added since.
  CHECK(std::count(out.begin(), out.end(), '#') == 4 + 17 + 5 + 1 + 1 + 5 + 1 + 2 + 1 + 1 + 3 + 2);
  CHECK_THAT(out, Catch::Contains("\naddresses = [0x70, 0x71, 0x72, 0x73, 0x74, 0x75, 0x76, 0x77]\n"));
  // What it prints loads again to the same values.
  auto again = parse_config(out, "out.toml");
  REQUIRE(again.ok());
  CHECK(config_json(*again) == config_json(*c));
}

TEST_CASE("command-line overrides are marked as such in the effective configuration") {
  auto c = parse_config(shipped_config(), "corvid.toml");
  REQUIRE(c.ok());
  apply_overrides(*c, {"/tmp/state", ""});
  const std::string d = describe(*c);
  CHECK_THAT(d, Catch::Contains("\nstate_directory = \"/tmp/state\"  # command line\n"));
  CHECK_THAT(d, Catch::Contains("\nsocket = \"/run/corvid/control.sock\"\n"));
}

TEST_CASE("each sonar and motor-driver setting's error points at its own key and line") {
  const std::string good = shipped_config();
  struct Case {
    std::string from, to, key, says;
  };
  const std::vector<Case> cases{
      {"ranging_ms = 70", "ranging_ms = 60", "devices.i2c.ranging_ms", "expected an integer, 66 to 1000, not 60"},
      {"0x76, 0x77]", "0x76, 0x70]", "devices.i2c.addresses", "sonars 0 and 7 share address 0x70"},
      {"[[0, 2, 4, 6], [1, 3, 5, 7]]", "[[0, 2, 4, 6], [1, 3, 5]]", "devices.i2c.firing_groups",
       "sensor 7 is in no firing group"},
      {"[[0, 2, 4, 6], [1, 3, 5, 7]]", "[[0, 2, 4, 6], [1, 3, 5, 9]]", "devices.i2c.firing_groups",
       "expected an array of arrays of sensor positions 0 to 7"},
      {"failures_before_failed = 3", "failures_before_failed = 0", "devices.i2c.failures_before_failed",
       "expected an integer, 1 to 1000, not 0"},
      {"reprobe_every_steps = 10", "reprobe_every_steps = 0", "devices.i2c.reprobe_every_steps",
       "expected an integer, at least 1, not 0"},
      {"timeout_ms = 10", "timeout_ms = 5000", "devices.i2c.timeout_ms", "expected an integer, 10 to 1000, not 5000"},
      {"mixed = false", "mixed = true\nprotocol = \"simplified\"", "devices.serial.mixed",
       "mixed mode needs packetized serial"},
      {"timeout_s = 1.0", "timeout_s = 0.2", "devices.serial.timeout_s", "must exceed the 0.3 s control step"},
      {"left_motor = 1", "left_motor = 3", "devices.serial.left_motor", "expected an integer, 1 to 2, not 3"},
      {"max_power = 1.0", "max_power = 0.0", "devices.serial.max_power", "expected a number, more than 0.0"},
  };
  for (const Case& k : cases) {
    INFO(k.to);
    std::string text = replace(good, k.from, k.to);
    if (k.to.find("protocol") != std::string::npos) text = replace(text, "protocol = \"packetized\"\n", "");
    const std::string first_line = k.to.substr(0, k.to.find('\n'));
    CHECK_THAT(error_of(text), Catch::StartsWith(at_line(text, first_line) + k.key + ": ") && Catch::Contains(k.says));
  }
}

TEST_CASE("addresses are range-checked as written, before narrowing, at the item's own line") {
  // The shipped file has the array on one line; spread over lines, the
  // error names the line of the item at fault.
  const std::string text =
      replace(shipped_config(), "addresses = [0x70, 0x71, 0x72,", "addresses = [0x70,\n0x171, 0x72,");
  CHECK(error_of(text) == at_line(text, "0x171") +
                              "devices.i2c.addresses: expected an array of 8 integers, each 0x70 to 0x7f; item 1 is "
                              "369 (0x171)");
}

TEST_CASE("every problem of a file is listed, in the file's order") {
  std::string text = replace(shipped_config(), "baud = 9600", "baud = 9601");
  text = replace(text, "epsilon = 0.0\n", "epsilon = 2.0\nepsilom = 0.1\n");
  const std::string e = error_of(text);
  CHECK(e == at_line(text, "baud = 9601") + "devices.serial.baud: expected one of 2400, 9600, 19200, 38400\n" +
                 at_line(text, "epsilon = 2.0") + "controller.epsilon: expected a number, at least 0.0, at most 1.0, " +
                 "not 2.0\n" + at_line(text, "epsilom") + "controller.epsilom: unknown key");
  const std::string table = replace(shipped_config(), "[robot]", "[robto]");
  CHECK_THAT(error_of(table), Catch::StartsWith(at_line(table, "[robto]")) && Catch::Contains("robto: unknown key"));
  const std::string scalar = "devices = 3\n";
  CHECK(error_of(scalar) == "t.toml:1: devices: expected a table [devices]");
}

TEST_CASE("a configuration file that cannot be read says why") {
  const auto dir = scratch_dir("config_files");
  auto missing = load_config((dir / "nowhere.toml").string());
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error() ==
        (dir / "nowhere.toml").string() + ": cannot open the configuration file: No such file or directory");
  auto directory = load_config(dir.string());
  REQUIRE_FALSE(directory.ok());
  CHECK(directory.error() == dir.string() + ": cannot read the configuration file: Is a directory");

  // Permission denied. Root reads any file, so then the check runs in a
  // child that has become nobody; the file lives in a directory nobody
  // can search, so that it is the file's own mode that refuses.
  const fs::path open_dir = fs::temp_directory_path() / ("corvid-config-" + std::to_string(::getpid()));
  fs::create_directories(open_dir);
  ::chmod(open_dir.c_str(), 0755);
  const fs::path secret = open_dir / "secret.toml";
  { std::ofstream(secret) << shipped_config(); }
  REQUIRE(::chmod(secret.c_str(), 0000) == 0);
  std::string error;
  if (::geteuid() == 0) {
    int pipe_fds[2];
    REQUIRE(::pipe(pipe_fds) == 0);
    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) {
      ::close(pipe_fds[0]);
      std::string what = "could not drop root";
      if (::setgid(65534) == 0 && ::setuid(65534) == 0) {
        auto c = load_config(secret.string());
        what = c.ok() ? "loaded" : c.error();
      }
      (void)!::write(pipe_fds[1], what.data(), what.size());
      ::_exit(0);
    }
    ::close(pipe_fds[1]);
    char buffer[512];
    ssize_t n = 0;
    while ((n = ::read(pipe_fds[0], buffer, sizeof buffer)) > 0) error.append(buffer, static_cast<std::size_t>(n));
    ::close(pipe_fds[0]);
    ::waitpid(child, nullptr, 0);
  } else {
    auto c = load_config(secret.string());
    error = c.ok() ? "loaded" : c.error();
  }
  fs::remove_all(open_dir);
  CHECK(error == secret.string() + ": cannot open the configuration file: Permission denied");
}

TEST_CASE("changed keys are classified from the table; a reload merges the live ones and keeps the rest") {
  auto a = parse_config(shipped_config(), "a");
  auto b = parse_config(
      replace(replace(shipped_config(), "/dev/i2c-3", "/dev/i2c-2"), "max_power = 1.0", "max_power = 0.5"), "b");
  REQUIRE((a.ok() && b.ok()));
  const auto changes = changed_keys(*a, *b);
  REQUIRE(changes.size() == 2);
  CHECK(changes[0].key == "devices.i2c.bus");
  CHECK(changes[0].when == Reload::restart);
  CHECK(changes[1].key == "devices.serial.max_power");
  CHECK(changes[1].when == Reload::next_step);
  CHECK(restart_required(*a, *b) == std::vector<std::string>{"devices.i2c.bus"});
  auto merged = merge_reloadable(*a, *b);
  REQUIRE(merged.ok());
  CHECK(merged->i2c_bus == "/dev/i2c-3");
  CHECK(merged->sabertooth.max_power == 0.5F);
  // The overrides are compared as they run: the same on both sides.
  DaemonConfig running = *a, reread = *a;
  apply_overrides(running, {"/tmp/s", "/tmp/s/control.sock"});
  apply_overrides(reread, {"/tmp/s", "/tmp/s/control.sock"});
  CHECK(changed_keys(running, reread).empty());
  CHECK(changed_keys(running, *a).size() == 2);
}

TEST_CASE("the reference page lists every key with its default and reload behaviour") {
  const std::string page = config_reference();
  CHECK_THAT(page, Catch::StartsWith("corvid.toml(5)\n"));
  for (const KeyChange& k : config_keys()) {
    const std::string key = k.key.substr(k.key.rfind('.') + 1);
    std::string escaped;
    for (char ch : key) escaped += ch == '_' ? std::string("\\_") : std::string(1, ch);
    INFO(k.key);
    CHECK_THAT(page, Catch::Contains("\n*" + escaped + "* = "));
  }
  CHECK_THAT(page, Catch::Contains("\n*no\\_echo\\_hold\\_s* = 1.5\n\tA sonar hearing no echo"));
  CHECK_THAT(page,
             Catch::Contains("Type: number, at least 0.0, at most 60.0; unit: s. Reload: applied at the next step."));
  CHECK_THAT(page, Catch::Contains("\n*period\\_ms* = 300\n"));
  CHECK_THAT(page, Catch::Contains("Reload: needs a restart."));
  CHECK_THAT(page, Catch::Contains("Reload: applied when the next training starts."));
}

TEST_CASE("exploration, fault-detection and level-weight keys load, print, and refuse bad values at their line") {
  std::string text = shipped_config();
  text = replace(text, "mode = \"uniform\"", "mode = \"babble\"");
  text = replace(text, "level_weights = [1.0, 2.0, 3.0, 4.0]", "level_weights = [1, 0.5]");
  text = replace(text, "fault_detection = false", "fault_detection = true");
  text = replace(text, "fault_suspect_z2 = 4.0", "fault_suspect_z2 = 6.0");
  text = replace(text, "babble_speed = 0.6", "babble_speed = 0.4");
  auto c = parse_config(text, "t.toml");
  REQUIRE(c.ok());
  CHECK(c->exploration.kind == ExplorationKind::babble);
  CHECK(c->exploration.babble_speed == 0.4F);
  // Levels past the array's end keep the thesis's weights.
  CHECK(c->planner.level_weights == std::array<float, kMaxPlanDepth>{1.0F, 0.5F, 3.0F, 4.0F});
  CHECK(c->fault_detection.enabled);
  CHECK(c->fault_detection.suspect_above == 6.0F);
  CHECK(c->fault_detection.clear_below == FaultDetectionParams{}.clear_below);
  const std::string d = describe(*c);
  CHECK_THAT(d, Catch::Contains("\nhorizon = 2\nlevel_weights = [1.0, 0.5, 3.0, 4.0]\n"));
  CHECK_THAT(d, Catch::Contains("\nfault_detection = true\n"));
  CHECK_THAT(d, Catch::Contains("\n[exploration]\nmode = \"babble\"\nuniform_floor = 0.2\n"));
  auto again = parse_config(d, "again.toml");
  REQUIRE(again.ok());
  CHECK(config_json(*again) == config_json(*c));
  CHECK(config_json(*c)["exploration.mode"] == "babble");

  const std::string s = shipped_config();
  auto bad = [&](const std::string& from, const std::string& to) {
    const std::string t = replace(s, from, to);
    return std::make_pair(error_of(t), at_line(t, to));
  };
  {
    // Disagreement needs an ensemble's spread: refused with one model,
    // taken with two or more members.
    auto [error, at] = bad("mode = \"uniform\"", "mode = \"disagreement\"");
    CHECK(error == at + "exploration.mode: disagreement needs an ensemble: learning.ensemble_members of at least 2");
    const std::string with_members = replace(replace(s, "mode = \"uniform\"", "mode = \"disagreement\""),
                                             "ensemble_members = 1", "ensemble_members = 3");
    const auto taken = parse_config(with_members, "t.toml");
    REQUIRE(taken.ok());
    CHECK(taken->exploration.kind == ExplorationKind::disagreement);
    auto [unknown, where] = bad("mode = \"uniform\"", "mode = \"curious\"");
    CHECK(unknown == where + "exploration.mode: expected uniform, babble, progress or disagreement");
  }
  {
    auto [error, at] = bad("level_weights = [1.0, 2.0, 3.0, 4.0]", "level_weights = [1.0, -2.0]");
    CHECK(error == at + "controller.level_weights: expected an array of 1 to 4 numbers, each at least 0.0, at most "
                        "1000.0; item 1 is -2.0");
  }
  {
    auto [error, at] = bad("level_weights = [1.0, 2.0, 3.0, 4.0]", "level_weights = [1, 2, 3, 4, 5]");
    CHECK(error ==
          at + "controller.level_weights: expected an array of 1 to 4 numbers, each at least 0.0, at most 1000.0");
  }
  {
    auto [error, at] = bad("level_weights = [1.0, 2.0, 3.0, 4.0]", "level_weights = [nan]");
    CHECK_THAT(error, Catch::StartsWith(at + "controller.level_weights: expected an array"));
  }
  {
    auto [error, at] = bad("fault_suspect_z2 = 4.0", "fault_suspect_z2 = 9.0");
    CHECK(error == at + "safety.fault_suspect_z2: expected a number, more than 0.0, less than 9.0, not 9.0");
  }
  {
    auto [error, at] = bad("fault_detection = false", "fault_detection = 1");
    CHECK(error == at + "safety.fault_detection: expected true or false");
  }
  {
    auto [error, at] = bad("fault_clear_z2 = 1.5", "fault_clear_z2 = 4.0");
    CHECK(error == at + "safety.fault_clear_z2: expected less than safety.fault_suspect_z2 (4.0)");
  }
  {
    auto [error, at] = bad("babble_turn_away_below_m = 0.45", "babble_turn_away_below_m = 0.2");
    CHECK(error == at + "exploration.babble_turn_away_below_m: expected at least babble_reverse_below_m (0.25)");
  }
  {
    auto [error, at] = bad("fault_warmup_steps = 300", "fault_warmup_steps = 0");
    CHECK(error == at + "safety.fault_warmup_steps: expected an integer, at least 1, not 0");
  }

  const std::string page = config_reference();
  CHECK_THAT(page, Catch::Contains("\n*level\\_weights* = [1.0, 2.0, 3.0, 4.0]\n"));
  CHECK_THAT(page, Catch::Contains("Type: array of 1 to 4 numbers, each at least 0.0, at most 1000.0. Reload: applied "
                                   "at the next step."));
  CHECK_THAT(page, Catch::Contains("\n## [exploration]\n\n*mode* = \"uniform\"\n"));
  CHECK_THAT(page, Catch::Contains("needs learning.ensemble\\_members > 1."));
  CHECK_THAT(page, Catch::Contains("\n*fault\\_detection* = false\n"));
}

TEST_CASE("min_pairs + verify_pairs is summed without overflowing int") {
  // Each at the rows' limit, INT_MAX: their sum is 4294967294, above any
  // max_frames, not a negative int that every max_frames passes.
  const std::string text = "[learning]\nverify_pairs = 2147483647\nmin_pairs = 2147483647\nmax_frames = 65536\n";
  CHECK_THAT(error_of(text), Catch::Contains("learning.max_frames: expected at least min_pairs + verify_pairs "
                                             "(4294967294)"));
}

TEST_CASE("learning.max_frames stops where the unit's locked memory would") {
  CHECK(parse_config("[learning]\nmax_frames = 65536\n", "t.toml").ok());
  CHECK_THAT(error_of("[learning]\nmax_frames = 65537\n"),
             Catch::Contains("learning.max_frames") && Catch::Contains("65536"));
}
