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

}  // namespace

TEST_CASE("a sonar driven wrong is reported suspect once when it starts and once when it ends") {
  test::StepRig rig(watching());
  const test::KnowsTheRoom truth(rig.model);
  rig.source = &truth;
  SuspectReports suspects(rig.reports.sink());
  std::string log;
  auto step = [&] {
    const StepResult& r = rig.run();
    suspects.update(rig.step.fault_monitor());
    log += rig.taken();
    return r.record.frame.status[3];
  };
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
  test::StepRig rig(watching());
  const test::KnowsTheRoom truth(rig.model);
  rig.source = &truth;
  SuspectReports suspects(rig.reports.sink());
  std::string log;
  for (int s = 0; s < 60; ++s) rig.run();
  rig.bus.chip(0x75)->offset_cm = 40.0;
  for (int s = 0; s < 200 && suspects.mask() == 0; ++s) {
    rig.run();
    suspects.update(rig.step.fault_monitor());
  }
  REQUIRE(suspects.mask() == 1U << 5U);
  rig.step.model_changed();
  rig.run();
  suspects.update(rig.step.fault_monitor());
  log += rig.taken();
  CHECK(suspects.mask() == 0);
  CHECK(count_of(log, "sonar 5 suspect:") == 1);
  CHECK(count_of(log, "sonar 5 no longer suspect") == 1);
}
