#include "corvid/encoding.hpp"

#include <catch2/catch.hpp>

using namespace corvid;

namespace {
Frame frame(float forward, float turn, Distances d) {
  Frame f;
  f.motors = {forward, turn};
  f.distances_m = d;
  return f;
}
}  // namespace

TEST_CASE("input encoding: two frames and the candidate, distances over 3 m clamped to [0, 1]") {
  Distances d_prev;
  d_prev << 0.3F, 0.6F, 1.5F, 3.0F, 4.5F, 0.0F, 2.4F, 1.2F;
  Distances d_last;
  d_last << 0.6F, 0.9F, 1.8F, 6.0F, 0.15F, 0.3F, 2.7F, 0.9F;
  const ModelInput x = encode_input(frame(0.3F, 0.0F, d_prev), frame(0.0F, -0.6F, d_last), {0.0F, -1.0F});

  const float expected[kInputSize] = {0.3F,  0.0F, 0.1F, 0.2F, 0.5F, 1.0F,  1.0F, 0.0F, 0.8F, 0.4F, 0.0F,
                                      -0.6F, 0.2F, 0.3F, 0.6F, 1.0F, 0.05F, 0.1F, 0.9F, 0.3F, 0.0F, -1.0F};
  for (int i = 0; i < kInputSize; ++i) {
    INFO("input " << i);
    CHECK(x(i) == Approx(expected[i]).margin(1e-6));
  }
}

TEST_CASE("target encoding: distance change x10, clamped to [-1, 1]") {
  Distances last = Distances::Constant(1.0F);
  Distances next;
  next << 1.05F, 1.5F, 0.8F, 1.0F, 0.97F, 0.9F, 1.1F, 0.0F;
  const ModelOutput t = encode_target(last, next);
  const float expected[kOutputSize] = {0.5F, 1.0F, -1.0F, 0.0F, -0.3F, -1.0F, 1.0F, -1.0F};
  for (int i = 0; i < kOutputSize; ++i) {
    INFO("output " << i);
    CHECK(t(i) == Approx(expected[i]).margin(1e-5));
  }
}

TEST_CASE("decoding: last + output / 10, clamped to [0.1, 6.0] m") {
  Distances last;
  last << 1.0F, 0.12F, 5.95F, 2.0F, 0.1F, 3.0F, 0.5F, 6.0F;
  ModelOutput out;
  out << 0.5F, -1.0F, 1.0F, -0.25F, 0.0F, 0.0F, -0.4F, -1.0F;
  const Distances p = decode_prediction(last, out);
  const float expected[kSensorCount] = {1.05F, 0.1F, 6.0F, 1.975F, 0.1F, 3.0F, 0.46F, 5.9F};
  for (int i = 0; i < kSensorCount; ++i) {
    INFO("sensor " << i);
    CHECK(p(i) == Approx(expected[i]).margin(1e-5));
  }
}

TEST_CASE("encode then decode recovers a change inside the +/-10 cm range") {
  Distances last = Distances::Constant(2.0F);
  Distances next = last;
  next(3) = 2.07F;
  const Distances back = decode_prediction(last, encode_target(last, next));
  CHECK(back(3) == Approx(2.07F).margin(1e-5));
  CHECK(back(0) == Approx(2.0F));
}
