// corvidd's taught goals (issue 41): the file in the state directory, a
// teaching from the frames the loop is reading, and the goal the loop
// scores Goal::taught against.
#include "daemon.hpp"

#include "corvid/taught_goals_file.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

namespace corvid {

namespace {

using nlohmann::json;

json goal_json(const TaughtGoal& goal) {
  json weights = json::array();
  for (int i = 0; i < kSensorCount; ++i) weights.push_back(std::round(goal.weights()(i) * 1000.0F) / 1000.0F);
  int frames = 0;
  for (int k = 0; k < goal.examples(); ++k) frames += goal.example(k).frames;
  return {{"name", std::string(goal.name())}, {"examples", goal.examples()}, {"frames", frames}, {"weights", weights}};
}

// A robot that moves while it is taught smears the place over its path.
constexpr float kStandingMotor = 0.01F;

}  // namespace

std::string Daemon::taught_goals_path() const {
  return config_.state_directory + "/taught-goals.bin";
}

void Daemon::load_taught_goals_at_start() {
  const std::string path = taught_goals_path();
  auto loaded = load_taught_goals(path);
  if (loaded) {
    std::lock_guard<std::mutex> lock(taught_mutex_);
    taught_goals_ = *loaded;
    if (loaded->size() > 0) log_->info("{} taught goal(s) from {}", loaded->size(), path);
    return;
  }
  // Refused, and kept for whoever wants to look: the next teaching would
  // otherwise replace it.
  const std::string aside = path + ".refused";
  std::error_code ec;
  std::filesystem::rename(path, aside, ec);
  log_->error("{}; no goals taught (the file is kept as {}{})", loaded.error(), aside,
              ec ? ": could not move it there: " + ec.message() : "");
}

std::string Daemon::goal_name() {
  const auto goal = static_cast<Goal>(goal_.load());
  if (goal != Goal::taught) return to_string(goal);
  return taught_goal_name();
}

std::string Daemon::taught_goal_name() {
  std::lock_guard<std::mutex> lock(taught_mutex_);
  return taught_name_;
}

void Daemon::hand_to_loop(const TaughtGoal& goal) {
  std::lock_guard<std::mutex> lock(settings_mutex_);
  pending_settings_.taught = goal;
  ++pending_generation_;
}

std::string Daemon::set_goal(const Request& r) {
  if (r.goal == Goal::taught) {
    if (std::string refused = set_taught_goal(r); !refused.empty()) return refused;
  } else {
    goal_ = static_cast<int>(r.goal);
  }
  log_->info("goal set to {} by {}", r.goal == Goal::taught ? r.goal_name : to_string(r.goal), r.asked_by);
  // The curriculum draws its own goals: say so rather than seem to obey.
  if (static_cast<ControlMode>(mode_.load()) == ControlMode::curriculum) {
    return json{{"ok", true},
                {"note",
                 "in curriculum mode the curriculum draws the goal itself; this one is pursued in goal mode "
                 "(corvidctl mode goal)"}}
        .dump();
  }
  return json{{"ok", true}}.dump();
}

nlohmann::json Daemon::taught_names_json() {
  std::lock_guard<std::mutex> lock(taught_mutex_);
  json names = json::array();
  for (int i = 0; i < taught_goals_.size(); ++i) names.push_back(std::string(taught_goals_.at(i).name()));
  return names;
}

std::string Daemon::set_taught_goal(const Request& r) {
  std::lock_guard<std::mutex> lock(taught_mutex_);
  const TaughtGoal* goal = taught_goals_.find(r.goal_name);
  if (goal == nullptr) {
    return error_reply("no goal " + r.goal_name + " has been taught (corvidctl goal list names those that have; " +
                       "corvidctl goal teach " + r.goal_name + " teaches it here)");
  }
  // The loop's copy first: a step that reads the new goal_ before taking
  // it plans one step on the previous taught goal.
  hand_to_loop(*goal);
  taught_name_ = r.goal_name;
  goal_ = static_cast<int>(Goal::taught);
  return {};
}

std::string Daemon::teach_goal(const Request& r) {
  // The frames the loop reads from now on, as it hands them to the log
  // writer: each new step's, until there are enough or the deadline.
  std::vector<Frame> frames;
  std::uint64_t seen = latest_seq_.load(std::memory_order_acquire);
  const auto wait = std::chrono::milliseconds(2000 + 3 * r.frames * config_.period_ms);
  const auto deadline = std::chrono::steady_clock::now() + wait;
  while (static_cast<int>(frames.size()) < r.frames && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    const std::uint64_t seq = latest_seq_.load(std::memory_order_acquire);
    if (seq == seen) continue;
    seen = seq;
    std::lock_guard<std::mutex> lock(latest_mutex_);
    frames.push_back(latest_.record.frame);
  }
  if (static_cast<int>(frames.size()) < r.frames) {
    return error_reply("not taught: " + std::to_string(frames.size()) + " of " + std::to_string(r.frames) +
                       " frames came from the loop in " + std::to_string(wait.count()) + " ms");
  }
  for (const Frame& f : frames) {
    if (std::fabs(f.motors.forward) > kStandingMotor || std::fabs(f.motors.turn) > kStandingMotor) {
      return error_reply(
          "not taught: the robot moved while it was taught; stop it there (corvidctl pause) and teach "
          "again");
    }
  }
  // Only this worker changes the goals: the copy stays theirs while the
  // file is written without the lock, so status never waits on an fsync.
  TaughtGoals next;
  {
    std::lock_guard<std::mutex> lock(taught_mutex_);
    next = taught_goals_;
  }
  auto goal = next.find_or_add(r.goal_name);
  if (!goal) return error_reply("not taught: " + goal.error());
  if (Status taught = (*goal)->teach(frames.data(), static_cast<int>(frames.size())); !taught) {
    return error_reply("not taught: " + taught.error());
  }
  if (Status saved = save_taught_goals(taught_goals_path(), next); !saved) {
    log_->error("teaching {} not kept: {}", r.goal_name, saved.error());
    return error_reply("not taught: " + saved.error() + "; the goals taught before are kept");
  }
  const TaughtGoal& now = *next.find(r.goal_name);
  {
    std::lock_guard<std::mutex> lock(taught_mutex_);
    taught_goals_ = next;
    if (static_cast<Goal>(goal_.load()) == Goal::taught && taught_name_ == r.goal_name) hand_to_loop(now);
  }
  log_->info("goal {} taught by {}: example {} from {} frames", r.goal_name, r.asked_by, now.examples(), frames.size());
  json reply = goal_json(now);
  reply["ok"] = true;
  return reply.dump();
}

std::string Daemon::forget_goal(const Request& r) {
  TaughtGoals next;
  {
    std::lock_guard<std::mutex> lock(taught_mutex_);
    if (static_cast<Goal>(goal_.load()) == Goal::taught && taught_name_ == r.goal_name) {
      return error_reply("goal " + r.goal_name +
                         " is the one being pursued: choose another first (corvidctl goal NAME)");
    }
    next = taught_goals_;
  }
  if (!next.forget(r.goal_name)) return error_reply("no goal " + r.goal_name + " has been taught");
  if (Status saved = save_taught_goals(taught_goals_path(), next); !saved) {
    return error_reply("not forgotten: " + saved.error());
  }
  {
    std::lock_guard<std::mutex> lock(taught_mutex_);
    taught_goals_ = next;
  }
  log_->info("goal {} forgotten (asked by {})", r.goal_name, r.asked_by);
  return json{{"ok", true}}.dump();
}

std::string Daemon::list_goals_json() {
  json programmed = json::array();
  for (Goal g : kAllGoals) programmed.push_back(to_string(g));
  json taught = json::array();
  std::lock_guard<std::mutex> lock(taught_mutex_);
  for (int i = 0; i < taught_goals_.size(); ++i) taught.push_back(goal_json(taught_goals_.at(i)));
  return json{{"ok", true}, {"programmed", programmed}, {"taught", taught}}.dump();
}

}  // namespace corvid
