#include "corvid/control_step.hpp"

#include <cmath>

namespace corvid {
namespace {

// An escape from a deadlock backs this far, or until the trail ends: far
// enough to bring a body-side echo inside the minimum back out to a range
// the sonars read and a front corner off what it touched, short enough to
// stay on ground the trail's dead reckoning (the commanded motion) has
// right.
constexpr float kEscape_m = 0.20F;
// At half speed: the back pair sees only part of what is behind.
constexpr float kEscapeSpeed = 0.5F;
// A stalled direction stays refused until the robot has moved
// StallDetector::kPullAway_m the other way or turned this much (the face
// now meets it at another angle), or for memory_timeout_s, after which it
// may try again.
constexpr float kUnstall_rad = 0.3F;

}  // namespace

ControlStep::ControlStep(SonarArray& sonars, MotorDriver& tracks, Clock& clock, const PlannerParams& planner,
                         std::uint64_t seed, const StepOptions& options)
    : sonars_(sonars),
      tracks_(tracks),
      clock_(clock),
      planner_(planner),
      rng_(seed),
      explorer_(options.exploration),
      monitor_(options.fault_detection) {}

void ControlStep::mark_stuck_sonars(Frame& frame) {
  std::array<bool, kSensorCount> same{};
  int changed = 0;
  for (int i = 0; i < kSensorCount; ++i) {
    const auto s = static_cast<std::size_t>(i);
    same[s] = have_previous_ && frame.status[s] == SensorStatus::ok && frame.distances_m(i) == previous_.distances_m(i);
    changed += have_previous_ && frame.status[s] == SensorStatus::ok && !same[s] ? 1 : 0;
  }
  // Evidence that the robot moves: it was driven and the other sonars saw
  // the room change. When every reading holds still the robot is what is
  // stuck (blocked, lifted, tracks slipping), not its sonars.
  const bool moving =
      std::abs(frame.motors.forward) + std::abs(frame.motors.turn) > 0.05F && changed >= kStuckWitnesses;
  for (int i = 0; i < kSensorCount; ++i) {
    const auto s = static_cast<std::size_t>(i);
    int& unchanged = unchanged_steps_[s];
    if (!same[s]) {
      unchanged = 0;
    } else if (moving) {
      ++unchanged;
    }
    // Kept stuck while the value does not change, even standing still.
    if (unchanged >= kStuckSteps) frame.status[s] = SensorStatus::stuck;
  }
}

void ControlStep::watch_for_stall(const Frame& frame, float dt_s, const SafetyParams& safety) {
  stall_found_ = false;
  if (!safety.enabled || !safety.stall_detection) {
    stalled_ = 0;
    return;
  }
  const StallDetector::Stall found = stall_.update(frame, applied_, dt_s, safety);
  stall_found_ = found.direction != 0;
  if (stall_found_) {
    // The dead reckoning moved the memory and the trail by motion that did
    // not happen: what was behind a robot pushing forward is no nearer.
    memory_.undo(found.travel_m, found.over_s);
    trail_.undo(found.travel_m, found.over_s);
    free_space_.undo(found.travel_m, found.over_s);
    memory_.feel(found.direction, safety);
    stalled_ = found.direction;
    stalled_s_ = 0.0F;
    unstalled_m_ = 0.0F;
    unstalled_rad_ = 0.0F;
    return;
  }
  if (stalled_ == 0) return;
  stalled_s_ += dt_s;
  const float advance_m = applied_.forward * safety.full_speed_mps * dt_s;
  if ((advance_m > 0.0F) != (stalled_ > 0)) unstalled_m_ += std::abs(advance_m);
  unstalled_rad_ += std::abs(applied_.turn) * safety.full_turn_rps * dt_s;
  if (unstalled_m_ >= StallDetector::kPullAway_m || unstalled_rad_ >= kUnstall_rad ||
      stalled_s_ >= safety.memory_timeout_s) {
    stalled_ = 0;
  }
}

bool ControlStep::set_planner(const PlannerParams& params) {
  // Checked here, by the constructor's own check, so that it cannot throw
  // in the loop.
  if (planner_params_error(params) != nullptr) return false;
  planner_ = Planner(params);
  return true;
}

void ControlStep::set_options(const StepOptions& options) {
  if (options.exploration != explorer_.params()) explorer_ = Explorer(options.exploration);
  if (options.fault_detection != monitor_.params()) monitor_ = ResidualMonitor(options.fault_detection);
}

void ControlStep::reset() {
  unchanged_steps_ = {};
  have_previous_ = false;
  commanded_ = MotorState{};
  applied_ = MotorState{};
  forget_surroundings();
  have_prediction_ = false;
  blocked_steps_ = 0;
  blocked_s_ = 0.0F;
  escape_left_m_ = 0.0F;
}

void ControlStep::forget_surroundings() {
  echo_hold_.reset();
  memory_.reset();
  trail_.reset();
  free_space_.reset();
  // Freed by hand, it may have been moved off what it pushed against.
  stall_.reset();
  stalled_ = 0;
}

bool ControlStep::stop() {
  commanded_ = MotorState{};
  // A stop that did not reach the driver leaves the tracks on the last
  // command until its timeout.
  const bool stopped = tracks_.stop();
  if (stopped) applied_ = MotorState{};
  return stopped;
}

const StepResult& ControlStep::run(const ForwardModel& model, const StepCommand& command, StepRecorder* recorder) {
  return run(ModelPlanSource(model), command, recorder);
}

const StepResult& ControlStep::run(const ForwardEnsemble& models, const StepCommand& command, StepRecorder* recorder) {
  // One member is the thesis's model: its own, cheaper path.
  if (models.size() == 1) return run(ModelPlanSource(models.member(0)), command, recorder);
  return run(EnsemblePlanSource(models), command, recorder);
}

const StepResult& ControlStep::run(const PlanSource& source, const StepCommand& command, StepRecorder* recorder) {
  StepResult& r = result_;
  r.started_ns = clock_.now_ns();
  r.escaping = false;
  // Sonars that fire together must not hear each other: one group at a
  // time, each given the full ranging time before it is read.
  for (std::size_t g = 0; g < sonars_.group_count(); ++g) {
    sonars_.fire_group(g);
    clock_.sleep_until_ns(clock_.now_ns() + static_cast<std::int64_t>(sonars_.ranging_ms()) * 1'000'000);
    sonars_.collect_group(g);
  }
  sonars_.end_cycle();

  Frame& frame = r.record.frame;
  frame.timestamp_ms = r.started_ns / 1'000'000;
  // A driver that heard nothing for its timeout has stopped the tracks by
  // itself (a stalled step, writes that failed); until then they run on the
  // last command it heard. The frame says what they did.
  const std::int64_t timeout_ms = tracks_.command_timeout_ms();
  if (timeout_ms > 0 && r.started_ns - applied_ns_ > timeout_ms * 1'000'000) {
    applied_ = MotorState{};
    commanded_ = MotorState{};
  }
  frame.motors = applied_;
  sonars_.fill_frame(frame);
  mark_stuck_sonars(frame);
  if (have_prediction_ && have_previous_) {
    monitor_.observe(predicted_m_, previous_, frame);
    explorer_.observe(predicted_region_, predicted_m_, frame);
  }
  monitor_.mark(frame);
  const SafetyParams& safety = planner_.params().safety;
  const float dt_s = have_previous_ ? static_cast<float>(frame.timestamp_ms - previous_.timestamp_ms) / 1000.0F : 0.0F;
  if (command.mode == ControlMode::paused) forget_surroundings();
  if (applied_.forward * static_cast<float>(escape_dir_) > 0.0F) {
    escape_left_m_ -= std::abs(applied_.forward) * safety.full_speed_mps * dt_s;
  }
  echo_hold_.update(frame, applied_, dt_s, safety);
  memory_.update(frame, applied_, dt_s, safety);
  trail_.update(applied_, dt_s, safety);
  free_space_.update(frame, applied_, dt_s, safety);
  watch_for_stall(frame, dt_s, safety);
  if (!have_previous_) {
    before_ = frame;
    previous_ = frame;
    have_previous_ = true;
  }

  bool any_sonar = false;
  for (SensorStatus s : frame.status) any_sonar = any_sonar || s == SensorStatus::ok || s == SensorStatus::no_echo;
  r.halted = sonars_.bus_down() || !any_sonar;

  bool predicted = false;  // the plan's next distances predict the chosen motion
  Clearance room = governed_room(echo_hold_, memory_, trail_, frame, safety);
  room.back_max = std::min(room.back_max, free_space_.back_limit(safety));
  if (stalled_ > 0) room.ahead_m = 0.0F;
  if (stalled_ < 0) {
    room.behind_m = 0.0F;
    room.back_max = 0.0F;
    room.escape_back = 0.0F;
  }
  r.room = room;
  r.stalled = stalled_;
  memory_.snapshot(r.memory);
  const bool no_advance = govern(MotorState{1.0F, 0.0F}, room, safety).forward == 0.0F;
  if (r.halted || command.mode == ControlMode::paused) {
    // Blind or told to stay: stop, whatever the planner would say.
    r.plan = Plan{};
    r.plan.predicted_next_m = frame.distances_m;
  } else {
    if (command.mode == ControlMode::manual) {
      // A person's command, no plan; held to the governor below as any.
      r.plan = Plan{};
      r.plan.motors = command.manual;
      r.plan.predicted_next_m = frame.distances_m;
    } else {
      const float epsilon = command.mode == ControlMode::explore ? 1.0F : command.epsilon;
      // Planned from the last command sent, or from standstill after a
      // failed one, whatever the tracks still coast on.
      Frame from = frame;
      from.motors = commanded_;
      r.plan = source.plan(planner_, History{before_, previous_, from}, room, command.goal, epsilon, rng_);
      predicted = explorer_.choose(r.plan, frame, room, safety, rng_);
    }
    // The governor has the last word over whatever chose the motors (the
    // planner and babbling govern their own already; any other source of
    // plans is held to the same). A change means the plan's prediction was
    // for a motion that will not happen.
    const MotorState governed = govern(r.plan.motors, room, safety);
    if (governed.forward != r.plan.motors.forward || governed.turn != r.plan.motors.turn) {
      r.plan.motors = governed;
      predicted = false;
    }
    // A command the driver gives no power to is a standstill, and the
    // frame, the dead reckoning and the next plan must say so. The
    // governor's limit shrinks with the room ahead, which the commanded
    // creep keeps shrinking (the memory moves obstacles nearer by it,
    // whether the tracks moved or not), so that speed never reaches zero
    // by itself; and the actions turn only from standstill. The robot
    // stood facing the obstacle, unable to turn away.
    if ((r.plan.motors.forward != 0.0F || r.plan.motors.turn != 0.0F) && tracks_.stands_still(r.plan.motors)) {
      r.plan.motors = MotorState{};
      predicted = false;
    }
    // Blocked long enough: back out over the ground it came by, whatever
    // the planner wants (it may not know the way out: backing need not
    // serve the goal).
    // Never under a person's hands: the way out is theirs to drive.
    if (escape_left_m_ <= 0.0F && no_advance && safety.escape_after_s > 0.0F && blocked_s_ >= safety.escape_after_s &&
        command.mode != ControlMode::manual) {
      escape_left_m_ = kEscape_m;
      escape_dir_ = -1;
    }
    // Stalled against something no sonar hears: pull away from it, as a
    // bumper would.
    if (stall_found_) {
      escape_left_m_ = StallDetector::kPullAway_m;
      escape_dir_ = -stalled_;
    }
    if (escape_left_m_ > 0.0F) {
      const float way = static_cast<float>(escape_dir_);
      const MotorState away = govern(MotorState{way * kEscapeSpeed, 0.0F}, room, safety);
      if (away.forward * way > 0.0F && !tracks_.stands_still(away)) {
        // The plan's own prediction where the motion is one of its
        // candidates; else, as babbling's, no action of the five (the
        // record carries the motors) and no prediction.
        r.plan.action = Action::hold;
        r.plan.predicted_next_m = frame.distances_m;
        for (int c = 0; c < kActionCount; ++c) {
          const auto slot = static_cast<std::size_t>(c);
          if (r.plan.candidates[slot].forward == away.forward && r.plan.candidates[slot].turn == away.turn) {
            r.plan.action = kAllActions[slot];
            r.plan.predicted_next_m = r.plan.predicted_m[slot];
            break;
          }
        }
        r.plan.motors = away;
        r.plan.explored = false;
        r.escaping = true;
        predicted = false;
      } else {
        escape_left_m_ = 0.0F;  // the ground it may move over has ended
      }
    }
  }
  if (!r.escaping) escape_left_m_ = 0.0F;
  r.drive_ok = tracks_.drive(r.plan.motors);
  if (r.drive_ok) {
    applied_ = r.plan.motors;
    applied_ns_ = clock_.now_ns();
  } else {
    // The command never reached the tracks: they coast on the last one
    // that did until the driver's timeout, which the next frame records.
    // Recording this one would teach the model motion that did not
    // happen; planning on from zero makes the speeds ramp up again after
    // the link comes back.
    r.halted = true;
    r.plan.motors = MotorState{};
    r.escaping = false;
    predicted = false;
  }
  r.applied = applied_;
  // The standstill detector: asked to drive, not advancing (at most
  // turning on the spot), and no advance allowed. A robot that stays so
  // for long is boxed in, not idle.
  const bool driving = !r.halted && command.mode != ControlMode::paused;
  const bool not_advancing = applied_.forward == 0.0F;
  const bool blocked = driving && not_advancing && no_advance;
  blocked_steps_ = blocked ? blocked_steps_ + 1 : 0;
  blocked_s_ = blocked ? blocked_s_ + dt_s : 0.0F;
  r.blocked_steps = blocked_steps_;
  have_prediction_ = predicted && !r.plan.model_failed;
  predicted_m_ = r.plan.predicted_next_m;
  predicted_region_ = Explorer::region(frame, r.plan.action);

  r.record.goal = command.goal;
  r.record.action = r.plan.action;
  r.record.explored = r.plan.explored;
  r.record.mode = command.mode;
  r.reward = reward(command.goal, frame.distances_m, planner_.params().rewards);
  r.finished_ns = clock_.now_ns();
  r.step = ++steps_;
  if (recorder != nullptr) recorder->record(r);

  before_ = previous_;
  previous_ = frame;
  commanded_ = r.plan.motors;
  return r;
}

}  // namespace corvid
