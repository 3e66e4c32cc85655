// One plan step (encode + 30 forward passes + rewards + safety, depth 2)
// through the same Planner search, with three inference engines: corvid's
// fixed-size Eigen model, FANN's fann_run, and a dynamic-size Eigen
// (MatrixXf) network with the same weights.
#include "corvid/planner.hpp"
#include "corvid/taught_goal.hpp"

#include <benchmark/benchmark.h>
#include <floatfann.h>

namespace {

using namespace corvid;

constexpr int kHidden = 8;

struct Scene {
  ForwardModel model;
  Frame previous, last;
  Scene() : model(kHidden) {
    Rng rng(17);
    model = ForwardModel::random(kHidden, rng);
    previous.distances_m << 1.2F, 0.9F, 1.4F, 2.0F, 2.1F, 0.7F, 0.8F, 1.1F;
    last = previous;
    last.distances_m.array() -= 0.02F;
    last.motors = {0.3F, 0.0F};
  }
};

void BM_PlanStep_FixedEigen(benchmark::State& state) {
  const Scene scene;
  const Planner planner;
  Rng rng(1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(planner.plan(scene.model, scene.previous, scene.last, Goal::hold_distance, 0.0F, rng));
  }
}
BENCHMARK(BM_PlanStep_FixedEigen);

// A taught goal at its fullest: every leaf scored against 16 examples.
void BM_PlanStep_FixedEigen_TaughtGoal(benchmark::State& state) {
  const Scene scene;
  TaughtGoal goal("home");
  Frame shown = scene.previous;
  for (int k = 0; k < kMaxTaughtExamples; ++k) {
    shown.distances_m.array() += 0.03F;
    static_cast<void>(goal.teach(&shown, 1));
  }
  PlannerParams params;
  params.rewards.taught = &goal;
  const Planner planner(params);
  Rng rng(1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(planner.plan(scene.model, scene.previous, scene.last, Goal::taught, 0.0F, rng));
  }
}
BENCHMARK(BM_PlanStep_FixedEigen_TaughtGoal);

// The same from rest: no two of the root's five candidates coincide, so the
// step makes 26 forward passes where moving it makes 14 (Plan::passes).
void BM_PlanStep_FixedEigen_AtRest(benchmark::State& state) {
  Scene scene;
  scene.last.motors = {};
  const Planner planner;
  Rng rng(1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(planner.plan(scene.model, scene.previous, scene.last, Goal::hold_distance, 0.0F, rng));
  }
}
BENCHMARK(BM_PlanStep_FixedEigen_AtRest);

// The same step with the change inputs (issue 23): 8 more inputs, whose
// share of the hidden layer is added once per node.
void BM_PlanStep_FixedEigen_ChangeInputs(benchmark::State& state) {
  Scene scene;
  Rng weights(17);
  scene.model = ForwardModel::random(kHidden, weights, 0.5F, InputLayout{true, 2});
  const Planner planner;
  Rng rng(1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(planner.plan(scene.model, scene.previous, scene.last, Goal::hold_distance, 0.0F, rng));
  }
}
BENCHMARK(BM_PlanStep_FixedEigen_ChangeInputs);

// A third frame of history (issue 23): its 10 inputs are the grandparent's,
// added to the share each node computes once for its children.
void plan_three_frames(benchmark::State& state, const InputLayout& layout) {
  Scene scene;
  Rng weights(17);
  scene.model = ForwardModel::random(kHidden, weights, 0.5F, layout);
  Frame before = scene.previous;
  before.distances_m.array() += 0.02F;
  const Planner planner;
  const Clearance room = clearance(scene.last.distances_m, scene.last.status, planner.params().safety);
  Rng rng(1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        planner.plan(scene.model, History{before, scene.previous, scene.last}, room, Goal::hold_distance, 0.0F, rng));
  }
}
void BM_PlanStep_FixedEigen_ThreeFrames(benchmark::State& state) {
  plan_three_frames(state, InputLayout{false, 3});
}
void BM_PlanStep_FixedEigen_ThreeFramesChangeInputs(benchmark::State& state) {
  plan_three_frames(state, InputLayout{true, 3});
}
BENCHMARK(BM_PlanStep_FixedEigen_ThreeFrames);
BENCHMARK(BM_PlanStep_FixedEigen_ThreeFramesChangeInputs);

// The learners beyond the thesis: five ensemble members with the spread
// penalty, a look-ahead of three (125 leaves), and both.
void plan_ensemble(benchmark::State& state, int members, int depth) {
  const Scene scene;
  Rng rng(3);
  ForwardEnsemble ensemble(scene.model);
  while (ensemble.size() < members) ensemble.add(ForwardModel::random(kHidden, rng));
  PlannerParams p;
  p.depth = depth;
  p.spread_penalty = members > 1 ? 1.0F : 0.0F;
  const Planner planner(p);
  const Clearance room = clearance(scene.last.distances_m, scene.last.status, p.safety);
  for (auto _ : state) {
    benchmark::DoNotOptimize(planner.plan(ensemble, scene.previous, scene.last, room, Goal::hold_distance, 0.0F, rng));
  }
}
void BM_PlanStep_Ensemble5(benchmark::State& state) {
  plan_ensemble(state, 5, 2);
}
void BM_PlanStep_Ensemble3(benchmark::State& state) {
  plan_ensemble(state, 3, 2);
}
void BM_PlanStep_Depth3(benchmark::State& state) {
  plan_ensemble(state, 1, 3);
}
void BM_PlanStep_Ensemble5_Depth3(benchmark::State& state) {
  plan_ensemble(state, 5, 3);
}
BENCHMARK(BM_PlanStep_Ensemble5);
BENCHMARK(BM_PlanStep_Ensemble3);
BENCHMARK(BM_PlanStep_Depth3);
BENCHMARK(BM_PlanStep_Ensemble5_Depth3);

void BM_PlanStep_DynamicEigen(benchmark::State& state) {
  const Scene scene;
  const int h = scene.model.hidden();
  const Eigen::MatrixXf w1 = scene.model.input_weights().topRows(h);
  const Eigen::VectorXf b1 = scene.model.hidden_bias().head(h);
  const Eigen::MatrixXf w2 = scene.model.output_weights().leftCols(h);
  const Eigen::VectorXf b2 = scene.model.output_bias();
  const auto predict = [&](const ModelInput& input) -> ModelOutput {
    const Eigen::VectorXf x = input;
    const Eigen::VectorXf hidden = (w1 * x + b1).array().tanh();
    const Eigen::VectorXf out = (w2 * hidden + b2).array().tanh();
    return out;
  };
  const Planner planner;
  Rng rng(1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(planner.plan_with(predict, scene.previous, scene.last, Goal::hold_distance, 0.0F, rng));
  }
}
BENCHMARK(BM_PlanStep_DynamicEigen);

void BM_PlanStep_Fann(benchmark::State& state) {
  const Scene scene;
  fann* ann = fann_create_standard(3, kInputSize, kHidden, kOutputSize);
  fann_set_activation_function_hidden(ann, FANN_SIGMOID_SYMMETRIC);
  fann_set_activation_function_output(ann, FANN_SIGMOID_SYMMETRIC);
  fann_set_activation_steepness_hidden(ann, 1.0F);
  fann_set_activation_steepness_output(ann, 1.0F);
  const auto predict = [&](const ModelInput& input) -> ModelOutput {
    fann_type in[kInputSize];
    for (int i = 0; i < kInputSize; ++i) in[i] = input(i);
    const fann_type* out = fann_run(ann, in);
    return Eigen::Map<const ModelOutput>(out);
  };
  const Planner planner;
  Rng rng(1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(planner.plan_with(predict, scene.previous, scene.last, Goal::hold_distance, 0.0F, rng));
  }
  fann_destroy(ann);
}
BENCHMARK(BM_PlanStep_Fann);

// A single forward pass, for scale.
void BM_ForwardPass_FixedEigen(benchmark::State& state) {
  const Scene scene;
  ModelInput x = ModelInput::Constant(0.3F);
  for (auto _ : state) {
    benchmark::DoNotOptimize(scene.model.predict(x));
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_ForwardPass_FixedEigen);

}  // namespace
