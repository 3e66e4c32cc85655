#include "corvid/fault_detection.hpp"
#include "corvid/rng.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace corvid;

namespace {

// A robot driving steadily towards what sonar 0 sees: each step the model
// predicts 5 cm nearer and the sonar measures that with 1 cm noise.
struct Drive {
  Rng rng{11};
  Frame previous;
  float true_m = 4.0F;
  float noise() { return 0.01F * (rng.uniform() * 2.0F - 1.0F) * 1.7320508F; }
  // One step: returns the frame measured; `bias_m` and `reversed` model a
  // fault on sonar 0.
  Frame step(ResidualMonitor& m, float bias_m = 0.0F, bool reversed = false) {
    const float change = true_m > 1.0F ? -0.05F : 0.05F;
    true_m += change;
    Frame measured;
    measured.distances_m = Distances::Constant(2.0F);
    for (int i = 0; i < kSensorCount; ++i) measured.distances_m(i) = 2.0F + 0.05F * static_cast<float>(i) + noise();
    measured.distances_m(0) = reversed ? previous.distances_m(0) - change + noise() : true_m + bias_m + noise();
    Distances predicted = previous.distances_m;
    predicted(0) = previous.distances_m(0) + change;
    m.observe(predicted, previous, measured);
    previous = measured;
    m.mark(measured);
    return measured;
  }
  Drive() {
    previous.distances_m = Distances::Constant(2.0F);
    previous.distances_m(0) = true_m;
  }
};

FaultDetectionParams on() {
  FaultDetectionParams p;
  p.enabled = true;
  return p;
}

}  // namespace

TEST_CASE("switched off, the monitor never marks anything") {
  ResidualMonitor m;
  Drive d;
  for (int s = 0; s < 2000; ++s) CHECK(d.step(m, 0.5F).status[0] == SensorStatus::ok);
}

TEST_CASE("healthy residuals raise nothing; a residual far outside its usual size does, and clears") {
  ResidualMonitor m(on());
  Drive d;
  for (int s = 0; s < 3000; ++s) REQUIRE(d.step(m).status[0] == SensorStatus::ok);
  CHECK(m.episodes(0) == 0);
  // 10 cm off the prediction each step, against a 1 cm usual error.
  int delay = -1;
  for (int s = 0; s < 200 && delay < 0; ++s) {
    if (d.step(m, 0.0F).status[0] == SensorStatus::ok) {
      d.previous.distances_m(0) -= 0.10F;  // the prediction will miss by 10 cm
    } else {
      delay = s;
    }
  }
  // Not in the warm-up, not on one step: within a few dozen.
  CHECK(delay > 5);
  CHECK(delay < 120);
  CHECK(m.suspect(0));
  CHECK(m.episodes(0) == 1);
  for (int s = 1; s < kSensorCount; ++s) CHECK_FALSE(m.suspect(s));
  // Healthy again: cleared after a while, never at once.
  CHECK(d.step(m).status[0] == SensorStatus::suspect);
  int cleared = -1;
  for (int s = 0; s < 600 && cleared < 0; ++s) {
    if (d.step(m).status[0] == SensorStatus::ok) cleared = s;
  }
  CHECK(cleared > 20);
  CHECK(m.episodes(0) == 1);
}

TEST_CASE("a sonar that moves against the model's expected direction becomes suspect") {
  ResidualMonitor m(on());
  Drive d;
  for (int s = 0; s < 500; ++s) d.step(m);
  CHECK(m.agreement(0) > 0.9F);
  int delay = -1;
  for (int s = 0; s < 300 && delay < 0; ++s) {
    if (d.step(m, 0.0F, true).status[0] == SensorStatus::suspect) delay = s;
  }
  CHECK(delay > 0);
  CHECK(m.agreement(0) < 0.25F);
}

TEST_CASE("a sonar not ok in either frame is not judged, and reset forgets the baseline") {
  ResidualMonitor m(on());
  Frame a, b;  // every distance 6 m
  a.status[3] = SensorStatus::failed;
  for (int s = 0; s < 400; ++s) m.observe(b.distances_m, a, b);              // exactly right
  for (int s = 0; s < 100; ++s) m.observe(Distances::Constant(5.0F), a, b);  // then 1 m off
  CHECK_FALSE(m.suspect(3));
  CHECK(m.suspect(0));
  m.reset();
  CHECK_FALSE(m.suspect(0));
  CHECK(m.episodes(0) == 0);
}
