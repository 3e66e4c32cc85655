#include "corvid/trainer.hpp"

#include "training_network.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace corvid {
namespace {

using training::criterion_error;
using training::from_model;
using training::initial_weights;
using training::Layout;
using training::Network;
using training::PassResult;
using training::to_model;

}  // namespace

const char* to_string(Criterion criterion) {
  return criterion == Criterion::mse ? "mse" : "direction_error";
}

const char* to_string(LossKind kind) {
  switch (kind) {
    case LossKind::squared: return "squared";
    case LossKind::huber: return "huber";
    case LossKind::absolute: return "absolute";
  }
  return "?";
}

const char* to_string(StopReason reason) {
  switch (reason) {
    case StopReason::patience: return "patience";
    case StopReason::iteration_cap: return "cap";
    case StopReason::cancelled: return "cancelled";
  }
  return "?";
}

struct RpropRun::State {
  State(const PairView& data, int h, std::uint64_t seed, const RpropConstants& constants, Eigen::Index resident,
        const Loss& loss_params)
      : train(data),
        layout{h, data.data().layout},
        k(constants),
        mean_squared(loss_params.kind == LossKind::squared && !loss_params.skip_no_echo),
        theta(initial_weights(layout, seed)),
        gradient(Eigen::VectorXf::Zero(layout.size())),
        previous_gradient(Eigen::VectorXf::Zero(layout.size())),
        step(Eigen::VectorXf::Constant(layout.size(), constants.initial_step)),
        last_change(Eigen::VectorXf::Zero(layout.size())),
        net(layout, data, resident, loss_params) {}

  PairView train;
  Layout layout;
  RpropConstants k;
  bool mean_squared;
  Eigen::VectorXf theta, gradient, previous_gradient, step, last_change;
  Network net;
  double previous_error = std::numeric_limits<double>::infinity();
};

RpropRun::RpropRun(const PairView& train, int hidden, std::uint64_t seed, const RpropConstants& constants,
                   Eigen::Index resident_pairs, const Loss& loss)
    : state_(std::make_unique<State>(train, hidden, seed, constants, resident_pairs, loss)) {}
RpropRun::~RpropRun() = default;

double RpropRun::epoch() {
  State& s = *state_;
  const RpropConstants& k = s.k;
  const PassResult pass = s.net.pass(s.theta, &s.gradient);
  // iRPROP+ takes a move back when the loss it follows went up; the
  // squared loss over every output compares its mean, as it always did,
  // so that its trainings stay the same bit for bit.
  const double error = s.mean_squared ? pass.mse : pass.loss;
  if (k.variant == RpropVariant::irprop_minus) {
    // iRPROP-: as iRPROP+ below, but a sign change only shrinks the step
    // and skips the move; no weight is ever taken back.
    for (Eigen::Index i = 0; i < s.theta.size(); ++i) {
      float g = s.gradient(i);
      const float product = g * s.previous_gradient(i);
      if (product > 0.0F) {
        s.step(i) = std::min(s.step(i) * k.eta_plus, k.max_step);
      } else if (product < 0.0F) {
        s.step(i) = std::max(s.step(i) * k.eta_minus, k.min_step);
        g = 0.0F;
      }
      s.theta(i) += g > 0.0F ? -s.step(i) : (g < 0.0F ? s.step(i) : 0.0F);
      s.previous_gradient(i) = g;
    }
    s.previous_error = error;
    return pass.mse;
  }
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
  return pass.mse;
}

double RpropRun::error_gradient(Eigen::VectorXf& gradient) {
  State& s = *state_;
  gradient.resize(s.layout.size());
  return s.net.pass(s.theta, &gradient).loss;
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

namespace {

// train_network, or with `start` a warm start from its weights, which are
// then the first candidate (validated before the first iteration).
TrainOutcome train_from(const ForwardModel* start, const PairView& train, const PairView& validation,
                        const TrainParams& params, const TrainControl& control, const TrainProgress& where) {
  const int hidden = start != nullptr ? start->hidden() : params.hidden;
  RpropRun run(train, hidden, params.seed, params.rprop, params.resident_pairs, params.loss);
  const Layout layout{hidden, train.data().layout};
  Network check(layout, validation, params.resident_pairs);

  const bool direction = params.criterion != Criterion::mse;
  auto validation_error = [&](const Eigen::VectorXf& theta) {
    return criterion_error(params.criterion, check.pass(theta, nullptr, direction));
  };
  TrainOutcome out;
  double best_error = std::numeric_limits<double>::infinity();
  if (start != nullptr) {
    run.set_parameters(from_model(layout, *start));
    best_error = validation_error(run.parameters());
  }
  Eigen::VectorXf best = run.parameters();
  int stale_validations = 0;
  TrainProgress progress = where;
  progress.hidden = hidden;

  for (int iteration = 1; iteration <= params.max_iterations; ++iteration) {
    if (control.cancelled()) {
      out.cancelled = true;
      out.stop = StopReason::cancelled;
      break;
    }
    out.train_mse = run.epoch();
    out.iterations = iteration;
    if (iteration % params.validate_every == 0 || iteration == params.max_iterations) {
      const Eigen::VectorXf& theta = run.parameters();
      const double v_error = validation_error(theta);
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
      if (stale_validations >= params.patience) {
        out.stop = StopReason::patience;
        break;
      }
    }
  }

  // If training never validated (cancelled at once), the initial weights
  // are the best known.
  out.model = to_model(layout, best);
  const PassResult final_pass = check.pass(best, nullptr, true);
  out.validation_mse = final_pass.mse;
  out.validation_direction_accuracy = final_pass.direction_accuracy;
  out.validation_error = criterion_error(params.criterion, final_pass);
  return out;
}

}  // namespace

TrainOutcome train_network(const PairView& train, const PairView& validation, const TrainParams& params,
                           const TrainControl& control, const TrainProgress& where) {
  return train_from(nullptr, train, validation, params, control, where);
}

TrainOutcome train_network_from(const ForwardModel& start, const PairView& train, const PairView& validation,
                                const TrainParams& params, const TrainControl& control, const TrainProgress& where) {
  return train_from(&start, train, validation, params, control, where);
}

}  // namespace corvid
