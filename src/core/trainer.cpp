#include "corvid/trainer.hpp"

#include "corvid/rng.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace corvid {
namespace {

// All parameters of a 22-H-8 network in one vector, so one vectorised
// expression performs the RPROP update. Layout: W1 (H x 22, column-major),
// b1 (H), W2 (8 x H, column-major), b2 (8).
struct Layout {
  int h;
  Eigen::Index w1() const { return 0; }
  Eigen::Index b1() const { return static_cast<Eigen::Index>(h) * kInputSize; }
  Eigen::Index w2() const { return b1() + h; }
  Eigen::Index b2() const { return w2() + static_cast<Eigen::Index>(kOutputSize) * h; }
  Eigen::Index size() const { return b2() + kOutputSize; }
};

using MapM = Eigen::Map<Eigen::MatrixXf>;
using MapV = Eigen::Map<Eigen::VectorXf>;
using CMapM = Eigen::Map<const Eigen::MatrixXf>;
using CMapV = Eigen::Map<const Eigen::VectorXf>;

// Forward and backward passes over a whole set, with buffers kept between
// iterations so a run allocates only at its start.
class Network {
 public:
  Network(const Layout& layout, Eigen::Index samples)
      : layout_(layout),
        hidden_(layout.h, samples),
        output_(kOutputSize, samples),
        delta_out_(kOutputSize, samples),
        delta_hidden_(layout.h, samples) {}

  // Mean squared error on `targets`; fills the gradient when asked.
  double pass(const Eigen::VectorXf& theta, const Eigen::MatrixXf& inputs, const Eigen::MatrixXf& targets,
              Eigen::VectorXf* gradient) {
    const int h = layout_.h;
    const CMapM w1(theta.data() + layout_.w1(), h, kInputSize);
    const CMapV b1(theta.data() + layout_.b1(), h);
    const CMapM w2(theta.data() + layout_.w2(), kOutputSize, h);
    const CMapV b2(theta.data() + layout_.b2(), kOutputSize);
    hidden_.noalias() = w1 * inputs;
    hidden_.colwise() += b1;
    hidden_ = hidden_.array().tanh();
    output_.noalias() = w2 * hidden_;
    output_.colwise() += b2;
    output_ = output_.array().tanh();
    delta_out_ = output_ - targets;
    const double count = static_cast<double>(targets.size());
    const double mse = static_cast<double>(delta_out_.squaredNorm()) / count;
    if (gradient != nullptr) {
      delta_out_.array() *= 1.0F - output_.array().square();
      delta_hidden_.noalias() = w2.transpose() * delta_out_;
      delta_hidden_.array() *= 1.0F - hidden_.array().square();
      MapM(gradient->data() + layout_.w1(), h, kInputSize).noalias() = delta_hidden_ * inputs.transpose();
      MapV(gradient->data() + layout_.b1(), h) = delta_hidden_.rowwise().sum();
      MapM(gradient->data() + layout_.w2(), kOutputSize, h).noalias() = delta_out_ * hidden_.transpose();
      MapV(gradient->data() + layout_.b2(), kOutputSize) = delta_out_.rowwise().sum();
    }
    return mse;
  }

  const Eigen::MatrixXf& output() const { return output_; }

 private:
  Layout layout_;
  Eigen::MatrixXf hidden_, output_, delta_out_, delta_hidden_;
};

ForwardModel to_model(const Layout& layout, const Eigen::VectorXf& theta) {
  ForwardModel model(layout.h);
  model.input_weights().topRows(layout.h) = CMapM(theta.data() + layout.w1(), layout.h, kInputSize);
  model.hidden_bias().head(layout.h) = CMapV(theta.data() + layout.b1(), layout.h);
  model.output_weights().leftCols(layout.h) = CMapM(theta.data() + layout.w2(), kOutputSize, layout.h);
  model.output_bias() = CMapV(theta.data() + layout.b2(), kOutputSize);
  return model;
}

// Uniform weights: the hidden layer scaled by fan-in (LeCun), so tanh units
// start in their linear range; the output layer small (+-0.2), so the
// untrained network predicts changes near zero. On the benchmark pairs a
// fan-in-scaled output layer ended 20 % higher in error after 500 epochs.
Eigen::VectorXf initial_weights(const Layout& layout, std::uint64_t seed) {
  Rng rng(seed);
  Eigen::VectorXf theta(layout.size());
  const float r1 = std::sqrt(3.0F / static_cast<float>(kInputSize + 1));
  const float r2 = 0.2F;
  for (Eigen::Index i = 0; i < theta.size(); ++i) {
    const bool first_layer = i < layout.w2();
    const float r = first_layer ? r1 : r2;
    theta(i) = rng.uniform(-r, r);
  }
  return theta;
}

double criterion_error(Criterion c, double mse, const Eigen::MatrixXf& output, const Eigen::MatrixXf& targets) {
  return c == Criterion::mse ? mse : 1.0 - direction_accuracy(output, targets);
}

}  // namespace

const char* to_string(Criterion criterion) {
  return criterion == Criterion::mse ? "mse" : "direction_error";
}

struct RpropRun::State {
  State(const Dataset& data, int h, std::uint64_t seed, const RpropConstants& constants)
      : train(data),
        layout{h},
        k(constants),
        theta(initial_weights(layout, seed)),
        gradient(Eigen::VectorXf::Zero(layout.size())),
        previous_gradient(Eigen::VectorXf::Zero(layout.size())),
        step(Eigen::VectorXf::Constant(layout.size(), constants.initial_step)),
        last_change(Eigen::VectorXf::Zero(layout.size())),
        net(layout, data.size()) {}

  const Dataset& train;
  Layout layout;
  RpropConstants k;
  Eigen::VectorXf theta, gradient, previous_gradient, step, last_change;
  Network net;
  double previous_error = std::numeric_limits<double>::infinity();
};

RpropRun::RpropRun(const Dataset& train, int hidden, std::uint64_t seed, const RpropConstants& constants)
    : state_(std::make_unique<State>(train, hidden, seed, constants)) {}
RpropRun::~RpropRun() = default;

double RpropRun::epoch() {
  State& s = *state_;
  const RpropConstants& k = s.k;
  const double error = s.net.pass(s.theta, s.train.inputs, s.train.targets, &s.gradient);
  // iRPROP+, elementwise: same sign -> grow the step and move against the
  // gradient; sign change -> shrink the step, undo the last move only if
  // the error went up, and skip the next adaptation (gradient := 0).
  const bool worse = error > s.previous_error;
  for (Eigen::Index i = 0; i < s.theta.size(); ++i) {
    const float g = s.gradient(i);
    const float product = g * s.previous_gradient(i);
    if (product > 0.0F) {
      s.step(i) = std::min(s.step(i) * k.eta_plus, k.max_step);
      s.last_change(i) = g > 0.0F ? -s.step(i) : s.step(i);
      s.theta(i) += s.last_change(i);
      s.previous_gradient(i) = g;
    } else if (product < 0.0F) {
      s.step(i) = std::max(s.step(i) * k.eta_minus, k.min_step);
      if (worse) s.theta(i) -= s.last_change(i);
      s.last_change(i) = 0.0F;
      s.previous_gradient(i) = 0.0F;
    } else {
      s.last_change(i) = g > 0.0F ? -s.step(i) : (g < 0.0F ? s.step(i) : 0.0F);
      s.theta(i) += s.last_change(i);
      s.previous_gradient(i) = g;
    }
  }
  s.previous_error = error;
  return error;
}

double RpropRun::error_gradient(Eigen::VectorXf& gradient) {
  State& s = *state_;
  gradient.resize(s.layout.size());
  const double mse = s.net.pass(s.theta, s.train.inputs, s.train.targets, &gradient);
  return mse * static_cast<double>(s.train.targets.size()) / 2.0;
}

ForwardModel RpropRun::model() const {
  return to_model(state_->layout, state_->theta);
}
const Eigen::VectorXf& RpropRun::parameters() const {
  return state_->theta;
}
void RpropRun::set_parameters(const Eigen::VectorXf& parameters) {
  state_->theta = parameters;
}
int RpropRun::hidden() const {
  return state_->layout.h;
}

TrainOutcome train_network(const Dataset& train, const Dataset& validation, const TrainParams& params,
                           const TrainControl& control, const TrainProgress& where) {
  RpropRun run(train, params.hidden, params.seed, params.rprop);
  const Layout layout{params.hidden};
  Network check(layout, validation.size());

  TrainOutcome out;
  Eigen::VectorXf best = run.parameters();
  double best_error = std::numeric_limits<double>::infinity();
  int stale_validations = 0;
  TrainProgress progress = where;
  progress.hidden = params.hidden;

  for (int iteration = 1; iteration <= params.max_iterations; ++iteration) {
    if (control.cancelled()) {
      out.cancelled = true;
      break;
    }
    out.train_mse = run.epoch();
    out.iterations = iteration;
    if (iteration % params.validate_every == 0 || iteration == params.max_iterations) {
      const Eigen::VectorXf& theta = run.parameters();
      const double v_mse = check.pass(theta, validation.inputs, validation.targets, nullptr);
      const double v_error = criterion_error(params.criterion, v_mse, check.output(), validation.targets);
      if (std::isfinite(v_error) && v_error < best_error && theta.allFinite()) {
        best_error = v_error;
        best = theta;
        out.best_iteration = iteration;
        stale_validations = 0;
      } else {
        ++stale_validations;
      }
      progress.iteration = iteration;
      progress.train_mse = out.train_mse;
      progress.best_validation_error = best_error;
      if (control.progress) control.progress(progress);
      if (stale_validations >= params.patience) break;
    }
  }

  // If training never validated (cancelled at once), the initial weights
  // are the best known.
  out.model = to_model(layout, best);
  const double v_mse = check.pass(best, validation.inputs, validation.targets, nullptr);
  out.validation_mse = v_mse;
  out.validation_direction_accuracy = direction_accuracy(check.output(), validation.targets);
  out.validation_error = criterion_error(params.criterion, v_mse, check.output(), validation.targets);
  return out;
}

std::vector<Eigen::Index> shuffled_indices(Eigen::Index n, std::uint64_t seed) {
  std::vector<Eigen::Index> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  Rng rng(seed);
  for (std::size_t i = order.size(); i > 1; --i) {
    const std::size_t j = rng.below(static_cast<std::uint32_t>(i));
    std::swap(order[i - 1], order[j]);
  }
  return order;
}

Result<SelectionResult> select_model(const Dataset& data, const SelectionParams& params, const TrainControl& control) {
  const auto n = static_cast<std::size_t>(data.size());
  if (n < params.min_pairs) {
    return Error{"too few usable training pairs: " + std::to_string(n) + ", need at least " +
                 std::to_string(params.min_pairs)};
  }
  if (params.hidden_sizes.empty() || params.restarts < 1) {
    return Error{"model selection needs at least one hidden size and one restart"};
  }
  for (int h : params.hidden_sizes) {
    if (!ForwardModel::valid_hidden(h)) {
      return Error{"hidden size " + std::to_string(h) + " is outside 1.." + std::to_string(kMaxHidden)};
    }
  }
  if (!(params.validation_fraction > 0.0 && params.validation_fraction < 1.0)) {
    return Error{"validation fraction must be between 0 and 1"};
  }
  const auto order = shuffled_indices(data.size(), params.seed);
  auto validation_count = static_cast<std::size_t>(std::lround(params.validation_fraction * static_cast<double>(n)));
  validation_count = std::clamp<std::size_t>(validation_count, 1, n - 1);
  const std::vector<Eigen::Index> train_idx(order.begin(), order.end() - static_cast<std::ptrdiff_t>(validation_count));
  const std::vector<Eigen::Index> valid_idx(order.end() - static_cast<std::ptrdiff_t>(validation_count), order.end());
  const Dataset train = data.subset(train_idx);
  const Dataset validation = data.subset(valid_idx);

  SelectionResult result;
  result.train_pairs = train.size();
  result.validation_pairs = validation.size();
  double best_error = std::numeric_limits<double>::infinity();
  TrainProgress where;
  where.runs = static_cast<int>(params.hidden_sizes.size()) * params.restarts;
  for (int h : params.hidden_sizes) {
    for (int r = 0; r < params.restarts; ++r) {
      if (control.cancelled()) {
        result.cancelled = true;
        break;
      }
      TrainParams tp = params.train;
      tp.hidden = h;
      tp.seed = params.seed * 1000003ULL + static_cast<std::uint64_t>(where.run);
      TrainOutcome run = train_network(train, validation, tp, control, where);
      result.table.push_back({h, r, tp.seed, run.iterations, run.best_iteration, run.validation_error,
                              run.validation_direction_accuracy, run.validation_mse});
      if (run.cancelled) {
        result.cancelled = true;
        break;
      }
      if (run.validation_error < best_error && run.model.finite()) {
        best_error = run.validation_error;
        result.model = run.model;
        result.best_index = result.table.size() - 1;
      }
      ++where.run;
    }
    if (result.cancelled) break;
  }
  if (!std::isfinite(best_error)) {
    return Error{result.cancelled ? "model selection cancelled before any network finished"
                                  : "no network finished training with a finite validation error"};
  }
  result.validation = evaluate_model(result.model, validation);
  return result;
}

}  // namespace corvid
