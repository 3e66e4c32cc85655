#include "daemon.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <thread>

namespace corvid {

namespace {

using nlohmann::json;

json distances_json(const Distances& d) {
  json a = json::array();
  for (int i = 0; i < kSensorCount; ++i) a.push_back(std::round(static_cast<double>(d(i)) * 1000.0) / 1000.0);
  return a;
}

// `taught`: the name of the taught goal in use, which the step's record
// knows only as Goal::taught.
json step_json(const StepResult& r, const std::string& taught) {
  // An ensemble's members' spread on the action taken (0 for one model).
  float spread_m = 0.0F;
  for (int i = 0; i < kActionCount; ++i) {
    if (kAllActions[static_cast<std::size_t>(i)] == r.plan.action)
      spread_m = r.plan.spread_m[static_cast<std::size_t>(i)];
  }
  json status = json::array();
  for (SensorStatus s : r.record.frame.status) status.push_back(to_string(s));
  // The governor's obstacle memory: the nearest of its points (robot frame,
  // metres), rounded to the centimetre the sonars resolve.
  json points = json::array();
  const auto cm = [](float v) { return std::round(static_cast<double>(v) * 100.0) / 100.0; };
  for (int i = 0; i < r.memory.shown; ++i) {
    const auto& p = r.memory.points_m[static_cast<std::size_t>(i)];
    points.push_back({cm(p[0]), cm(p[1])});
  }
  const json memory{{"count", r.memory.count},
                    {"nearest_m", r.memory.count > 0 ? json(cm(r.memory.nearest_m)) : json(nullptr)},
                    {"turn_limits", {r.room.turn_left, r.room.turn_right}},
                    // The driven trail's cap on backing (safety.back_over_trail_s).
                    {"back_limit", r.room.back_max},
                    // What the trail allows whatever the sides say (safety.escape_trail_s).
                    {"escape_limit", r.room.escape_back},
                    {"points_m", points}};
  json j{{"event", "step"},
         {"step", r.step},
         {"timestamp_ms", r.record.frame.timestamp_ms},
         {"mode", to_string(r.record.mode)},
         {"goal", to_string(r.record.goal)},
         {"action", to_string(r.record.action)},
         {"explored", r.record.explored},
         {"escaping", r.escaping},
         {"stalled", r.stalled},
         {"halted", r.halted},
         {"motors", {r.plan.motors.forward, r.plan.motors.turn}},
         {"distances_m", distances_json(r.record.frame.distances_m)},
         {"status", status},
         {"predicted_next_m", distances_json(r.plan.predicted_next_m)},
         {"predicted_reward", r.plan.predicted_reward},
         {"predicted_spread_m", spread_m},
         {"reward", r.reward},
         {"memory", memory}};
  if (r.record.goal == Goal::taught) j["taught_goal"] = taught;
  return j;
}

}  // namespace

std::string Daemon::latest_step_line() {
  const std::string taught = taught_goal_name();  // its own lock, never under latest_mutex_
  std::lock_guard<std::mutex> lock(latest_mutex_);
  return step_json(latest_, taught).dump();
}

std::string Daemon::model_json() {
  const ModelStore::Entry m = models_.current();
  return json{{"ok", true},
              {"hidden", m.models->hidden()},
              {"members", m.models->size()},
              {"change_inputs", m.models->layout().change_inputs},
              {"history_frames", m.models->layout().frames},
              {"origin", m.origin},
              {"sample_count", m.metadata.sample_count},
              {"validation_direction_accuracy", m.metadata.validation_direction_accuracy},
              {"created_unix_s", m.metadata.created_unix_s},
              {"accepted", models_accepted_.load()},
              {"rejected", models_rejected_.load()}}
      .dump();
}

std::string Daemon::status_json() {
  json j;
  j["ok"] = true;
  // The mode it drives in once armed; disarmed, the tracks stand whatever it says.
  j["mode"] = to_string(static_cast<ControlMode>(mode_.load()));
  {
    std::lock_guard<std::mutex> lock(effect_mutex_);
    j["armed"] = armed_.load();
    j["disarmed_reason"] = disarmed_reason_.empty() ? json(nullptr) : json(disarmed_reason_);
  }
  j["goal"] = goal_name();
  j["taught_goals"] = taught_names_json();
  j["epsilon"] = epsilon_.load();
  if (static_cast<ControlMode>(mode_.load()) == ControlMode::manual) j["manual"] = manual_json();
  j["steps"] = steps_.load();
  j["halted_steps"] = halted_steps_.load();
  // Not advancing while asked to drive, with no advance allowed, this long.
  j["blocked_s"] = static_cast<double>(blocked_steps_.load()) * config_.period_ms / 1000.0;
  // Backing out over the driven trail by itself (safety.escape_after_s).
  j["escaping"] = escaping_.load();
  j["escapes"] = escapes_.load();
  // A direction refused after a stall seen from the readings (+1 forward,
  // -1 backing; safety.stall_detection), and how many were found.
  j["stalled"] = stalled_.load();
  j["stalls"] = stalls_.load();
  j["simulated"] = !options_.sim_world.empty();
  j["loop"] = {
      {"period_ms", config_.period_ms},
      {"overruns", overruns_.load()},
      {"wall_overruns", wall_overruns_.load()},
      {"jitter_us", {{"p50", jitter_.quantile_us(0.5)}, {"p99", jitter_.quantile_us(0.99)}, {"max", jitter_.max_us()}}},
      {"duration_us",
       {{"p50", duration_.quantile_us(0.5)}, {"p99", duration_.quantile_us(0.99)}, {"max", duration_.max_us()}}},
      {"realtime", realtime_noted_.load(std::memory_order_acquire) ? realtime_note_ : std::string("starting")},
      {"reports_dropped", reports_.dropped()},
      {"watchdog_feeds_dropped", watchdog_.dropped()}};
  j["experience_log"] = {{"frames", logged_.load()},
                         {"errors", log_errors_.load()},
                         {"degraded", log_degraded_.load()},
                         {"queue_dropped", queue_.dropped()}};
  j["devices"] = robot_->devices_json();
  // The drivers see a suspect sonar's readings as ok; the residual monitor
  // is what doubts them.
  const std::uint32_t suspect = suspect_sonars_.load(std::memory_order_relaxed);
  json suspects = json::array();
  for (int i = 0; i < kSensorCount; ++i) {
    const bool is = ((suspect >> static_cast<unsigned>(i)) & 1U) != 0U;
    if (is) suspects.push_back(i);
    if (j["devices"].contains("sonars") && j["devices"]["sonars"].size() > static_cast<std::size_t>(i)) {
      j["devices"]["sonars"][static_cast<std::size_t>(i)]["suspect"] = is;
    }
  }
  j["fault_detection"] = {{"suspect", suspects}, {"model_changes", model_changes_.load(std::memory_order_relaxed)}};
  j["control"] = {{"clients_cut_off", clients_cut_off_.load(std::memory_order_relaxed)}};
  j["configuration"] = configuration_json();
  {
    std::lock_guard<std::mutex> lock(train_status_mutex_);
    j["training"] = {{"active", training_.load()},
                     {"state", train_status_},
                     {"kind", train_kind_},
                     {"accepted", models_accepted_.load()},
                     {"rejected", models_rejected_.load()}};
  }
  const ModelStore::Entry m = models_.current();
  j["model"] = {{"hidden", m.models->hidden()},
                {"members", m.models->size()},
                {"change_inputs", m.models->layout().change_inputs},
                {"history_frames", m.models->layout().frames},
                {"origin", m.origin}};
  if (latest_seq_.load() > 0) {
    const std::string taught = taught_goal_name();
    std::lock_guard<std::mutex> lock(latest_mutex_);
    j["last_step"] = step_json(latest_, taught);
  }
  return j.dump();
}

std::string Daemon::handle(const Request& r, bool& subscribe) {
  const json ok{{"ok", true}};
  switch (r.kind) {
    case RequestKind::status: return status_json();
    case RequestKind::set_goal: return set_goal(r);
    case RequestKind::set_mode:
      // Into manual mode standing: no older drive request moves it.
      if (r.mode == ControlMode::manual) manual_at_ns_ = 0;
      set_mode_asked(r.mode, r.mode == ControlMode::paused);
      log_->info("mode set to {} by {}", to_string(r.mode), r.asked_by);
      return ok.dump();
    case RequestKind::set_epsilon:
      epsilon_ = r.epsilon;
      log_->info("epsilon set to {} by {}", r.epsilon, r.asked_by);
      return ok.dump();
    case RequestKind::pause:
      set_mode_asked(ControlMode::paused, true);
      log_->info("paused by {}", r.asked_by);
      return ok.dump();
    case RequestKind::forget:
      // Taken by the loop before its next step: the memory is the loop's.
      forgets_asked_.fetch_add(1, std::memory_order_relaxed);
      log_->warn("told by {} to forget what the governor remembers of the room", r.asked_by);
      return ok.dump();
    case RequestKind::arm:
      set_armed(true, {});
      log_->warn("armed by {}: the tracks may move", r.asked_by);
      return ok.dump();
    case RequestKind::disarm:
      set_armed(false, "not armed: disarmed by " + r.asked_by + "; corvidctl arm drives");
      log_->warn("disarmed by {}", r.asked_by);
      return ok.dump();
    case RequestKind::resume: {
      ControlMode back = static_cast<ControlMode>(mode_.load());
      if (back == ControlMode::paused) {
        std::lock_guard<std::mutex> lock(effect_mutex_);
        back = in_effect_.mode == ControlMode::paused ? ControlMode::goal : in_effect_.mode;
      }
      set_mode_asked(back);
      log_->info("resumed by {}", r.asked_by);
      // Resume leaves a pause, it does not arm: the reply says so.
      if (!armed_.load()) return json{{"ok", true}, {"armed", false}, {"note", disarmed_note()}}.dump();
      return ok.dump();
    }
    case RequestKind::train_now: {
      log_->info("training asked for by {}", r.asked_by);
      std::lock_guard<std::mutex> lock(train_mutex_);
      train_requested_ = true;
      train_cv_.notify_one();
      return ok.dump();
    }
    case RequestKind::model_info: return model_json();
    case RequestKind::model_rollback: {
      if (auto s = models_.rollback(); !s) return error_reply(s.error());
      log_->info("rolled back to the previous model (asked by {})", r.asked_by);
      return ok.dump();
    }
    // These and model_rollback on the slow worker only (submit_slow): they
    // read files or wait for the gate.
    case RequestKind::model_load: return load_model(r);
    case RequestKind::drive: return drive(r);
    case RequestKind::teach_goal: return teach_goal(r);
    case RequestKind::forget_goal: return forget_goal(r);
    case RequestKind::list_goals: return list_goals_json();
    case RequestKind::subscribe: subscribe = true; return ok.dump();
    case RequestKind::reload: log_->info("reload asked for by {}", r.asked_by); return reload_json(reload());
    case RequestKind::fault: {
      log_->info("fault {} on {} injected by {}", to_string(r.fault.kind), to_string(r.fault.device), r.asked_by);
      if (const std::string refused = robot_->inject(r.fault); !refused.empty()) return error_reply(refused);
      // A hung socket thread: this is it, so it sleeps here, and the
      // answer comes when it wakes.
      if (r.fault.device == FaultDevice::socket) std::this_thread::sleep_for(std::chrono::milliseconds(r.fault.value));
      return ok.dump();
    }
  }
  return error_reply("unhandled request");
}

void Daemon::set_mode_asked(ControlMode mode, bool operator_pause) {
  std::lock_guard<std::mutex> lock(effect_mutex_);
  mode_ = static_cast<int>(mode);
  paused_by_operator_ = operator_pause;
  ++modes_asked_;
}

void Daemon::set_armed(bool armed, const std::string& reason) {
  std::lock_guard<std::mutex> lock(effect_mutex_);
  ++arms_asked_;
  armed_ = armed;
  disarmed_reason_ = armed ? std::string() : reason;
}

std::string Daemon::disarmed_note() {
  std::lock_guard<std::mutex> lock(effect_mutex_);
  return disarmed_reason_;
}

ReloadOutcome Daemon::reload() {
  ReloadOutcome out;
  // Only this (the slow worker's) writes in_effect_: the copy stays true
  // while the file is read without the lock.
  DaemonConfig current;
  std::uint64_t modes_asked = 0;
  {
    std::lock_guard<std::mutex> lock(effect_mutex_);
    current = in_effect_;
    modes_asked = modes_asked_;
  }
  auto next = load_config(current.source);
  if (next) apply_overrides(*next, options_.overrides);
  Result<DaemonConfig> merged = next ? merge_reloadable(current, *next) : Error{next.error()};
  if (!merged) {
    out.error = merged.error();
    log_->error("reload refused, running configuration kept: {}", out.error);
    return out;
  }
  bool loop_changed = false, training_changed = false;
  for (const KeyChange& k : changed_keys(current, *next)) {
    if (k.when == Reload::restart) {
      out.refused.push_back(k.key);
      continue;
    }
    out.applied.push_back(k);
    loop_changed = loop_changed || k.when == Reload::next_step;
    training_changed = training_changed || k.when == Reload::next_training;
  }
  const DaemonConfig& m = *merged;
  // Only what changed in the file: a mode or goal set with corvidctl since
  // stays unless the file changes it too.
  if (m.mode != current.mode) {
    // A pause (or any mode) asked while the file was read is newer than
    // the file's: it stays. A reload never arms, and never ends an
    // operator's pause: the file's mode is where resume goes back to.
    std::lock_guard<std::mutex> lock(effect_mutex_);
    if (paused_by_operator_ && m.mode != ControlMode::paused) {
      log_->warn("reload: controller.mode {} not applied while paused with corvidctl: resume applies it",
                 to_string(m.mode));
    } else if (modes_asked_ == modes_asked) {
      mode_ = static_cast<int>(m.mode);
    } else {
      log_->warn("reload: controller.mode {} not applied: a mode was set with corvidctl while the file was read",
                 to_string(m.mode));
    }
  }
  if (m.goal != current.goal) goal_ = static_cast<int>(m.goal);
  if (m.epsilon != current.epsilon) epsilon_ = m.epsilon;
  if (loop_changed) {
    std::lock_guard<std::mutex> lock(settings_mutex_);
    // The taught goal in use is the operator's, not the file's: it stays.
    LoopSettings settings = loop_settings(m);
    settings.taught = pending_settings_.taught;
    pending_settings_ = settings;
    ++pending_generation_;
  }
  if (training_changed) {
    std::lock_guard<std::mutex> lock(train_mutex_);
    learning_ = m.learning;
    train_every_frames_ = m.learning.train_every_frames;
    train_cv_.notify_one();
  }
  if (m.log_level != current.log_level) log_->set_level(spdlog::level::from_str(m.log_level));
  {
    std::lock_guard<std::mutex> lock(effect_mutex_);
    in_effect_ = m;
    ++reloads_;
  }

  std::string applied, refused;
  for (const KeyChange& k : out.applied)
    applied += (applied.empty() ? "" : ", ") + k.key + " (" + to_string(k.when) + ")";
  for (const std::string& k : out.refused) refused += (refused.empty() ? "" : ", ") + k;
  if (!refused.empty()) {
    log_->error("reload: refused {}: needs a restart (systemctl restart corvid); the running value{} kept", refused,
                out.refused.size() > 1 ? "s are" : " is");
  }
  log_->info("configuration reloaded from {}: {}", m.source,
             applied.empty() ? std::string("nothing applied") : "applied " + applied);
  return out;
}

std::string Daemon::reload_json(const ReloadOutcome& outcome) {
  json applied = json::array(), refused = json::array();
  for (const KeyChange& k : outcome.applied) applied.push_back({{"key", k.key}, {"when", to_string(k.when)}});
  for (const std::string& k : outcome.refused) refused.push_back({{"key", k}, {"reason", to_string(Reload::restart)}});
  json j{{"ok", outcome.ok()}, {"applied", applied}, {"refused", refused}};
  if (!outcome.error.empty()) {
    j["error"] = "reload refused, running configuration kept: " + outcome.error;
  } else if (!outcome.refused.empty()) {
    std::string keys;
    for (const std::string& k : outcome.refused) keys += (keys.empty() ? "" : ", ") + k;
    j["error"] = "refused " + keys + ": needs a restart (systemctl restart corvid); running values kept";
  }
  return j.dump();
}

json Daemon::configuration_json() {
  // What the threads hold, not only what the socket thread was told: the
  // loop's settings as it took them, the trainer's, the logger's level.
  DaemonConfig view;
  std::uint64_t reloads = 0;
  {
    std::lock_guard<std::mutex> lock(effect_mutex_);
    view = in_effect_;
    reloads = reloads_;
  }
  bool loop_pending = false;
  {
    std::lock_guard<std::mutex> lock(settings_mutex_);
    view.planner = settings_in_force_.planner;
    view.exploration = settings_in_force_.options.exploration;
    view.fault_detection = settings_in_force_.options.fault_detection;
    view.curriculum = settings_in_force_.curriculum;
    view.sabertooth.deadband = settings_in_force_.deadband;
    view.sabertooth.max_power = settings_in_force_.max_power;
    loop_pending = taken_generation_ != pending_generation_;
  }
  {
    std::lock_guard<std::mutex> lock(train_mutex_);
    view.learning = learning_;
  }
  const auto level = spdlog::level::to_string_view(log_->level());
  view.log_level = std::string(level.data(), level.size());
  if (view.log_level == "warning") view.log_level = "warn";  // spdlog's name for the file's "warn"
  const std::string source = view.source;
  return json{{"source", source}, {"reloads", reloads}, {"loop_pending", loop_pending}, {"values", config_json(view)}};
}

}  // namespace corvid
