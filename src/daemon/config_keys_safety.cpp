// corvid.toml's [safety] rows (config_keys.cpp holds the rest of the table
// and calls this in its place): the governor's keys, the obstacle memory's,
// the ways out and the fault detection's.
#include "config_rows.hpp"

#include "corvid/obstacle_memory.hpp"

namespace corvid::config_table {

void add_safety_rows(std::vector<Row>& t) {
  const Reload step = Reload::next_step;
  t.push_back(number("safety.no_echo_hold_s", CORVID_AT(planner.safety.no_echo_hold_s), {0.0}, {60.0}, "s",
                     "A sonar hearing no echo may face open space or a wall at a glancing angle: its last "
                     "reading is held, moved by the robot's own motion, for this long before the silence "
                     "counts as far.",
                     step));
  t.push_back(number("safety.memory_timeout_s", CORVID_AT(planner.safety.memory_timeout_s), {0.0}, {600.0}, "s",
                     "The governor's obstacle memory: every echo leaves points on its cone's arc, kept in the "
                     "robot's frame and moved by its commanded motion, so that an obstacle in a blind spot "
                     "between two cones or beside a corner still limits driving and turning on the spot. A "
                     "point is forgotten after this long (unless it lies beside the body where no cone covers it), "
                     "or once a sonar whose cone covers it hears past it.",
                     step));
  t.push_back(integer("safety.memory_points", CORVID_AT(planner.safety.memory_points), 0, ObstacleMemory::kCapacity,
                      "points",
                      "How many points the obstacle memory keeps at most; when it is full the farthest gives way "
                      "to a nearer one. 0 turns the memory off.",
                      step));
  t.push_back(number("safety.memory_side_margin_m", CORVID_AT(planner.safety.memory_side_margin_m), {0.0}, {1.0}, "m",
                     "A remembered point up to this far beside the footprint's path (0.30 m wide) limits "
                     "forward and backward speed as a reading of its distance to the front or back would.",
                     step));
  t.push_back(number("safety.memory_turn_margin_m", CORVID_AT(planner.safety.memory_turn_margin_m), {0.0}, {1.0}, "m",
                     "A turn on the spot stops this far (along its arc) short of a remembered point inside the "
                     "circle the footprint sweeps; turning away from it stays free.",
                     step));
  t.push_back(number("safety.inside_minimum_answer_m", CORVID_AT(planner.safety.inside_minimum_answer_m), {0.0}, {0.5},
                     "m",
                     "A valid reading nearer than this is taken for a below-minimum one: some SRF02 units answer "
                     "an echo inside their minimum range with 17-18 cm and no sign of it, so the thing may be "
                     "as near as the body's edge. 0 takes every valid reading at its range.",
                     step));
  t.push_back(number("safety.turn_lookahead_s", CORVID_AT(planner.safety.turn_lookahead_s), {0.0}, {10.0}, "s",
                     "A turn on the spot is allowed only as fast as keeps that margin for this long: the step, "
                     "the command's latency in it and the tracks' ramp down. 0 leaves turning unlimited.",
                     step));
  t.push_back(number("safety.back_over_trail_s", CORVID_AT(planner.safety.back_over_trail_s), {0.0}, {600.0}, "s",
                     "Backing is allowed only over ground the body itself covered within this long (its trail, "
                     "moved by its commanded motion), as fast as keeps the back face on it for "
                     "turn_lookahead_s: right behind the body's middle neither back cone hears, and a corner "
                     "pointing at the robot may echo to none. 0 lets it back wherever the readings and the "
                     "memory allow.",
                     step));
  t.push_back(number("safety.back_evidence_s", CORVID_AT(planner.safety.back_evidence_s), {0.0}, {600.0}, "s",
                     "Backing is allowed only over ground with evidence of free space from within this long: "
                     "cells (5 cm) that a sonar's cone held whole nearer than its reading, or that the body "
                     "covered; unknown ground counts as occupied, and an echo makes its arc unknown again. "
                     "Unlike back_over_trail_s, ground the front or side sonars saw free before a turn counts; "
                     "the escape (escape_trail_s) still backs over the body's own trail. 0 turns the rule off.",
                     step));
  t.push_back(number("safety.memory_drift_share", CORVID_AT(planner.safety.memory_drift_share), {0.0}, {1.0}, "",
                     "A remembered point may lie this share of the motion since it was placed (distance driven "
                     "plus the arc it turned through) from where the dead reckoning put it: a sonar clears it "
                     "only with all of that inside its cone. 0 takes every point where it was moved to.",
                     step));
  t.push_back(number("safety.escape_trail_s", CORVID_AT(planner.safety.escape_trail_s), {0.0}, {600.0}, "s",
                     "The way out of a deadlock: backing over ground the body itself covered within this long "
                     "stays allowed when a side sonar or the memory forbids it, as fast as keeps the back face "
                     "on that ground for turn_lookahead_s and the back pair's own readings allow. 0 turns the "
                     "escape off.",
                     step));
  t.push_back(number("safety.escape_after_s", CORVID_AT(planner.safety.escape_after_s), {0.0}, {600.0}, "s",
                     "Blocked this long (asked to drive, no advance allowed, not advancing), the robot backs "
                     "out by itself over that ground, 0.20 m at half speed or until the ground ends. 0: it "
                     "never backs by itself (the planner still may).",
                     step));
  t.push_back(boolean("safety.stall_detection", CORVID_AT(planner.safety.stall_detection),
                      "A stall seen from the readings: driven straight 0.15 m (commanded) with a front or back "
                      "sonar reading a range, and no reading moved by a quarter of that. The direction is "
                      "refused until the robot has moved 0.10 m the other way or turned, the face goes into the "
                      "memory as felt, and the robot pulls 0.10 m away by itself.",
                      step));
  t.push_back(boolean("safety.ground_ages_standing", CORVID_AT(planner.safety.ground_ages_standing),
                      "The ground known free (the cells of back_evidence_s, the body's trail of "
                      "escape_trail_s and back_over_trail_s) ages while the robot stands still too. false: it "
                      "ages only while the tracks are commanded to move, so a robot held in front keeps its way "
                      "out behind. Remembered points time out by the clock either way.",
                      step));
  t.push_back(boolean("safety.fault_detection", CORVID_AT(fault_detection.enabled),
                      "Beyond the thesis (its robotic immune system, section 2.2): a sonar whose readings keep "
                      "missing the model's predictions by far more than its usual error is marked suspect, which "
                      "the safety governor and the planner treat as failed; corvidd logs when it starts and ends. "
                      "Changing any fault_ key restarts the monitor's warm-up.",
                      step));
  t.push_back(integer("safety.fault_warmup_steps", CORVID_AT(fault_detection.warmup_steps), 1, kNoLimit, "steps",
                      "Residuals a sonar needs, after the start or a new model, before it is judged.", step));
  t.push_back(number("safety.fault_suspect_z2", CORVID_AT(fault_detection.suspect_above), {0.0, false}, {9.0, false},
                     "mean squared z-score",
                     "A sonar becomes suspect when its recent residuals' mean squared z-score (each |z| "
                     "counted at most 3, so below 9) stays above this; 4 is twice its usual error, sustained.",
                     step));
  t.push_back(number("safety.fault_clear_z2", CORVID_AT(fault_detection.clear_below), {0.0, false}, {9.0, false},
                     "mean squared z-score", "A suspect sonar is cleared when that score stays below this.", step));
  t.push_back(integer("safety.fault_suspect_after_steps", CORVID_AT(fault_detection.suspect_after_steps), 1, kNoLimit,
                      "steps", "Consecutive steps above fault_suspect_z2 that make a sonar suspect.", step));
  t.push_back(integer("safety.fault_clear_after_steps", CORVID_AT(fault_detection.clear_after_steps), 1, kNoLimit,
                      "steps", "Consecutive steps below fault_clear_z2 that clear it.", step));
}

}  // namespace corvid::config_table
