// corvid-log's MCAP export read back by an independent reader, @mcap/core
// (the Foxglove reference implementation, from the npm registry), and every
// message compared with the experience log it came from, which this test
// parses itself from the record layout in include/corvid/experience_log.hpp.
// Exit 77 (a ctest skip) when @mcap/core is not installed.
// Usage: node read_test.cjs CORVIDD CORVID_TRAIN CORVID_LOG SOURCE_DIR WORK_DIR
"use strict";
const fs = require("fs");
const path = require("path");
const { execFileSync } = require("child_process");

let McapStreamReader, crc32;
try {
  ({ McapStreamReader } = require("@mcap/core"));
  ({ crc32 } = require("@foxglove/crc"));
} catch (e) {
  console.log(`mcap test: SKIPPED: @mcap/core is not installed (scripts/bootstrap puts it in build/node-mcap): ${e.message}`);
  process.exit(77);
}

const [corvidd, corvidTrain, corvidLog, src, work] = process.argv.slice(2);
function fail(message) {
  console.error(`mcap test: FAILED: ${message}`);
  process.exit(1);
}
fs.rmSync(work, { recursive: true, force: true });
fs.mkdirSync(work, { recursive: true });

// A log from the simulated robot, and a model to predict with.
execFileSync(corvidd, ["--config", `${src}/config/corvid.toml`, "--sim", `${src}/worlds/thesis-arena.toml`,
  "--time-scale", "max", "--max-steps", "400", "--state-dir", `${work}/robot`, "--socket", `${work}/robot/sock`],
  { stdio: ["ignore", "ignore", "inherit"] });
const log = `${work}/robot/experience`;
execFileSync(corvidTrain, ["fit", "--log", log, "--out", `${work}/model.bin`, "--hidden", "2", "--restarts", "1",
  "--max-iterations", "50", "--hold-out-newest", "0"], { stdio: "ignore" });
execFileSync(corvidLog, ["export", log, "--mcap", `${work}/log.mcap`, "--model", `${work}/model.bin`]);
execFileSync(corvidLog, ["export", log, "--csv", `${work}/log.csv`, "--model", `${work}/model.bin`]);

// The source: every record of every segment, by the documented layout.
const STATUS = ["ok", "no_echo", "below_minimum", "bus_error", "stale", "failed", "stuck"];
const GOAL = ["hold_distance", "maximize_distances", "keep_forward_distance"];
const ACTION = ["hold", "decelerate", "accelerate", "turn_left", "turn_right"];
const MODE = ["explore", "goal", "curriculum", "paused", "evaluate"];
const records = [];
for (const name of fs.readdirSync(log).filter((n) => /^experience-\d+\.log$/.test(n)).sort()) {
  const b = fs.readFileSync(path.join(log, name));
  if (b.toString("latin1", 0, 8) !== "CVDXPLOG") fail(`${name}: not a segment`);
  for (let at = 32; at + 68 <= b.length; at += 68) {
    if (b.readUInt32LE(at) !== 0x52445643) fail(`${name}: bad sync at ${at}`);
    if (crc32(b.subarray(at, at + 64)) !== b.readUInt32LE(at + 64)) fail(`${name}: bad record CRC at ${at}`);
    const d = [], s = [];
    for (let i = 0; i < 8; i++) {
      d.push(b.readFloatLE(at + 20 + 4 * i));
      s.push(STATUS[b[at + 52 + i]]);
    }
    records.push({ t: Number(b.readBigInt64LE(at + 4)), forward: b.readFloatLE(at + 12), turn: b.readFloatLE(at + 16),
      d, s, goal: GOAL[b[at + 60]], action: ACTION[b[at + 61]], explored: (b[at + 62] & 1) === 1, mode: MODE[b[at + 63]] });
  }
}
if (records.length < 300) fail(`only ${records.length} records in the source log`);

// The MCAP file through the independent reader, its data CRC checked too.
const bytes = fs.readFileSync(`${work}/log.mcap`);
const reader = new McapStreamReader({ validateCrcs: true });
reader.append(bytes);
const schemas = new Map(), channels = new Map(), messages = { "/corvid/frame": [], "/corvid/sonar": [], "/corvid/prediction": [] };
let dataEnd = null, footer = null;
for (let r; (r = reader.nextRecord());) {
  if (r.type === "Schema") schemas.set(r.id, r);
  if (r.type === "Channel") channels.set(r.id, r);
  if (r.type === "Message") {
    const ch = channels.get(r.channelId);
    if (!ch) fail(`message on unknown channel ${r.channelId}`);
    messages[ch.topic].push({ ...r, json: JSON.parse(Buffer.from(r.data).toString("utf8")) });
  }
  if (r.type === "DataEnd") dataEnd = { crc: r.dataSectionCrc };
  if (r.type === "Footer") footer = r;
}
if (!reader.done()) fail("the reader did not reach the footer and the closing magic");
if (!dataEnd || !footer) fail("no DataEnd or Footer record");
// DataEnd's CRC covers everything before the DataEnd record, which is
// 13 bytes before the 29-byte Footer and the 8 bytes of magic.
const dataEndAt = bytes.length - 8 - 29 - 13;
if (bytes[dataEndAt] !== 0x0f) fail("the DataEnd record is not right before the Footer");
if (crc32(bytes.subarray(0, dataEndAt)) !== dataEnd.crc) fail("DataEnd's data section CRC does not match");
for (const ch of channels.values()) {
  if (ch.messageEncoding !== "json") fail(`${ch.topic}: encoding ${ch.messageEncoding}`);
  const schema = schemas.get(ch.schemaId);
  if (!schema || schema.encoding !== "jsonschema") fail(`${ch.topic}: no JSON schema`);
  JSON.parse(Buffer.from(schema.data).toString("utf8"));
}
const topics = [...channels.values()].map((c) => c.topic).sort().join(" ");
if (topics !== "/corvid/frame /corvid/prediction /corvid/sonar") fail(`channels: ${topics}`);

// Every frame and every sonar ring, against the source record.
const near = (a, b, tol) => Math.abs(a - b) <= tol;
const frames = messages["/corvid/frame"], rings = messages["/corvid/sonar"];
if (frames.length !== records.length) fail(`${frames.length} frame messages for ${records.length} records`);
if (rings.length !== records.length) fail(`${rings.length} sonar messages for ${records.length} records`);
records.forEach((rec, i) => {
  const f = frames[i].json, ring = rings[i].json;
  const where = `frame ${i}`;
  if (f.step !== i || f.timestamp_ms !== rec.t) fail(`${where}: step ${f.step}, time ${f.timestamp_ms} vs ${rec.t}`);
  if (frames[i].logTime !== BigInt(rec.t) * 1000000n) fail(`${where}: log time ${frames[i].logTime}`);
  if (f.goal !== rec.goal || f.mode !== rec.mode || f.action !== rec.action || f.explored !== rec.explored) {
    fail(`${where}: ${JSON.stringify(f)} vs ${JSON.stringify(rec)}`);
  }
  if (!near(f.motors.forward, rec.forward, 1e-4) || !near(f.motors.turn, rec.turn, 1e-4)) fail(`${where}: motors`);
  for (let k = 0; k < 8; k++) {
    if (!near(f.distances_m[k], rec.d[k], 1e-4) || f.status[k] !== rec.s[k]) fail(`${where}: sonar ${k}`);
    const s = ring.sonars[k];
    if (s.position !== k || !near(s.range_m, rec.d[k], 1e-4) || s.status !== rec.s[k]) fail(`${where}: ring ${k}`);
    if (!(s.field_of_view_deg > 0) || typeof s.angle_deg !== "number") fail(`${where}: ring ${k} geometry`);
  }
});
// Front pair toed out 15 degrees, clockwise numbering: 0 at -15, 7 at +15.
if (rings[0].json.sonars[0].angle_deg !== -15 || rings[0].json.sonars[7].angle_deg !== 15) fail("sonar angles");

// Predictions: one per frame the CSV predicts for, the same values.
const csv = fs.readFileSync(`${work}/log.csv`, "utf8").trim().split("\n");
const header = csv[0].split(",");
const col = (name) => header.indexOf(name);
const predictedRows = csv.slice(1).map((l) => l.split(",")).filter((c) => c[col("predicted_d0_m")] !== "");
const predictions = messages["/corvid/prediction"];
if (predictions.length === 0 || predictions.length !== predictedRows.length) {
  fail(`${predictions.length} prediction messages, ${predictedRows.length} predicted CSV rows`);
}
predictions.forEach((p, i) => {
  const row = predictedRows[i];
  if (p.json.step !== Number(row[col("step")])) fail(`prediction ${i}: step ${p.json.step}`);
  for (let k = 0; k < 8; k++) {
    if (!near(p.json.predicted_next_m[k], Number(row[col(`predicted_d${k}_m`)]), 1e-3)) fail(`prediction ${i}: sonar ${k}`);
  }
});
console.log(`mcap test: ${records.length} frames, ${predictions.length} predictions read back by @mcap/core and equal to the log: ok`);
