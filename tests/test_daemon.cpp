#include "config.hpp"
#include "control_protocol.hpp"
#include "daemon.hpp"

#include "corvid/base64.hpp"
#include "corvid/ensemble.hpp"
#include "corvid/metrics.hpp"
#include "corvid/trainer.hpp"

#include "daemon_harness.hpp"
#include "real_time_bounds.hpp"
#include "test_paths.hpp"
#include "test_support.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <thread>

extern char** environ;

using namespace corvid;
using namespace corvid::test;
namespace fs = std::filesystem;
using nlohmann::json;

TEST_CASE("corvidd --sim: the first steps start on time, however long the start-up took") {
  // The simulated robot's clock is paced against the wall clock from the
  // loop's first step on. Paced from when the backend was made, the
  // start-up after it (the threads, mlockall, the durable running mark)
  // made the first step start 4-6 ms late here, and at time scale 20 (a
  // 15 ms period) a loaded machine's first steps ended late.
  const auto dir = scratch_dir("daemon_first_steps");
  SimDaemon d(dir, shipped_config());
  const json s = d.status_when([](const json& j) { return j["steps"].get<int>() >= 20; });
  REQUIRE(s["steps"].get<int>() >= 20);
  if (real_time_bounds().asserted) {
    INFO("real-time bounds: " << real_time_bounds().build);
    CHECK(s["loop"]["jitter_us"]["max"].get<std::int64_t>() < real_time_bounds().first_steps_jitter_us);
  }
}

TEST_CASE("corvidd --sim: READY, status, goals, bad requests, bad reload, SIGTERM stops the tracks") {
  const auto dir = scratch_dir("daemon_sim");
  SimDaemon d(dir, shipped_config());
  const fs::path config = dir / "corvid.toml";
  const fs::path out = dir / "corvidd.log";
  Child& daemon = *d.child;
  Client& client = *d.client;
  CHECK_THAT(d.notify.received, Catch::Contains("STATUS=armed, curriculum (simulated robot)"));

  json status = client.ask(R"({"request":"status"})");
  REQUIRE(status.value("ok", false));
  CHECK(status["simulated"] == true);

  // Malformed requests get an error; the daemon keeps serving.
  json bad = client.ask("this is not json");
  CHECK(bad["ok"] == false);
  CHECK_THAT(bad["error"].get<std::string>(), Catch::Contains("not a JSON object"));
  CHECK(client.ask(R"({"request":"levitate"})")["ok"] == false);

  // corvidctl, as a script would use it.
  {
    Child ctl({corvid::test::corvidctl_path(), "--socket", (dir / "control.sock").string(), "--json", "status"}, {},
              dir / "ctl.err");
    CHECK(ctl.wait(std::chrono::seconds(20)) == 0);
    const std::string socket = (dir / "control.sock").string();
    const json as_json = json::parse(
        output_of({corvid::test::corvidctl_path(), "--socket", socket, "--json", "status"}), nullptr, false);
    REQUIRE(as_json.is_object());
    CHECK(as_json["ok"] == true);
    CHECK(as_json["loop"]["period_ms"] == 300);
    // For a person, as systemctl status: a headline, one labelled line per concern.
    const std::string summary = output_of({corvid::test::corvidctl_path(), "--socket", socket, "status"});
    CHECK_THAT(summary, Catch::StartsWith("* corvidd: running on the simulated robot\n"));
    CHECK_THAT(summary, Catch::Contains("       Mode: curriculum, goal "));
    CHECK_THAT(summary, Catch::Contains("      Model: 8 hidden units, 1 member (random)"));
    CHECK_THAT(summary, Catch::Contains("       Loop: ") && Catch::Contains(" steps of 300 ms, "));
    CHECK_THAT(summary, Catch::Contains("     Jitter: p50 ") && Catch::Contains("  Step time: p50 "));
    CHECK_THAT(summary, Catch::Contains("     Sonars: 0 at 0x70: ok"));
    CHECK_THAT(summary, Catch::Contains("             7 at 0x77: "));
    CHECK_THAT(summary, Catch::Contains("    I2C bus: sim-i2c: up, 0 reopens"));
    CHECK_THAT(summary, Catch::Contains("     Motors: sim-sabertooth: connected, 1 connections"));
    CHECK_THAT(summary, Catch::Contains("   Training: "));
    CHECK_THAT(summary, Catch::Contains("     Faults: none\n"));
    Child unreachable({corvid::test::corvidctl_path(), "--socket", (dir / "nowhere.sock").string(), "status"}, {},
                      dir / "ctl-bad.err");
    CHECK(unreachable.wait(std::chrono::seconds(20)) == 1);
    CHECK_THAT(slurp(dir / "ctl-bad.err"), Catch::Contains("cannot connect") && Catch::Contains("is corvidd running?"));
  }
  // In curriculum mode a goal is taken, and the answer says the curriculum
  // draws its own; in goal mode it is pursued, without a note.
  const json noted = client.ask(R"({"request":"set_goal","goal":"keep_forward_distance"})");
  CHECK(noted["ok"] == true);
  CHECK_THAT(noted.value("note", ""), Catch::Contains("the curriculum draws the goal itself"));
  REQUIRE(client.ask(R"({"request":"set_mode","mode":"goal"})")["ok"] == true);
  const json pursued = client.ask(R"({"request":"set_goal","goal":"maximize_distances"})");
  REQUIRE(pursued["ok"] == true);
  CHECK_FALSE(pursued.contains("note"));
  // Steps after the change pursue the new goal; a few of them, for the
  // period's check (the change may come within the first steps).
  status = d.status_when([](const json& j) {
    return j["last_step"]["goal"] == "maximize_distances" && j["last_step"]["mode"] == "goal" &&
           j["steps"].get<int>() > 3;
  });
  CHECK(status["goal"] == "maximize_distances");
  CHECK(status["last_step"]["goal"] == "maximize_distances");
  CHECK(status["last_step"]["mode"] == "goal");
  CHECK(status["steps"].get<int>() > 3);
  check_kept_period(status);

  // A broken file on SIGHUP: refused, the running configuration kept.
  { std::ofstream(config) << replace(shipped_config(), "epsilon = 0.0\n", "epsilon = \"lots\"\n"); }
  daemon.signal(SIGHUP);
  const auto refused_until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (slurp(out).find("reload refused, running configuration kept") == std::string::npos &&
         std::chrono::steady_clock::now() < refused_until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  CHECK_THAT(slurp(out), Catch::Contains("reload refused, running configuration kept"));
  status = client.ask(R"({"request":"status"})");
  REQUIRE(status.value("ok", false));
  CHECK(status["goal"] == "maximize_distances");

  const auto before = std::chrono::steady_clock::now();
  daemon.signal(SIGTERM);
  const int code = daemon.wait(std::chrono::seconds(10));
  const auto took = std::chrono::steady_clock::now() - before;
  CHECK(code == 0);
  if (real_time_bounds().asserted) {
    INFO("real-time bounds: " << real_time_bounds().build);
    CHECK(took < real_time_bounds().sigterm_exit);
  }
  const std::string log = slurp(out);
  CHECK_THAT(log, Catch::Contains("tracks stopped"));
  // The stop is the last thing the simulated Sabertooth heard: motor 2 forward 0.
  CHECK_THAT(log, Catch::Contains("last packet address 128 command 4 data 0; motors 0.00 0.00"));
  // The frames are in the experience log for the next start to learn from.
  auto reader = ExperienceLogReader::open((dir / "state" / "experience").string());
  REQUIRE(reader.ok());
  ExperienceRecord r;
  int frames = 0;
  while (reader->next(r)) ++frames;
  CHECK(frames > 3);
}

TEST_CASE("corvidd --check-config reports errors with file and line") {
  const auto dir = scratch_dir("daemon_check");
  const fs::path config = dir / "bad.toml";
  { std::ofstream(config) << replace(shipped_config(), "baud = 9600", "baud = 9601"); }
  Child check({corvid::test::corvidd_path(), "--check-config", config.string()}, {}, dir / "out.log");
  CHECK(check.wait(std::chrono::seconds(20)) == 2);
  CHECK_THAT(slurp(dir / "out.log"), Catch::Contains("bad.toml:") && Catch::Contains("devices.serial.baud"));
}

namespace {
// The shipped configuration with a training of seconds: one hidden size,
// one restart, `iterations` RPROP iterations, a small gate.
std::string small_training(int iterations) {
  std::string text = shipped_config();
  text = replace(text, "hidden_sizes = [2, 4, 6, 8, 10, 12, 14, 16]", "hidden_sizes = [4]");
  text = replace(text, "restarts = 3", "restarts = 1");
  text = replace(text, "max_iterations = 2000", "max_iterations = " + std::to_string(iterations));
  text = replace(text, "verify_pairs = 300", "verify_pairs = 100");
  return replace(text, "min_pairs = 100", "min_pairs = 40");
}
}  // namespace

TEST_CASE("the verification gate rejects a worse or broken candidate and accepts a better one") {
  const auto dir = scratch_dir("daemon_gate");
  corvid::test::write_corridor_log(dir / "log", 600, 5);
  auto data = load_dataset((dir / "log").string(), FilterParams{});
  REQUIRE(data.ok());
  const Dataset train = data->data.head(400);
  std::vector<Eigen::Index> newest;
  for (Eigen::Index i = 400; i < data->data.size(); ++i) newest.push_back(i);
  const Dataset check = data->data.subset(newest);
  TrainParams p;
  p.hidden = 4;
  p.max_iterations = 300;
  const ForwardModel trained = train_network(train, check, p).model;
  Rng rng(3);
  const ForwardModel random = ForwardModel::random(4, rng);

  const ForwardEnsemble trained_one(trained), random_one(random);

  const GateDecision better = verify_candidate(trained_one, &random_one, check);
  CHECK(better.accept);
  CHECK(better.candidate_accuracy > better.current_accuracy);
  const GateDecision worse = verify_candidate(random_one, &trained_one, check);
  CHECK_FALSE(worse.accept);
  CHECK_THAT(worse.reason, Catch::Contains("does not beat the current model's"));
  ForwardModel broken = trained;
  broken.output_bias()(0) = std::numeric_limits<float>::quiet_NaN();
  const GateDecision nan = verify_candidate(ForwardEnsemble(broken), &random_one, check);
  CHECK_FALSE(nan.accept);
  CHECK(nan.reason == "non-finite weights");

  // Ensembles are judged on their members' mean, against the current one's
  // on the same pairs: three trained members against three random ones.
  EnsembleParams e;
  e.members = 3;
  e.train = p;
  const ForwardEnsemble trained_three = train_ensemble(trained, train, e);
  REQUIRE(trained_three.size() == 3);
  ForwardEnsemble random_three(random);
  random_three.add(ForwardModel::random(4, rng));
  random_three.add(ForwardModel::random(4, rng));
  const GateDecision ensemble_better = verify_candidate(trained_three, &random_three, check);
  CHECK(ensemble_better.accept);
  const GateDecision ensemble_worse = verify_candidate(random_three, &trained_three, check);
  CHECK_FALSE(ensemble_worse.accept);
  CHECK_THAT(ensemble_worse.reason, Catch::Contains("does not beat the current model's"));
  // The figure is the mean's, not a member's; one non-finite member
  // refuses the whole ensemble.
  const double mean_accuracy =
      evaluate_predictions(trained_three.predict_batch(check.inputs, check.layout), check).direction_accuracy;
  CHECK(ensemble_better.candidate_accuracy == mean_accuracy);
  ForwardEnsemble one_broken(trained);
  one_broken.add(trained_three.member(1));
  one_broken.add(broken);
  CHECK(verify_candidate(one_broken, &random_three, check).reason == "non-finite weights");
}

TEST_CASE("corvidd trains on request and swaps the model in without a missed step") {
  const auto dir = scratch_dir("daemon_train");
  const std::string text = small_training(300);
  auto decided = [](const json& j) {
    return j["training"]["accepted"].get<int>() + j["training"]["rejected"].get<int>() > 0;
  };
  {
    SimDaemon daemon(dir, text, {}, {}, "20");
    // Collect about 600 frames (3 minutes of robot time, under 4 s here).
    json status = daemon.status_when([](const json& j) { return j["experience_log"]["frames"].get<int>() >= 600; },
                                     std::chrono::seconds(60));
    REQUIRE(status["experience_log"]["frames"].get<int>() >= 600);
    REQUIRE(daemon.ask(R"({"request":"train_now"})")["ok"] == true);
    status = daemon.status_when(decided, std::chrono::seconds(30));
    INFO(daemon.log());
    // The random starting model is beaten by one trained on the robot's data.
    CHECK(status["training"]["accepted"].get<int>() == 1);
    const json model = daemon.ask(R"({"request":"model_info"})");
    CHECK(model["origin"].get<std::string>().find("model.bin") != std::string::npos);
    CHECK(fs::exists(dir / "state" / "model.bin"));
    // The loop kept its period on the wall clock while training ran.
    check_kept_period(status);
    if (real_time_bounds().asserted) {
      INFO("real-time bounds: " << real_time_bounds().build);
      CHECK(status["loop"]["jitter_us"]["p99"].get<std::int64_t>() < real_time_bounds().jitter_p99_us);
    }
    const auto steps_before = status["steps"].get<int>();
    CHECK(daemon.status_when([&](const json& j) { return j["steps"].get<int>() > steps_before; })["steps"].get<int>() >
          steps_before);
    daemon.child->signal(SIGTERM);
    CHECK(daemon.child->wait(std::chrono::seconds(10)) == 0);
  }
  const auto saved = slurp(dir / "state" / "model.bin");

  // Restarted, it resumes from the saved model and the existing log. Its
  // training is now crippled (one iteration: a near-random candidate),
  // and the gate keeps that candidate away from the motors. Judged on 300
  // pairs rather than 100: a near-random model's accuracy on 100 pairs
  // strays far enough to beat the trained one now and then (it did once
  // each under ASan and on armhf); on three times as many its spread is
  // 1/sqrt(3) as wide, while the trained model's lead stays the same.
  std::string crippled = replace(text, "max_iterations = 300", "max_iterations = 1");
  crippled = replace(crippled, "verify_pairs = 100", "verify_pairs = 300");
  SimDaemon second(dir, crippled, {}, {}, "20");
  const json before = second.ask(R"({"request":"model_info"})");
  REQUIRE(second.ask(R"({"request":"train_now"})")["ok"] == true);
  const json status = second.status_when(decided, std::chrono::seconds(30));
  CHECK(status["training"]["rejected"].get<int>() == 1);
  CHECK(status["training"]["accepted"].get<int>() == 0);
  const json after = second.ask(R"({"request":"model_info"})");
  CHECK(after["sample_count"] == before["sample_count"]);
  CHECK(after["validation_direction_accuracy"] == before["validation_direction_accuracy"]);
  CHECK(slurp(dir / "state" / "model.bin") == saved);
  second.child->signal(SIGTERM);
  CHECK(second.child->wait(std::chrono::seconds(10)) == 0);
  const std::string second_log = second.log();
  CHECK_THAT(second_log, Catch::Contains("resuming with model"));
  CHECK_THAT(second_log, Catch::Contains("candidate model rejected"));
}

TEST_CASE("corvidd configured for three ensemble members trains, saves and plans with three") {
  const auto dir = scratch_dir("daemon_ensemble");
  // A log already there (the corridor, learnable in 200 iterations), so
  // training can start at once.
  corvid::test::write_corridor_log(dir / "state" / "experience", 400, 7);
  std::string text = replace(small_training(200), "ensemble_members = 1", "ensemble_members = 3");
  text = replace(text, "spread_penalty = 0.0", "spread_penalty = 0.5");
  SimDaemon daemon(dir, text, {}, {}, "20");
  // One random model until trained: no spread.
  const json first = daemon.status_when([](const json& j) { return j.contains("last_step"); });
  REQUIRE(first["model"]["members"] == 1);
  CHECK(first["last_step"]["predicted_spread_m"] == 0.0);
  REQUIRE(daemon.ask(R"({"request":"train_now"})")["ok"] == true);
  const json status = daemon.status_when(
      [](const json& j) { return j["training"]["accepted"].get<int>() + j["training"]["rejected"].get<int>() > 0; },
      std::chrono::seconds(30));
  INFO(daemon.log());
  REQUIRE(status["training"]["accepted"].get<int>() == 1);
  CHECK(status["model"]["members"] == 3);
  CHECK(status["configuration"]["values"]["controller.spread_penalty"] == 0.5);
  const auto saved = load_model((dir / "state" / "model.bin").string());
  REQUIRE(saved.ok());
  CHECK(saved->ensemble.size() == 3);
  CHECK(saved->ensemble.hidden() == 4);
  const std::string summary =
      output_of({corvid::test::corvidctl_path(), "--socket", (dir / "control.sock").string(), "status"});
  CHECK_THAT(summary, Catch::Contains("      Model: 4 hidden units, 3 members ("));
  // The loop plans on it: the members disagree, and the spread of the
  // action taken is theirs (one model has none; it was 0 before).
  const auto steps = status["steps"].get<int>();
  const json later = daemon.status_when([&](const json& j) {
    return j["steps"].get<int>() > steps + 3 && j["last_step"]["predicted_spread_m"].get<double>() > 0.0;
  });
  CHECK(later["last_step"]["predicted_spread_m"].get<double>() > 0.0);

  // An ensemble file offered as `corvidctl model load` offers it goes
  // through the same gate: three members that predict no change do not
  // beat the trained three, and model.bin stays as it was. Not random
  // members: on 100 pairs those beat the trained three by chance now and
  // then. A prediction of exactly 0 is right on no pair whose distance
  // changed (and half right, as any model is, on one that did not): the
  // lowest accuracy there is, so only a gate that lets a worse or equal
  // model through accepts it.
  ForwardEnsemble worse(filled(0.0F));
  for (int k = 1; k < 3; ++k) worse.add(filled(0.0F));
  const auto offered_bytes = serialize_model(worse, {});
  const json offered = daemon.ask(json{{"request", "model_load"},
                                       {"name", "worse.bin"},
                                       {"model", base64_encode(offered_bytes.data(), offered_bytes.size())}}
                                      .dump());
  CHECK(offered["accepted"] == false);
  CHECK(offered["members"] == 3);
  CHECK_THAT(offered["reason"].get<std::string>(), Catch::Contains("does not beat the current model's"));
  const auto kept = load_model((dir / "state" / "model.bin").string());
  REQUIRE(kept.ok());
  CHECK(kept->ensemble.member(2) == saved->ensemble.member(2));
  daemon.child->signal(SIGTERM);
  CHECK(daemon.child->wait(std::chrono::seconds(10)) == 0);
  CHECK_THAT(daemon.log(), Catch::Contains("new model in use: hidden 4, 3 members"));
}

TEST_CASE("corvidd retrains the model in use from its weights, and selects anew when its schedule says") {
  const auto dir = scratch_dir("daemon_warm_start");
  corvid::test::write_corridor_log(dir / "state" / "experience", 400, 9);
  std::string text = replace(small_training(200), "warm_start_pairs = 400", "warm_start_pairs = 100");
  text = replace(text, "hidden_sizes = [4]", "hidden_sizes = [2, 4]");
  const std::string never =
      replace(text, "full_selection_every_frames = 10000", "full_selection_every_frames = 1000000");
  SimDaemon daemon(dir, never, {}, {}, "20");
  auto decided = [](int n) {
    return
        [n](const json& j) { return j["training"]["accepted"].get<int>() + j["training"]["rejected"].get<int>() >= n; };
  };
  // The random model in use was trained on no pairs: a selection.
  REQUIRE(daemon.ask(R"({"request":"train_now"})")["ok"] == true);
  json status = daemon.status_when(decided(1), std::chrono::seconds(30));
  INFO(daemon.log());
  REQUIRE(status["training"]["accepted"].get<int>() == 1);
  CHECK(status["training"]["kind"] == "full selection (the model in use was trained on 0 pairs, fewer than 100)");
  CHECK_THAT(daemon.log(), Catch::Contains("a full selection: the model in use was trained on 0 pairs"));
  const auto first = load_model((dir / "state" / "model.bin").string());
  REQUIRE(first.ok());
  REQUIRE(first->metadata.sample_count >= 100);
  // The trained one was: retrained, once, at its size.
  REQUIRE(daemon.ask(R"({"request":"train_now"})")["ok"] == true);
  status = daemon.status_when(decided(2), std::chrono::seconds(30));
  CHECK(status["training"]["kind"] == "warm start");
  std::string log = daemon.log();
  CHECK(count_of(log, "from its weights") == 1);
  CHECK_THAT(log, Catch::Contains("retraining the model in use (hidden " + std::to_string(first->ensemble.hidden()) +
                                  ", trained on " + std::to_string(first->metadata.sample_count) + " pairs)"));
  const auto second = load_model((dir / "state" / "model.bin").string());
  REQUIRE(second.ok());
  CHECK(second->ensemble.hidden() == first->ensemble.hidden());
  // The frame count, changed by a reload: the next one is a selection.
  {
    std::ofstream(dir / "corvid.toml") << replace(text, "full_selection_every_frames = 10000",
                                                  "full_selection_every_frames = 1");
  }
  REQUIRE(daemon.ask(R"({"request":"reload"})")["ok"] == true);
  REQUIRE(daemon.ask(R"({"request":"train_now"})")["ok"] == true);
  status = daemon.status_when(decided(3), std::chrono::seconds(30));
  CHECK_THAT(status["training"]["kind"].get<std::string>(),
             Catch::Matches("full selection \\([0-9]+ frames since the last full selection\\)"));
  log = daemon.log();
  CHECK(count_of(log, "from its weights") == 1);
  CHECK_THAT(log, Catch::Contains(" frames since the last full selection"));
  const std::string summary =
      output_of({corvid::test::corvidctl_path(), "--socket", (dir / "control.sock").string(), "status"});
  CHECK_THAT(summary, Catch::Contains("; the last a full selection ("));
  daemon.child->signal(SIGTERM);
  CHECK(daemon.child->wait(std::chrono::seconds(10)) == 0);
}
