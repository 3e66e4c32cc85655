#include "train_cli.hpp"

#include "config.hpp"

#include "corvid/model_file.hpp"
#include "test_paths.hpp"
#include "test_support.hpp"

#include <catch2/catch.hpp>

#include <fstream>
#include <sstream>
#include <vector>

using namespace corvid;
using corvid::test::scratch_dir;
namespace fs = std::filesystem;

namespace {
using Run = corvid::test::CliRun;
Run run(std::vector<std::string> args) {
  return corvid::test::run_cli(corvid_train_main, "corvid-train", std::move(args));
}
}  // namespace

TEST_CASE("corvid-train fit filters, selects and writes a model; eval and export read the log") {
  const auto dir = scratch_dir("train_fit");
  corvid::test::write_corridor_log(dir / "log", 400, 3);
  const std::string model = (dir / "model.bin").string();
  const Run fit = run({"fit", "--log", (dir / "log").string(), "--out", model, "--restarts", "1", "--max-iterations",
                       "300", "--seed", "5", "--hold-out-newest", "98"});
  INFO(fit.out << fit.err);
  REQUIRE(fit.code == 0);
  CHECK_THAT(fit.out, Catch::Contains("filter: 400 frames -> 400 kept in 1 runs -> 398 pairs"));
  CHECK_THAT(fit.out, Catch::Contains("held out the newest 98 pairs (the robot's gate verifies on them): 300 pairs"));
  CHECK_THAT(fit.out, Catch::Contains("<- chosen"));
  CHECK_THAT(fit.out, Catch::Contains("direction accuracy"));
  const auto saved = load_model(model);
  REQUIRE(saved.ok());
  // The robot's split, each pair's side by a hash of its timestamp: 146 of
  // these 300 train (the seeded shuffle's exact half would be 150). Another
  // count means another split of every log the robot has kept.
  CHECK(saved->metadata.sample_count == 146);
  // The corridor is learnable: better than chance and than standing still.
  CHECK(saved->metadata.validation_direction_accuracy > 0.6F);

  const Run eval = run({"eval", "--model", model, "--log", (dir / "log").string()});
  REQUIRE(eval.code == 0);
  CHECK_THAT(eval.out, Catch::Contains("RMSE of change"));

  const Run exported = run({"export", "--log", (dir / "log").string(), "--csv", (dir / "frames.csv").string()});
  REQUIRE(exported.code == 0);
  const std::string csv = corvid::test::file_text(dir / "frames.csv");
  CHECK(csv.rfind("time_s,timestamp_ms,step,mode,goal,action,explored,forward,turn,d0_m,status0,", 0) == 0);
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 401);
}

TEST_CASE("corvid-train fit --members 3 writes an ensemble file that eval names") {
  const auto dir = scratch_dir("train_members");
  corvid::test::write_corridor_log(dir / "log", 300, 3);
  const std::string model = (dir / "ensemble.bin").string();
  const Run fit = run({"fit", "--log", (dir / "log").string(), "--out", model, "--hidden", "4", "--restarts", "1",
                       "--max-iterations", "200", "--hold-out-newest", "50", "--members", "3"});
  INFO(fit.out << fit.err);
  REQUIRE(fit.code == 0);
  CHECK_THAT(fit.out,
             Catch::Contains("training 2 more ensemble members (hidden 4") && Catch::Contains("(hidden 4, 3 members)"));
  const auto saved = load_model(model);
  REQUIRE(saved.ok());
  REQUIRE(saved->ensemble.size() == 3);
  CHECK_FALSE(saved->ensemble.member(1) == saved->ensemble.member(0));
  const Run eval = run({"eval", "--model", model, "--log", (dir / "log").string()});
  REQUIRE(eval.code == 0);
  CHECK_THAT(eval.out, Catch::Contains("(hidden 4, 3 members, trained on"));

  const Run nine = run({"fit", "--log", (dir / "log").string(), "--out", model, "--members", "9"});
  CHECK(nine.code != 0);
  CHECK_THAT(nine.err, Catch::Contains("--members"));
}

TEST_CASE("corvid-train fit --jobs trains the selection on threads and writes the same model; three frames too") {
  const auto dir = scratch_dir("train_jobs");
  corvid::test::write_corridor_log(dir / "log", 300, 3);
  auto fit = [&](const std::string& name, const std::string& jobs) {
    const std::string model = (dir / name).string();
    const Run r = run({"fit", "--log", (dir / "log").string(), "--out", model, "--hidden", "auto", "--restarts", "2",
                       "--max-iterations", "150", "--hold-out-newest", "50", "--history-frames", "3", "--jobs", jobs});
    INFO(r.out << r.err);
    REQUIRE(r.code == 0);
    // Every training announced once, whichever thread ran it.
    for (int k = 1; k <= 16; ++k) {
      CHECK_THAT(r.out, Catch::Contains("training run " + std::to_string(k) + "/16 "));
    }
    auto saved = load_model(model);
    REQUIRE(saved.ok());
    return saved->ensemble;
  };
  const ForwardEnsemble one = fit("one.bin", "1");
  const ForwardEnsemble three = fit("three.bin", "3");
  CHECK(one.layout() == InputLayout{false, 3});
  CHECK(three.member(0) == one.member(0));
  const Run none = run({"fit", "--log", (dir / "log").string(), "--out", (dir / "x.bin").string(), "--jobs", "0"});
  CHECK(none.code != 0);
  CHECK_THAT(none.err, Catch::Contains("--jobs"));
}

TEST_CASE("corvid-train fit --from retrains a model file from its weights at its size") {
  const auto dir = scratch_dir("train_from");
  corvid::test::write_corridor_log(dir / "log", 300, 4);
  const std::string first = (dir / "first.bin").string(), again = (dir / "again.bin").string();
  const Run fit = run({"fit", "--log", (dir / "log").string(), "--out", first, "--hidden", "3", "--restarts", "1",
                       "--max-iterations", "40", "--hold-out-newest", "50"});
  REQUIRE(fit.code == 0);
  const Run warm = run({"fit", "--log", (dir / "log").string(), "--out", again, "--from", first, "--max-iterations",
                        "300", "--hold-out-newest", "50"});
  INFO(warm.out << warm.err);
  REQUIRE(warm.code == 0);
  CHECK_THAT(warm.out, Catch::Contains("retraining " + first + " (hidden 3) from its weights"));
  const auto before = load_model(first), after = load_model(again);
  REQUIRE(before.ok());
  REQUIRE(after.ok());
  CHECK(after->ensemble.hidden() == 3);
  // Forty iterations left room: three hundred more from there score better.
  CHECK(after->metadata.validation_direction_accuracy > before->metadata.validation_direction_accuracy);
  // The size and the inputs are the file's: asking for others is an error.
  const Run sized = run({"fit", "--log", (dir / "log").string(), "--out", again, "--from", first, "--hidden", "4"});
  CHECK(sized.code != 0);
  CHECK_THAT(sized.err, Catch::Contains("--from") && Catch::Contains("--hidden"));
}

TEST_CASE("corvid-train error paths give one clear message and overwrite nothing") {
  const auto dir = scratch_dir("train_errors");
  const std::string out = (dir / "keep.bin").string();
  { std::ofstream(out) << "precious"; }

  Run r = run({"fit", "--log", (dir / "missing").string(), "--out", out});
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Contains("no such directory"));

  fs::create_directories(dir / "empty");
  r = run({"fit", "--log", (dir / "empty").string(), "--out", out});
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Contains("holds no frames"));

  corvid::test::write_corridor_log(dir / "tiny", 15, 1);
  r = run({"fit", "--log", (dir / "tiny").string(), "--out", out});
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Contains("has 13 usable pairs, not more than the 300 newest held out (--hold-out-newest)"));
  r = run({"fit", "--log", (dir / "tiny").string(), "--out", out, "--hold-out-newest", "0"});
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Contains("too few usable training pairs: 13, need at least 20"));

  corvid::test::write_corridor_log(dir / "ok", 100, 1);
  r = run({"fit", "--log", (dir / "ok").string(), "--out", "/nonexistent/dir/model.bin"});
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Contains("cannot write /nonexistent/dir/model.bin"));

  r = run({"fit", "--log", (dir / "ok").string(), "--out", out, "--hidden", "many"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("--hidden must be 'auto' or a number"));

  r = run({"eval", "--model", out, "--log", (dir / "ok").string()});
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Contains("model file " + out));

  r = run({"export", "--log", (dir / "empty").string(), "--csv", out});
  CHECK(r.code == 1);

  r = run({"frobnicate"});
  CHECK(r.code != 0);

  CHECK(corvid::test::file_text(out) == "precious");
}

TEST_CASE("fit holds out as many newest pairs as the shipped configuration's gate verifies on") {
  auto shipped = load_config(std::string(corvid::test::source_dir()) + "/config/corvid.toml");
  REQUIRE(shipped.ok());
  CHECK(shipped->learning.verify_pairs == kDefaultHoldOutNewest);
}
