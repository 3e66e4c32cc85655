// corvidd with the change inputs and a third frame (issue 23):
// learning.change_inputs and learning.history_frames make its trainer
// produce models that read them, saved as model file version 3; restarted,
// it loads such a model and plans with it; and the keys' pairs, the gate's
// split and the filter follow the table.
#include "config.hpp"
#include "daemon.hpp"

#include "corvid/model_file.hpp"

#include "daemon_harness.hpp"
#include "test_support.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <csignal>

using namespace corvid;
using namespace corvid::test;
using nlohmann::json;

namespace {
std::string change_training() {
  std::string text = shipped_config();
  text = replace(text, "hidden_sizes = [2, 4, 6, 8, 10, 12, 14, 16]", "hidden_sizes = [4]");
  text = replace(text, "restarts = 3", "restarts = 1");
  text = replace(text, "max_iterations = 2000", "max_iterations = 200");
  text = replace(text, "verify_pairs = 300", "verify_pairs = 100");
  text = replace(text, "min_pairs = 100", "min_pairs = 40");
  text = replace(text, "history_frames = 2", "history_frames = 3");
  return replace(text, "change_inputs = false", "change_inputs = true");
}
}  // namespace

TEST_CASE("learning.change_inputs: the filter encodes the change inputs; the gate's split keeps the candidate's") {
  auto off = parse_config(shipped_config(), "corvid.toml");
  REQUIRE(off.ok());
  CHECK_FALSE(training_filter(*off).layout.change_inputs);
  auto on = parse_config(change_training(), "corvid.toml");
  REQUIRE(on.ok());
  CHECK(on->learning.change_inputs);
  CHECK(training_filter(*on).layout.change_inputs);
  CHECK(training_filter(*off).layout.frames == 2);
  CHECK(on->learning.history_frames == 3);
  CHECK(training_filter(*on).layout == InputLayout{true, 3});
  auto bad = parse_config(replace(shipped_config(), "change_inputs = false", "change_inputs = 2"), "c.toml");
  REQUIRE_FALSE(bad.ok());
  CHECK_THAT(bad.error(), Catch::Contains("learning.change_inputs"));
  for (const char* frames : {"history_frames = 4", "history_frames = 1", "history_frames = \"3\""}) {
    INFO(frames);
    auto wrong = parse_config(replace(shipped_config(), "history_frames = 2", frames), "c.toml");
    REQUIRE_FALSE(wrong.ok());
    CHECK_THAT(wrong.error(), Catch::Contains("c.toml") && Catch::Contains("learning.history_frames"));
  }

  Dataset all;
  all.layout = InputLayout{true, 2};
  all.inputs = Eigen::MatrixXf::Random(30, 10);
  all.targets = Eigen::MatrixXf::Zero(8, 10);
  all.changes_m = all.targets;
  const GateSplit thin = split_for_gate(all, 4, InputLayout{});
  CHECK(thin.train.inputs.rows() == 22);
  CHECK(thin.train.layout == InputLayout{});
  CHECK(thin.train.inputs == all.inputs.topLeftCorner(22, 6));
  CHECK(thin.newest.inputs.rows() == 30);
  CHECK(split_for_gate(all, 4, InputLayout{true, 2}).train.inputs.rows() == 30);

  // Pairs of the richest layout (the in-force model read the change
  // inputs, the candidate reads three frames): the candidate's rows are the
  // thesis's 22 and the oldest frame's 10, which follow the change inputs.
  Dataset richest = all;
  richest.layout = InputLayout{true, 3};
  richest.inputs = Eigen::MatrixXf::Random(40, 10);
  const GateSplit frames = split_for_gate(richest, 4, InputLayout{false, 3});
  REQUIRE(frames.train.inputs.rows() == 32);
  CHECK(frames.train.layout == InputLayout{false, 3});
  CHECK(frames.train.inputs.topRows(22) == richest.inputs.topLeftCorner(22, 6));
  CHECK(frames.train.inputs.bottomRows(10) == richest.inputs.block(30, 0, 10, 6));
  CHECK(frames.newest.inputs.rows() == 40);
  CHECK_THROWS_AS(split_for_gate(all, 4, InputLayout{false, 3}), std::invalid_argument);
}

TEST_CASE(
    "corvidd with the change inputs and three frames trains a version 3 model, and plans with it after a restart") {
  const auto dir = scratch_dir("daemon_change_inputs");
  corvid::test::write_corridor_log(dir / "state" / "experience", 400, 7);
  const std::string text = change_training();
  {
    SimDaemon daemon(dir, text, {}, {}, "20");
    const json first = daemon.status_when([](const json& j) { return j.contains("last_step"); });
    CHECK(first["model"]["change_inputs"] == false);  // the random start
    CHECK(first["model"]["history_frames"] == 2);
    REQUIRE(daemon.ask(R"({"request":"train_now"})")["ok"] == true);
    const json status = daemon.status_when(
        [](const json& j) { return j["training"]["accepted"].get<int>() + j["training"]["rejected"].get<int>() > 0; },
        std::chrono::seconds(30));
    INFO(daemon.log());
    REQUIRE(status["training"]["accepted"].get<int>() == 1);
    CHECK(status["model"]["change_inputs"] == true);
    CHECK(status["model"]["history_frames"] == 3);
    daemon.child->signal(SIGTERM);
    CHECK(daemon.child->wait(std::chrono::seconds(10)) == 0);
  }
  const auto bytes = slurp(dir / "state" / "model.bin");
  REQUIRE(bytes.size() > 12);
  CHECK(bytes[8] == 3);  // format version 3
  const auto saved = load_model((dir / "state" / "model.bin").string());
  REQUIRE(saved.ok());
  CHECK(saved->ensemble.layout() == InputLayout{true, 3});

  // Restarted with the thesis's inputs configured: the saved model is in
  // force and plans with its own inputs, step after step.
  SimDaemon second(dir,
                   replace(replace(text, "change_inputs = true", "change_inputs = false"), "history_frames = 3",
                           "history_frames = 2"),
                   {}, {}, "20");
  const json model = second.ask(R"({"request":"model_info"})");
  CHECK(model["change_inputs"] == true);
  CHECK(model["history_frames"] == 3);
  CHECK(model["origin"].get<std::string>().find("model.bin") != std::string::npos);
  const json a = second.status_when([](const json& j) { return j.contains("last_step"); });
  const auto steps = a["steps"].get<int>();
  const json b = second.status_when([&](const json& j) { return j["steps"].get<int>() > steps + 5; });
  CHECK(b["steps"].get<int>() > steps + 5);
  CHECK(b["model"]["change_inputs"] == true);
  second.child->signal(SIGTERM);
  CHECK(second.child->wait(std::chrono::seconds(10)) == 0);
  CHECK_THAT(second.log(), Catch::Contains("resuming with model"));
}
