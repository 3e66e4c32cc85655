// The control step on the register-level fakes, wired as corvidd wires it:
// eight SRF02s on a fake bus, the simulated Sabertooth behind a supervised
// link, the loop's reports through the daemon's queue, a virtual clock.
#pragma once

#include "report_queue.hpp"

#include "corvid/control_step.hpp"
#include "corvid/drivers/sabertooth_link.hpp"
#include "corvid/drivers/srf02.hpp"
#include "corvid/sim/fake_srf02_bus.hpp"
#include "corvid/sim/sim_sabertooth.hpp"

#include <catch2/catch.hpp>

#include <string>
#include <thread>
#include <vector>

namespace corvid::test {

// The rig's sonars read 250 + 10 i cm, standing still or not.
inline float rig_room_m(int sonar) {
  return 2.5F + 0.1F * static_cast<float>(sonar);
}

// A model that knows the rig's room: it plans with `model` but predicts
// exactly what a healthy sonar reads next, so the residual monitor sees a
// residual only where a fault is.
class KnowsTheRoom final : public PlanSource {
 public:
  explicit KnowsTheRoom(const ForwardModel& model) : model_(model) {
    for (int i = 0; i < kSensorCount; ++i) room_m_(i) = rig_room_m(i);
  }
  Plan plan(const Planner& planner, const History& history, const Clearance& room, Goal goal, float epsilon,
            Rng& rng) const override {
    Plan p = planner.plan(model_, history, room, goal, epsilon, rng);
    p.predicted_next_m = room_m_;
    p.predicted_m.fill(room_m_);
    return p;
  }

 private:
  const ForwardModel& model_;
  Distances room_m_;
};

// Full speed ahead, always: the governor alone decides what happens (a
// reckless plan source, as a test of the governor and nothing else).
class FullAhead final : public PlanSource {
 public:
  Plan plan(const Planner&, const History& history, const Clearance&, Goal, float, Rng&) const override {
    Plan p;
    p.action = Action::accelerate;
    p.motors = MotorState{1.0F, 0.0F};
    p.predicted_next_m = history.last.distances_m;
    return p;
  }
};

// The fake bus's readings do not follow the motion, which the stall
// detector rightly takes for a stall: off, but where a test turns it on.
inline PlannerParams rig_planner() {
  PlannerParams p;
  p.safety.stall_detection = false;
  return p;
}

struct StepRig {
  ManualClock clock;
  sim::FakeSrf02Bus bus{clock};
  sim::SimSabertooth serial{clock};
  ReportQueue reports;                          // the loop's
  std::vector<std::string> supervisor_reports;  // the link supervisor's
  Srf02Array sonars;
  SabertoothLink link;
  ControlStep step;
  Rng rng{3};
  ForwardModel model = ForwardModel::random(8, rng);
  // Members set: the step runs on this ensemble, as corvidd's loop does.
  ForwardEnsemble ensemble;
  // Bring a lost link back before each step, on this thread, as the
  // simulated robot does; off when a test runs the supervisor elsewhere.
  bool supervise_before_steps = true;
  // What run() plans with; the random model when null.
  const PlanSource* source = nullptr;

  explicit StepRig(const StepOptions& options = {})
      : sonars(
            [&]() -> I2cBus& {
              // Open space all round: every action is allowed.
              for (int i = 0; i < kSensorCount; ++i) {
                bus.add(static_cast<std::uint8_t>(0x70 + i), static_cast<double>(rig_room_m(i)) * 100.0);
              }
              return bus;
            }(),
            Srf02ArrayConfig{}, reports.sink()),
        link(serial, SabertoothConfig{}, reports.sink(),
             [this](Severity, const char* text) { supervisor_reports.emplace_back(text); }),
        step(sonars, link, clock, rig_planner(), 7, options) {
    serial.keep_bytes(false);
    bus.keep_transfers(false);
    REQUIRE(link.supervise(clock.now_ms()));
  }
  const StepResult& run(ControlMode mode = ControlMode::explore) {
    if (supervise_before_steps) link.supervise(clock.now_ms());
    StepCommand c;
    c.mode = mode;
    const StepResult& r = source != nullptr  ? step.run(*source, c, nullptr)
                          : ensemble.empty() ? step.run(model, c, nullptr)
                                             : step.run(ensemble, c, nullptr);
    clock.advance_ms(160);
    return r;
  }
  // One supervisor attempt on a thread of its own, as corvidd runs it.
  bool supervise_elsewhere() {
    bool up = false;
    std::thread([&] { up = link.supervise(clock.now_ms()); }).join();
    return up;
  }
  // The loop's reports so far, one line each.
  std::string taken() {
    std::string all;
    reports.drain([&](const ReportQueue::Item& item) { all += std::string(item.text) + "\n"; });
    return all;
  }
};

}  // namespace corvid::test
