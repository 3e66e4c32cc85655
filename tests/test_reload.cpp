// Reload on the running daemon: every key a reload applies reaches the
// thread that uses it (seen in corvidctl status), a key that needs a
// restart is refused by name with its running value kept, and the
// command line's overrides never make a reload fail.
#include "config.hpp"

#include "daemon_harness.hpp"
#include "test_paths.hpp"
#include "test_support.hpp"

#include <catch2/catch.hpp>

#include <csignal>
#include <set>

using namespace corvid;
using namespace corvid::test;
namespace fs = std::filesystem;

namespace {

// Every runtime key of the shipped file, changed to another valid value.
std::string every_runtime_key_changed() {
  std::string t = shipped_config();
  const std::vector<std::pair<std::string, std::string>> edits{
      {"deadband = 0.02", "deadband = 0.05"},
      {"max_power = 1.0", "max_power = 0.3"},
      {"forward_acceleration = 1.0", "forward_acceleration = 0.8"},
      {"turn_acceleration = 2.0", "turn_acceleration = 1.5"},
      {"mode = \"curriculum\"", "mode = \"explore\""},
      {"goal = \"hold_distance\"", "goal = \"keep_forward_distance\""},
      {"epsilon = 0.0", "epsilon = 0.2"},
      {"horizon = 2", "horizon = 1"},
      {"stop_margin_m = 0.30", "stop_margin_m = 0.35"},
      {"side_offset_m = 0.10", "side_offset_m = 0.12"},
      {"slow_down_m = 0.40", "slow_down_m = 0.45"},
      {"slow_speed = 0.10", "slow_speed = 0.08"},
      {"hold_distance_m = 1.0", "hold_distance_m = 0.9"},
      {"forward_distance_m = 0.8", "forward_distance_m = 0.7"},
      {"no_echo_hold_s = 1.5", "no_echo_hold_s = 1.0"},
      {"memory_timeout_s = 10.0", "memory_timeout_s = 8.0"},
      {"memory_points = 128", "memory_points = 96"},
      {"memory_side_margin_m = 0.05", "memory_side_margin_m = 0.06"},
      {"memory_turn_margin_m = 0.03", "memory_turn_margin_m = 0.04"},
      {"inside_minimum_answer_m = 0.19", "inside_minimum_answer_m = 0.17"},
      {"turn_lookahead_s = 0.7", "turn_lookahead_s = 0.8"},
      {"back_over_trail_s = 0.0", "back_over_trail_s = 60.0"},
      {"back_evidence_s = 30.0", "back_evidence_s = 10.0"},
      {"memory_drift_share = 0.1", "memory_drift_share = 0.2"},
      {"ground_ages_standing = false", "ground_ages_standing = true"},
      {"escape_trail_s = 30.0", "escape_trail_s = 20.0"},
      {"escape_after_s = 3.0", "escape_after_s = 5.0"},
      {"stall_detection = true", "stall_detection = false"},
      {"level_weights = [1.0, 2.0, 3.0, 4.0]", "level_weights = [1.0, 3.0]"},
      {"fault_detection = false", "fault_detection = true"},
      {"fault_warmup_steps = 300", "fault_warmup_steps = 200"},
      {"fault_suspect_z2 = 4.0", "fault_suspect_z2 = 5.0"},
      {"fault_clear_z2 = 1.5", "fault_clear_z2 = 1.0"},
      {"fault_suspect_after_steps = 5", "fault_suspect_after_steps = 8"},
      {"fault_clear_after_steps = 30", "fault_clear_after_steps = 40"},
      {"mode = \"uniform\"", "mode = \"progress\""},
      {"uniform_floor = 0.2", "uniform_floor = 0.3"},
      {"babble_flip_probability = 0.01", "babble_flip_probability = 0.02"},
      {"babble_speed = 0.6", "babble_speed = 0.5"},
      {"babble_reverse_below_m = 0.25", "babble_reverse_below_m = 0.3"},
      {"babble_turn_away_below_m = 0.45", "babble_turn_away_below_m = 0.5"},
      {"explore_steps = 100", "explore_steps = 50"},
      {"epsilon = 0.5", "epsilon = 0.4"},
      {"goal_every_steps = 100", "goal_every_steps = 60"},
      {"hidden_sizes = [2, 4, 6, 8, 10, 12, 14, 16]", "hidden_sizes = [2, 4]"},
      {"restarts = 3", "restarts = 2"},
      {"max_iterations = 2000", "max_iterations = 500"},
      {"train_every_frames = 1000", "train_every_frames = 800"},
      {"verify_pairs = 300", "verify_pairs = 200"},
      {"min_pairs = 100", "min_pairs = 80"},
      {"max_frames = 20000", "max_frames = 10000"},
      {"change_inputs = false", "change_inputs = true"},
      {"history_frames = 2", "history_frames = 3"},
      {"loss = \"squared\"", "loss = \"huber\""},
      {"huber_delta_m = 0.02", "huber_delta_m = 0.03"},
      {"skip_no_echo = false", "skip_no_echo = true"},
      {"warm_start_pairs = 400", "warm_start_pairs = 500"},
      {"full_selection_every_frames = 10000", "full_selection_every_frames = 5000"},
      {"full_selection_after_rejections = 2", "full_selection_after_rejections = 3"},
      {"ensemble_members = 1", "ensemble_members = 3"},
      {"spread_penalty = 0.0", "spread_penalty = 0.5"},
      {"level = \"info\"", "level = \"debug\""},
  };
  for (const auto& [from, to] : edits) t = replace(t, from, to);
  return t;
}

std::set<std::string> keys_of(const json& list) {
  std::set<std::string> out;
  for (const auto& k : list) out.insert(k["key"].get<std::string>());
  return out;
}

}  // namespace

TEST_CASE("a reload applies every runtime key, each visible in status, and refuses a restart-only key by name") {
  const auto dir = scratch_dir("reload");
  // The harness starts corvidd with --state-dir and --socket, as the
  // README's demo does: neither may make a reload fail.
  SimDaemon d(dir, shipped_config());
  const fs::path config = dir / "corvid.toml";

  SECTION("an unchanged file reloads with nothing refused, by SIGHUP and by request") {
    d.child->signal(SIGHUP);
    const json s = d.status_when([](const json& j) { return j["configuration"]["reloads"].get<int>() == 1; });
    CHECK(s["configuration"]["reloads"] == 1);
    const json reply = d.ask(R"({"request":"reload"})");
    CHECK(reply["ok"] == true);
    CHECK(reply["applied"].empty());
    CHECK(reply["refused"].empty());
    // The reload's own refusals (a laptop's "mlockall refused" is not one).
    CHECK_THAT(d.log(), !Catch::Contains("reload refused") && !Catch::Contains("reload: refused"));
  }

  SECTION("every runtime key") {
    const std::string next = every_runtime_key_changed();
    auto expected = parse_config(next, config.string());
    REQUIRE(expected.ok());
    { std::ofstream(config) << next; }
    const json reply = d.ask(R"({"request":"reload"})");
    INFO(reply.dump());
    CHECK(reply["ok"] == true);
    CHECK(reply["refused"].empty());
    std::set<std::string> runtime;
    for (const KeyChange& k : config_keys()) {
      if (k.when != Reload::restart) runtime.insert(k.key);
    }
    CHECK(keys_of(reply["applied"]) == runtime);

    // What the threads hold: the loop's settings once it took them, the
    // trainer's, the logger's level.
    const json s = d.status_when([](const json& j) { return j["configuration"]["loop_pending"] == false; });
    REQUIRE(s["configuration"]["loop_pending"] == false);
    const json values = s["configuration"]["values"];
    const json wanted = config_json(*expected);
    for (const std::string& key : runtime) {
      INFO(key);
      CHECK(values[key] == wanted[key]);
    }
    // Their effect on the robot: explore mode and the goal drive the steps,
    // and no motor output exceeds the new maximum power (30 %; the simulated
    // Sabertooth reports the power it was sent).
    const json later = d.status_when([](const json& j) {
      return j.contains("last_step") && j["last_step"]["mode"] == "explore" &&
             j["last_step"]["goal"] == "keep_forward_distance";
    });
    CHECK(later["mode"] == "explore");
    CHECK(later["epsilon"].get<double>() == Approx(0.2));
    CHECK(later["last_step"]["mode"] == "explore");
    CHECK(later["last_step"]["goal"] == "keep_forward_distance");
    // Twenty steps, and on until the tracks move (exploration may hold
    // still for a while), at most a hundred.
    double largest = 0.0;
    int seen = later["steps"].get<int>();
    for (int i = 0; i < 20 || (largest == 0.0 && i < 100); ++i) {
      const json now = d.status_when([&](const json& j) { return j["steps"].get<int>() > seen; });
      seen = now["steps"].get<int>();
      for (const auto& m : now["devices"]["simulated_robot"]["motor_outputs"]) {
        largest = std::max(largest, std::abs(m.get<double>()));
      }
    }
    CHECK(largest <= 0.3 + 1.0 / 127.0);
    CHECK(largest > 0.0);
    CHECK_THAT(d.log(), Catch::Contains("configuration reloaded from") &&
                            Catch::Contains("applied devices.serial.deadband (applied at the next step)"));
  }

  SECTION("a restart-only key is refused by name, its running value kept, the runtime key beside it applied") {
    {
      std::ofstream(config) << replace(replace(shipped_config(), "period_ms = 300", "period_ms = 400"), "epsilon = 0.0",
                                       "epsilon = 0.3");
    }
    const json reply = d.ask(R"({"request":"reload"})");
    INFO(reply.dump());
    CHECK(reply["ok"] == false);
    CHECK(keys_of(reply["refused"]) == std::set<std::string>{"controller.period_ms"});
    CHECK(reply["refused"][0]["reason"] == "needs a restart");
    CHECK(keys_of(reply["applied"]) == std::set<std::string>{"controller.epsilon"});
    CHECK_THAT(reply["error"].get<std::string>(), Catch::Contains("refused controller.period_ms: needs a restart"));
    const json s = d.status();
    CHECK(s["loop"]["period_ms"] == 300);
    CHECK(s["configuration"]["values"]["controller.period_ms"] == 300);
    CHECK(s["configuration"]["values"]["controller.epsilon"].get<double>() == Approx(0.3));
    CHECK(s["epsilon"].get<double>() == Approx(0.3));
    CHECK_THAT(d.log(), Catch::Contains("reload: refused controller.period_ms: needs a restart"));

    // corvidctl says the same, and fails.
    Child ctl({corvid::test::corvidctl_path(), "--socket", (dir / "control.sock").string(), "reload"}, {},
              dir / "ctl.err", dir / "ctl.out");
    CHECK(ctl.wait(std::chrono::seconds(20)) == 1);
    CHECK_THAT(slurp(dir / "ctl.out"), Catch::Contains("refused controller.period_ms (needs a restart)"));
  }

  SECTION("a file that does not load is refused whole, with its file, line and key") {
    const std::string broken = replace(shipped_config(), "epsilon = 0.0", "epsilon = 7.0");
    { std::ofstream(config) << broken; }
    const json reply = d.ask(R"({"request":"reload"})");
    CHECK(reply["ok"] == false);
    CHECK_THAT(reply["error"].get<std::string>(),
               Catch::Contains("reload refused, running configuration kept: " + config.string() + ":" +
                               std::to_string(line_of(broken, "epsilon = 7.0")) + ": controller.epsilon: "));
    CHECK(d.status()["configuration"]["values"]["controller.epsilon"].get<double>() == 0.0);
  }
  CHECK(d.stop() == 0);
}
