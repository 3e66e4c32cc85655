// iRPROP+ against iRPROP- on a hand-made case: the only difference between
// them is what happens to a weight whose gradient changes sign after the
// error went up, and a first step far too large makes that happen.
#include "corvid/trainer.hpp"

#include <catch2/catch.hpp>

using namespace corvid;

namespace {
Dataset small_set() {
  Rng rng(31);
  Dataset d;
  d.inputs.resize(kInputSize, 12);
  d.targets.resize(kOutputSize, 12);
  for (Eigen::Index i = 0; i < d.inputs.size(); ++i) d.inputs(i) = rng.uniform(-1.0F, 1.0F);
  for (Eigen::Index i = 0; i < d.targets.size(); ++i) d.targets(i) = rng.uniform(-0.5F, 0.5F);
  d.changes_m = d.targets * 0.1F;
  return d;
}

RpropConstants overshooting(RpropVariant variant) {
  RpropConstants k;
  k.variant = variant;
  k.initial_step = 0.7F;
  return k;
}
}  // namespace

TEST_CASE("after an overshoot iRPROP+ takes the flipped weights back and iRPROP- leaves them") {
  const Dataset d = small_set();
  RpropRun plus(d, 3, 5, overshooting(RpropVariant::irprop_plus));
  RpropRun minus(d, 3, 5, overshooting(RpropVariant::irprop_minus));
  const Eigen::VectorXf start = plus.parameters();
  REQUIRE(minus.parameters() == start);
  Eigen::VectorXf g0;
  plus.error_gradient(g0);

  // The first step is the same rule in both: every weight against its
  // gradient by the initial step.
  const double e0 = plus.epoch();
  CHECK(minus.epoch() == e0);
  const Eigen::VectorXf moved = plus.parameters();
  REQUIRE(minus.parameters() == moved);
  for (Eigen::Index i = 0; i < start.size(); ++i) {
    if (g0(i) != 0.0F) CHECK(std::abs(moved(i) - start(i)) == Approx(0.7F));
  }
  Eigen::VectorXf g1;
  plus.error_gradient(g1);

  const double e1 = plus.epoch();
  REQUIRE(minus.epoch() == e1);
  REQUIRE(e1 > e0);  // the premise: the first step made the error worse
  const Eigen::VectorXf after_plus = plus.parameters();
  const Eigen::VectorXf after_minus = minus.parameters();
  int flipped = 0;
  for (Eigen::Index i = 0; i < start.size(); ++i) {
    INFO("parameter " << i << ": gradients " << g0(i) << " then " << g1(i));
    if (g0(i) * g1(i) < 0.0F) {
      ++flipped;
      CHECK(after_plus(i) == Approx(start(i)).margin(1e-6));  // taken back
      CHECK(after_minus(i) == moved(i));                      // left where it was
    } else if (g0(i) * g1(i) > 0.0F) {
      // Same sign: both grow the step by eta+ and move on.
      CHECK(after_plus(i) == after_minus(i));
      CHECK(std::abs(after_plus(i) - moved(i)) == Approx(0.7F * 1.2F));
    }
  }
  CHECK(flipped > 0);
}
