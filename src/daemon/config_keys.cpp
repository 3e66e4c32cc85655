// corvid.toml's table of keys: every key's name, type and range, units, doc
// sentence and reload class, in the order --check-config prints them.
#include "config_rows.hpp"

#include "corvid/ensemble.hpp"
#include "corvid/obstacle_memory.hpp"

namespace corvid::config_table {

namespace {

Row firing_groups() {
  Row r = base("devices.i2c.firing_groups", CORVID_AT(sonars.groups), "",
               "Sonars fired together, as arrays of positions: cones within a group must not overlap, every "
               "position is in exactly one group, and the groups fire one after another.",
               Reload::restart);
  r.type = "array of arrays of positions 0 to 7";
  r.read = [](const toml::node& n, DaemonConfig& c, std::uint32_t& line) -> std::string {
    const char* expected = "expected an array of arrays of sensor positions 0 to 7";
    const toml::array* a = n.as_array();
    if (a == nullptr) return expected;
    std::vector<std::vector<int>> groups;
    for (const auto& g : *a) {
      line = g.source().begin.line;
      const toml::array* positions = g.as_array();
      if (positions == nullptr) return expected;
      std::vector<int> group;
      for (const auto& p : *positions) {
        if (!p.is_integer() || p.as_integer()->get() < 0 || p.as_integer()->get() >= kSensorCount) return expected;
        group.push_back(static_cast<int>(p.as_integer()->get()));
      }
      groups.push_back(group);
    }
    c.sonars.groups = groups;
    line = n.source().begin.line;
    return {};
  };
  r.value = [](const DaemonConfig& c) {
    json a = json::array();
    for (const auto& g : c.sonars.groups) a.push_back(g);
    return a;
  };
  return r;
}

}  // namespace

// The table. Rows of one TOML table stay together, in the order printed.
// To add a key: one row here, the member in DaemonConfig (or the core's
// struct it belongs to) with its default, and where `when` is not restart,
// the code that hands it to the thread that uses it (daemon.cpp).
const std::vector<Row>& rows() {
  static const std::vector<Row> table = [] {
    const Reload step = Reload::next_step, training = Reload::next_training, restart = Reload::restart;
    std::vector<Row> t;
    t.push_back(text("devices.i2c.bus", CORVID_AT(i2c_bus), "a device path like \"/dev/i2c-3\"", false,
                     "The I2C bus of the sonars: the Overo's expansion-header bus 3 (1.8 V, via a level shifter).",
                     restart));
    t.push_back(integers("devices.i2c.addresses", CORVID_AT(sonars.addresses), kSensorCount, srf02::kFirstAddress,
                         srf02::kLastAddress,
                         "The 7-bit address of the sonar at each position, clockwise from front-right: 0 "
                         "front-right, 1-2 right side, 3-4 back, 5-6 left side, 7 front-left. No two alike.",
                         restart));
    t.push_back(firing_groups());
    t.push_back(integer("devices.i2c.ranging_ms", CORVID_AT(sonars.ranging_ms), srf02::kMinRangingWaitMs, 1000, "ms",
                        "The wait after triggering a group before reading it: a ranging takes up to 65 ms.", restart));
    t.push_back(integer("devices.i2c.failures_before_failed", CORVID_AT(sonars.failures_before_failed), 1, 1000, "",
                        "Consecutive failed readings before a sonar is marked failed.", restart));
    t.push_back(integer("devices.i2c.reprobe_every_steps", CORVID_AT(sonars.reprobe_every_cycles), 1, kNoLimit, "",
                        "A failed sonar is asked again every this many steps.", restart));
    t.push_back(integer("devices.i2c.timeout_ms", CORVID_AT(i2c_timeout_ms), 10, 1000, "ms",
                        "How long one transfer may wait for a bus held low (the adapter's timeout, set in 10 ms "
                        "units). The Overo's omap-i2c ignores it and waits 1 s; either way a timed-out transfer "
                        "ends that step's transfers and the bus is then probed once a step until it answers.",
                        restart));

    t.push_back(text("devices.serial.port", CORVID_AT(serial.path), "a device path like \"/dev/ttyO0\"", false,
                     "The UART wired to the Sabertooth's S1 (never UART3, the console); \"unix:PATH\" is a motor "
                     "driver simulated behind a UNIX socket.",
                     restart));
    t.push_back(integer_of("devices.serial.baud", CORVID_AT(serial.baud), {2400, 9600, 19200, 38400}, "baud",
                           "The serial rate, as set on the Sabertooth's DIP switches.", restart));
    t.push_back(integer("devices.serial.sabertooth_address", CORVID_AT(sabertooth.address), sabertooth::kFirstAddress,
                        sabertooth::kLastAddress, "",
                        "The packetized serial address set by the Sabertooth's DIP switches 4-6.", restart));
    t.push_back(
        choice("devices.serial.protocol", CORVID_AT(sabertooth.protocol),
               std::vector<std::pair<std::string, SabertoothProtocol>>{{"packetized", SabertoothProtocol::packetized},
                                                                       {"simplified", SabertoothProtocol::simplified}},
               "The Sabertooth's serial protocol.", restart));
    t.push_back(boolean("devices.serial.mixed", CORVID_AT(sabertooth.mixed),
                        "Mixed mode: the Sabertooth mixes drive and turn itself (commands 8-11; packetized only).",
                        restart));
    t.push_back(boolean("devices.serial.autobaud", CORVID_AT(sabertooth.autobaud),
                        "Send 0xAA at every start and reopen of the port, for v1 units that detect the baud rate "
                        "(and forget it when they lose power). Refused unless external_timeout is true: command 14 "
                        "is documented for V2 units only.",
                        restart));
    t.push_back(number("devices.serial.timeout_s", CORVID_AT(sabertooth.serial_timeout_s), {0.0, false}, {12.7}, "s",
                       "The Sabertooth stops the tracks by itself when no command arrives within this time (its "
                       "serial timeout, packetized serial only); it must exceed one period. The Sabertooth forgets "
                       "it when it loses power, so corvidd sends it again ahead of every step's command.",
                       restart));
    t.push_back(boolean("devices.serial.external_timeout", CORVID_AT(sabertooth.external_timeout),
                        "Simplified serial has no serial timeout, and a v1 unit's (autobaud) is not documented, so "
                        "corvidd refuses either unless this is true: set it "
                        "only when something outside the Sabertooth (a watchdog that cuts the motor power) stops "
                        "the tracks when commands stop coming. timeout_s does not apply then.",
                        restart));
    t.push_back(integer("devices.serial.left_motor", CORVID_AT(sabertooth.left_motor), 1, 2, "",
                        "Which Sabertooth output drives the left track.", restart));
    t.push_back(number("devices.serial.deadband", CORVID_AT(sabertooth.deadband), {0.0}, {1.0, false},
                       "fraction of full power", "Track power below this is sent as zero.", step));
    t.push_back(number("devices.serial.max_power", CORVID_AT(sabertooth.max_power), {0.0, false}, {1.0},
                       "fraction of full power", "The power sent for a motor command of 1.", step));

    t.push_back(number("robot.forward_acceleration", CORVID_AT(planner.actions.forward_acceleration), {0.0, false},
                       {10.0}, "fraction of full speed per second",
                       "How much one action changes the forward speed (the real robot's value from the original "
                       "implementation).",
                       step));
    t.push_back(number("robot.turn_acceleration", CORVID_AT(planner.actions.turn_acceleration), {0.0, false}, {10.0},
                       "fraction of full speed per second", "How much one action changes the turning speed.", step));

    t.push_back(choice("controller.mode", CORVID_AT(mode),
                       std::vector<std::pair<std::string, ControlMode>>{{"explore", ControlMode::explore},
                                                                        {"goal", ControlMode::goal},
                                                                        {"curriculum", ControlMode::curriculum},
                                                                        {"paused", ControlMode::paused}},
                       "What the robot does: random exploration, pursue the goal, the thesis's curriculum, or "
                       "stand still with the sonars read.",
                       step));
    t.push_back(boolean("controller.arm_at_boot", CORVID_AT(arm_at_boot),
                        "Arm at start, for a robot that must drive unattended. Off, every start (a first install, "
                        "a reboot, an upgrade) comes up disarmed, tracks stopped, until corvidctl arm; on or off, "
                        "a start after an unclean stop, or one whose run cannot be recorded, stays disarmed.",
                        restart));
    t.push_back(
        choice("controller.goal", CORVID_AT(goal),
               std::vector<std::pair<std::string, Goal>>{{"hold_distance", Goal::hold_distance},
                                                         {"maximize_distances", Goal::maximize_distances},
                                                         {"keep_forward_distance", Goal::keep_forward_distance}},
               "The goal pursued in goal mode.", step));
    t.push_back(number("controller.epsilon", CORVID_AT(epsilon), {0.0}, {1.0}, "probability",
                       "The probability of a random (still safety-governed) action in goal mode.", step));
    t.push_back(integer("controller.horizon", CORVID_AT(planner.depth), 1, kMaxPlanDepth, "steps",
                        "The planning depth: 2 is the thesis's 25 leaves.", step));
    t.push_back(numbers("controller.level_weights", CORVID_AT(planner.level_weights), 0.0, 1000.0, "",
                        "The thesis's equation 1: a path scores the sum over its levels of weight k times the reward "
                        "k steps ahead; the thesis's 1, 2, 3, 4 favour the outcome further ahead. Levels past the "
                        "horizon are not used; those past the array's end keep these defaults.",
                        step));
    t.push_back(number("controller.spread_penalty", CORVID_AT(planner.spread_penalty), {0.0}, {100.0},
                       "reward per metre of spread",
                       "With an ensemble (learning.ensemble_members > 1), each leaf of the search scores its "
                       "reward less this times the members' spread (their standard deviation of the predicted "
                       "distances, averaged over the sonars): the robot avoids what its model does not know. 0 "
                       "plans on the members' mean alone; one model has no spread.",
                       step));
    t.push_back(integer("controller.period_ms", CORVID_AT(period_ms), 1, 2000, "ms",
                        "The loop period, the sonars' update interval; the actions' step and the frame gaps "
                        "training accepts follow it. It must exceed the firing groups' ranging time.",
                        restart));
    t.push_back(number("controller.stop_margin_m", CORVID_AT(planner.safety.stop_margin_m), {0.0}, {6.0}, "m",
                       "Safety governor: no advance closer than this to an obstacle ahead.", step));
    t.push_back(number("controller.side_offset_m", CORVID_AT(planner.safety.side_offset_m), {0.0}, {6.0}, "m",
                       "Side sensors see beside the path: they count as this much farther away.", step));
    t.push_back(number("controller.slow_down_m", CORVID_AT(planner.safety.slow_down_m), {0.0}, {6.0}, "m",
                       "Below this distance the robot creeps at most slow_speed.", step));
    t.push_back(number("controller.slow_speed", CORVID_AT(planner.safety.slow_speed), {0.0}, {1.0},
                       "fraction of full speed", "The creeping speed near obstacles.", step));
    t.push_back(number("controller.hold_distance_m", CORVID_AT(planner.rewards.hold_distance_m), {0.0, false}, {6.0},
                       "m", "The hold-distance goal's target for the nearest obstacle.", step));
    t.push_back(number("controller.forward_distance_m", CORVID_AT(planner.rewards.forward_distance_m), {0.0, false},
                       {6.0}, "m", "The keep-forward-distance goal's target for the two front sonars.", step));

    add_safety_rows(t);

    t.push_back(
        choice("exploration.mode", CORVID_AT(exploration.kind),
               std::vector<std::pair<std::string, ExplorationKind>>{{"uniform", ExplorationKind::uniform},
                                                                    {"babble", ExplorationKind::babble},
                                                                    {"progress", ExplorationKind::progress},
                                                                    {"disagreement", ExplorationKind::disagreement}},
               "Which action an exploring step takes: uniform draws one of the five (the thesis); babble "
               "is the original implementation's motor babbling with its obstacle reflex; progress prefers "
               "the kinds of situation whose prediction error falls fastest (learning progress, thesis "
               "3.1); disagreement takes the candidate the ensemble's members disagree on most (active "
               "learning, thesis 3.2) and needs learning.ensemble_members > 1.",
               step));
    t.push_back(number("exploration.uniform_floor", CORVID_AT(exploration.uniform_floor), {0.0}, {1.0}, "probability",
                       "progress: the share of exploring steps that still draw uniformly, so no action is starved "
                       "of data.",
                       step));
    t.push_back(number("exploration.babble_flip_probability", CORVID_AT(exploration.babble_flip_probability), {0.0},
                       {1.0}, "probability per step", "babble: the drive direction flips this often.", step));
    t.push_back(number("exploration.babble_speed", CORVID_AT(exploration.babble_speed), {0.0, false}, {1.0},
                       "fraction of full speed", "babble: the forward (or reverse) speed.", step));
    t.push_back(number("exploration.babble_reverse_below_m", CORVID_AT(exploration.babble_reverse_below_m), {0.0},
                       {6.0}, "m", "babble: reverse when something is nearer ahead than this.", step));
    t.push_back(number("exploration.babble_turn_away_below_m", CORVID_AT(exploration.babble_turn_away_below_m), {0.0},
                       {6.0}, "m",
                       "babble: turn on the spot away from something nearer ahead than this; at least "
                       "babble_reverse_below_m.",
                       step));

    t.push_back(integer("curriculum.explore_steps", CORVID_AT(curriculum.explore_steps), 0, kNoLimit, "steps",
                        "The thesis's schedule: random exploration for the first this many steps.", step));
    t.push_back(number("curriculum.epsilon", CORVID_AT(curriculum.epsilon), {0.0}, {1.0}, "probability",
                       "After exploring, the share of random actions.", step));
    t.push_back(integer("curriculum.goal_every_steps", CORVID_AT(curriculum.goal_every_steps), 1, kNoLimit, "steps",
                        "After exploring, a goal is redrawn every this many steps.", step));

    t.push_back(integers("learning.hidden_sizes", CORVID_AT(learning.hidden_sizes), 0, kMinHidden, kMaxHidden,
                         "Model selection: the hidden-layer sizes tried.", training));
    t.push_back(integer("learning.restarts", CORVID_AT(learning.restarts), 1, 100, "",
                        "Model selection: trainings from new random weights per hidden size.", training));
    t.push_back(integer("learning.max_iterations", CORVID_AT(learning.max_iterations), 1, kNoLimit, "",
                        "The most RPROP iterations of one training.", training));
    t.push_back(integer("learning.train_every_frames", CORVID_AT(learning.train_every_frames), 1, kNoLimit, "frames",
                        "Train when this many new frames have arrived.", training));
    t.push_back(integer("learning.verify_pairs", CORVID_AT(learning.verify_pairs), 10, kNoLimit, "pairs",
                        "The newest pairs are held out to verify a candidate: it must beat the current model's "
                        "direction accuracy on them.",
                        training));
    t.push_back(integer("learning.min_pairs", CORVID_AT(learning.min_pairs), 20, kNoLimit, "pairs",
                        "With fewer usable training pairs than this, do not train yet.", training));
    // The unit locks at most LimitMEMLOCK=64M. corvidd's VmHWM training on
    // 65536 frames of the largest layout (40 inputs) was 44.2 MiB before
    // the pairs' vectors were reserved, which took 3.5 MiB off the peak at
    // 20000 (bench/README.md); twice the frames would not fit.
    t.push_back(integer("learning.max_frames", CORVID_AT(learning.max_frames), 30, 65536, "frames",
                        "Train on about the newest this many frames of the log: bounds the trainer's memory "
                        "whatever the log has grown to (VmHWM 21.0 MiB at 20000 with the thesis's inputs; at "
                        "most 65536, which the unit's 64 MiB of locked memory holds with the largest inputs). "
                        "At least min_pairs + verify_pairs.",
                        training));
    t.push_back(integer("learning.ensemble_members", CORVID_AT(learning.ensemble_members), 1, kMaxEnsemble, "",
                        "Beyond the thesis: after model selection, train this many networks of the chosen size "
                        "(the chosen one and the rest on bootstrap resamples) and plan on their mean. 1 is the "
                        "thesis's one model. Each extra member costs one training of the chosen size and one "
                        "more forward pass per node of the search.",
                        training));
    t.push_back(boolean("learning.change_inputs", CORVID_AT(learning.change_inputs),
                        "Beyond the thesis: the trained models read 8 more inputs, each sonar's change since the "
                        "last frame in the output's units (x10, clamped to +-1), where the thesis's two frames "
                        "over 3 m show a 1 cm change as 0.003. They are saved as model file version 3, which "
                        "records the inputs; a model of either kind plans with its own inputs, whatever this "
                        "says. Costs 8 more weights per hidden unit.",
                        training));
    t.push_back(integer("learning.history_frames", CORVID_AT(learning.history_frames), kThesisHistoryFrames,
                        kMaxHistoryFrames, "",
                        "Beyond the thesis: the frames of history the trained models read. 2 is the thesis's "
                        "S(t-1), M(t-1), S(t), M(t); 3 adds S(t-2) and M(t-2), so that a model can see how a "
                        "change itself changes. Like change_inputs, saved in model file version 3, and a model "
                        "of either kind plans with its own frames. Costs 10 more weights per hidden unit; a "
                        "run's first pair sees its oldest frame twice.",
                        training));
    t.push_back(
        choice("learning.loss", CORVID_AT(learning.loss.kind),
               std::vector<std::pair<std::string, LossKind>>{
                   {"squared", LossKind::squared}, {"huber", LossKind::huber}, {"absolute", LossKind::absolute}},
               "Beyond the thesis: what each training minimises. squared is the thesis's squared error; "
               "huber is squared within huber_delta_m of the measured change and absolute beyond, so "
               "that a jump no model foresees (an echo lost, a wall heard through a gap) pulls on the "
               "weights no harder than a miss of huber_delta_m; absolute fits the median change.",
               training));
    t.push_back(number("learning.huber_delta_m", CORVID_AT(learning.loss.huber_delta_m), {0.0, false}, {1.0}, "m",
                       "The Huber loss's threshold: errors of the predicted change smaller than this count "
                       "squared, larger ones in proportion.",
                       training));
    t.push_back(boolean("learning.skip_no_echo", CORVID_AT(learning.loss.skip_no_echo),
                        "Beyond the thesis: a sonar's change to or from no echo (the maximum range standing in "
                        "for a distance) counts for nothing in the training's loss; the verification still "
                        "scores every sonar.",
                        training));
    t.push_back(integer("learning.warm_start_pairs", CORVID_AT(learning.schedule.warm_start_pairs), 0, kNoLimit,
                        "pairs",
                        "Beyond the thesis: once the model in use was trained on at least this many pairs (its "
                        "file records them), a training retrains it from its weights at its size, one training "
                        "instead of the selection's hidden_sizes x restarts, and the gate judges it as any "
                        "candidate; the two keys below still run a full selection now and then. 0 selects anew "
                        "every time, as the thesis does. On the Cortex-A8 a warm start takes a small share of "
                        "a selection's time (docs/performance.md).",
                        training));
    t.push_back(integer("learning.full_selection_every_frames",
                        CORVID_AT(learning.schedule.full_selection_every_frames), 0, kNoLimit, "frames",
                        "With warm starts on: a full selection instead, once this many frames were logged since "
                        "the last one (or since corvidd started), so that the model's size follows the data. "
                        "It trains at idle priority while the model in use drives. 0: never by the count.",
                        training));
    t.push_back(integer("learning.full_selection_after_rejections",
                        CORVID_AT(learning.schedule.full_selection_after_rejections), 0, kNoLimit, "trainings",
                        "With warm starts on: a full selection instead, after this many warm candidates in a "
                        "row lost at the gate. 0: never for that.",
                        training));

    t.push_back(
        choice("logging.level", CORVID_AT(log_level),
               std::vector<std::pair<std::string, std::string>>{
                   {"trace", "trace"}, {"debug", "debug"}, {"info", "info"}, {"warn", "warn"}, {"error", "error"}},
               "The least severe message logged.", Reload::at_once));
    t.push_back(text("logging.state_directory", CORVID_AT(state_directory), "a directory path", false,
                     "The experience log and the models live here (systemd's StateDirectory); --state-dir "
                     "replaces it.",
                     restart));
    t.push_back(integer("logging.log_cap_mib", CORVID_AT(log_cap_mib), 2, 1 << 20, "MiB",
                        "The experience log's cap: the oldest segments are deleted past it.", restart));

    t.push_back(text("control.socket", CORVID_AT(socket), "a socket path", false,
                     "The UNIX socket for corvidctl, one JSON object per line each way; --socket replaces it.",
                     restart));
    t.push_back(text("control.socket_group", CORVID_AT(socket_group), "a group name, or \"\"", true,
                     "The group given access to the socket (mode 0660); \"\" keeps the default group.", restart));
    t.push_back(integer("control.idle_timeout_s", CORVID_AT(idle_timeout_s), 1, 3600, "s",
                        "A client that has not sent a whole request line this long after connecting or after its "
                        "last answer is closed, freeing its slot; a subscriber, or a client waiting for its answer, "
                        "is not idle.",
                        restart));

    t.push_back(integer("realtime.priority", CORVID_AT(priority), 0, 99, "",
                        "The loop's SCHED_FIFO priority when permitted; 0 does not ask for it.", restart));
    t.push_back(
        boolean("realtime.lock_memory", CORVID_AT(lock_memory), "Lock memory so the loop never page-faults.", restart));
    return t;
  }();
  return table;
}

std::size_t row_index(const std::string& name) {
  const auto& t = rows();
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (name == t[i].name) return i;
  }
  return t.size();
}

}  // namespace corvid::config_table
