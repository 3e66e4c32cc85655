// A sonar the model's residuals doubt, as corvidd's loop reports it: the
// control step on the register-level fakes with fault detection on, a model
// that predicts the rig's room exactly, and one SRF02 made to read 40 cm
// long (a transducer or timing fault no single reading betrays).
#include "step_rig.hpp"
#include "suspect_reports.hpp"
#include "test_support.hpp"

#include <catch2/catch.hpp>

#include <string>

using namespace corvid;
using corvid::test::count_of;

namespace {

StepOptions watching() {
  StepOptions o;
  o.fault_detection.enabled = true;
  o.fault_detection.warmup_steps = 20;  // the room never changes: a short baseline is the same baseline
  return o;
}

// The rig watched as corvidd's loop watches it.
struct Watched {
  test::StepRig rig{watching()};
  test::KnowsTheRoom truth{rig.model};
  SuspectReports suspects{rig.reports.sink()};
  Watched() { rig.source = &truth; }
  // One step and its reports; the sonar's status in the frame.
  SensorStatus step(int sonar, std::string& log) {
    const StepResult& r = rig.run();
    suspects.update(rig.step.fault_monitor());
    log += rig.taken();
    return r.record.frame.status[static_cast<std::size_t>(sonar)];
  }
};

}  // namespace

TEST_CASE("a sonar driven wrong is reported suspect once when it starts and once when it ends") {
  Watched w;
  test::StepRig& rig = w.rig;
  const SuspectReports& suspects = w.suspects;
  std::string log;
  auto step = [&] { return w.step(3, log); };
  for (int s = 0; s < 100; ++s) REQUIRE(step() == SensorStatus::ok);
  CHECK(log.empty());
  CHECK(suspects.mask() == 0);

  rig.bus.chip(0x73)->offset_cm = 40.0;
  int started = -1;
  for (int s = 0; s < 200 && started < 0; ++s) {
    if (step() == SensorStatus::suspect) started = s;
  }
  REQUIRE(started >= 0);
  CHECK(suspects.mask() == 1U << 3U);
  // The fault goes on: still suspect, still told once.
  for (int s = 0; s < 100; ++s) REQUIRE(step() == SensorStatus::suspect);
  CHECK(count_of(log, "sonar 3 suspect: its readings keep missing the model's predictions") == 1);
  CHECK(count_of(log, "no longer suspect") == 0);

  rig.bus.chip(0x73)->offset_cm = 0.0;
  int ended = -1;
  for (int s = 0; s < 400 && ended < 0; ++s) {
    if (step() == SensorStatus::ok) ended = s;
  }
  REQUIRE(ended >= 0);
  for (int s = 0; s < 100; ++s) REQUIRE(step() == SensorStatus::ok);
  CHECK(suspects.mask() == 0);
  CHECK(count_of(log, "sonar 3 suspect:") == 1);
  CHECK(count_of(log, "sonar 3 no longer suspect (after ") == 1);
  // Only sonar 3's two lines: the others were never doubted.
  CHECK(count_of(log, "\n") == 2);
  for (int i = 0; i < kSensorCount; ++i) CHECK(rig.step.fault_monitor().episodes(i) == (i == 3 ? 1U : 0U));
}

TEST_CASE("a new model forgets the baselines, and a suspicion ends with them") {
  Watched w;
  std::string log;
  for (int s = 0; s < 60; ++s) w.step(5, log);
  w.rig.bus.chip(0x75)->offset_cm = 40.0;
  for (int s = 0; s < 200 && w.suspects.mask() == 0; ++s) w.step(5, log);
  REQUIRE(w.suspects.mask() == 1U << 5U);
  w.rig.step.model_changed();
  w.step(5, log);
  CHECK(w.suspects.mask() == 0);
  CHECK(count_of(log, "sonar 5 suspect:") == 1);
  CHECK(count_of(log, "sonar 5 no longer suspect") == 1);
}
