// The dashboard page: one EventSource from corvidctl dashboard, drawn on
// canvases without libraries (the robot has no internet to fetch them from).
"use strict";

const STATUS_CLASS = {ok: "status-ok", no_echo: "status-warn", below_minimum: "status-warn", stale: "status-warn"};
const STATUS_COLOUR = {ok: "#2e7d32", no_echo: "#9e9e9e", below_minimum: "#e0a000", stale: "#e0a000"};
const STATUS_TEXT = {ok: "ok", no_echo: "no echo", below_minimum: "too close", bus_error: "bus error",
                     stale: "stale", failed: "failed", stuck: "stuck", suspect: "suspect"};
const RING_RANGE_M = 3.0;        // the ring's edge; farther readings are drawn there
const REWARD_WINDOW_S = 300;     // "the last minutes" of reward
const MAX_REWARD_POINTS = 2000;  // 10 minutes of 0.3 s steps
const MAX_PATH_POSES = 600;

const $ = (id) => document.getElementById(id);
// The token corvidctl dashboard printed, kept by index.html for this tab;
// every command carries it in a header no other page can send.
const TOKEN = sessionStorage.getItem("corvid-token") || "";
const state = {config: null, step: null, status: null, rewards: [], path: []};

function fixed(x, digits) { return typeof x === "number" ? x.toFixed(digits) : "-"; }
function text(id, value) { $(id).textContent = value; }

// Robot frame (x forward, y left) to the ring's screen: forward up.
function drawRing() {
  const canvas = $("ring"), g = canvas.getContext("2d"), robot = state.config.robot;
  const c = canvas.width / 2, scale = (c - 10) / (RING_RANGE_M + robot.length_m / 2);
  g.clearRect(0, 0, canvas.width, canvas.height);
  g.strokeStyle = "#ddd";
  for (let r = 1; r <= RING_RANGE_M; ++r) {
    g.beginPath(); g.arc(c, c, r * scale, 0, 2 * Math.PI); g.stroke();
  }
  g.fillStyle = "#2b3a42";
  g.fillRect(c - robot.width_m / 2 * scale, c - robot.length_m / 2 * scale, robot.width_m * scale, robot.length_m * scale);
  const s = state.step;
  if (!s) return;
  const half = robot.cone_deg / 2 * Math.PI / 180;
  robot.mounts.forEach((m, i) => {
    const ox = c - m.y * scale, oy = c - m.x * scale;
    // Screen angle of robot-frame direction a: forward (a = 0) is up.
    const screen = (a) => -Math.PI / 2 - a;
    const wedge = (d) => {
      const r = Math.min(d, RING_RANGE_M) * scale;
      g.beginPath(); g.moveTo(ox, oy);
      g.arc(ox, oy, r, screen(m.angle) - half, screen(m.angle) + half);
      g.closePath();
    };
    g.fillStyle = (STATUS_COLOUR[s.status[i]] || "#b3261e") + "55";
    wedge(s.distances_m[i]); g.fill();
    g.setLineDash([4, 3]); g.strokeStyle = "#ff7f0e";
    wedge(s.predicted_next_m[i]); g.stroke();
    g.setLineDash([]);
    g.fillStyle = "#222";
    const lr = Math.min(s.distances_m[i], RING_RANGE_M) * scale + 12;
    g.fillText(String(i), ox + lr * Math.cos(screen(m.angle)) - 3, oy + lr * Math.sin(screen(m.angle)) + 4);
  });
  // The governor's obstacle memory: what it still counts, seen or not.
  const points = (s.memory && s.memory.points_m) || [];
  g.fillStyle = "#b3261e";
  for (const [x, y] of points) {
    if (Math.hypot(x, y) > RING_RANGE_M) continue;
    g.beginPath(); g.arc(c - y * scale, c - x * scale, 2.5, 0, 2 * Math.PI); g.fill();
  }
  $("ring").dataset.memoryPoints = String(points.length);
}

function showSonars(s) {
  const body = $("sonars").tBodies[0];
  if (body.rows.length === 0) {
    for (let i = 0; i < s.distances_m.length; ++i) {
      const row = body.insertRow();
      row.insertCell().textContent = String(i);
      for (const part of ["d", "p", "s"]) row.insertCell().id = part + "-" + i;
    }
  }
  s.distances_m.forEach((d, i) => {
    text("d-" + i, fixed(d, 3));
    text("p-" + i, fixed(s.predicted_next_m[i], 3));
    const cell = $("s-" + i);
    cell.textContent = STATUS_TEXT[s.status[i]] || s.status[i];
    cell.className = STATUS_CLASS[s.status[i]] || "status-bad";
  });
  $("ring").dataset.timestamp = String(s.timestamp_ms);
}

function drawChart(canvas, series, windowS) {
  const g = canvas.getContext("2d"), w = canvas.width, h = canvas.height, pad = 36;
  g.clearRect(0, 0, w, h);
  const all = series.flatMap((sr) => sr.points);
  if (all.length < 2) return;
  // Until the window has filled, the chart spans what there is.
  const t1 = Math.max(...all.map((p) => p[0])), t0 = Math.max(t1 - windowS, Math.min(...all.map((p) => p[0])));
  const span = Math.max(t1 - t0, 1);
  const shown = all.filter((p) => p[0] >= t0);
  let lo = Math.min(...shown.map((p) => p[1])), hi = Math.max(...shown.map((p) => p[1]));
  if (hi - lo < 1e-6) { lo -= 0.5; hi += 0.5; }
  const x = (t) => pad + (t - t0) / span * (w - pad - 4), y = (v) => h - 14 - (v - lo) / (hi - lo) * (h - 24);
  g.strokeStyle = "#ccc"; g.strokeRect(pad, 4, w - pad - 4, h - 18);
  g.fillStyle = "#555"; g.font = "10px sans-serif";
  g.fillText(hi.toFixed(2), 2, 12); g.fillText(lo.toFixed(2), 2, h - 14);
  g.fillText("-" + span.toFixed(0) + " s", pad, h - 2); g.fillText("now", w - 24, h - 2);
  for (const sr of series) {
    g.strokeStyle = sr.colour; g.setLineDash(sr.dash || []); g.beginPath();
    let started = false;
    for (const [t, v] of sr.points) {
      if (t < t0) continue;
      if (started) g.lineTo(x(t), y(v)); else { g.moveTo(x(t), y(v)); started = true; }
    }
    g.stroke();
  }
  g.setLineDash([]);
}

function drawRewards() {
  drawChart($("reward-chart"), [
    {colour: "#1f77b4", points: state.rewards.map((r) => [r[0], r[1]])},
    // Dashed, so the measured reward shows through where they agree.
    {colour: "#ff7f0e", dash: [4, 3], points: state.rewards.map((r) => [r[0], r[2]])},
  ], REWARD_WINDOW_S);
}

// World frame (x east, y north, heading counter-clockwise from +x) to the
// room canvas: north up.
function drawRoom() {
  const world = state.config.world, canvas = $("room"), g = canvas.getContext("2d");
  const span = Math.max(world.max[0] - world.min[0], world.max[1] - world.min[1]);
  const scale = (canvas.width - 20) / span;
  const X = (x) => 10 + (x - world.min[0]) * scale, Y = (y) => canvas.height - 10 - (y - world.min[1]) * scale;
  g.clearRect(0, 0, canvas.width, canvas.height);
  const polygon = (points, fill) => {
    g.beginPath();
    points.forEach((p, i) => (i ? g.lineTo(X(p[0]), Y(p[1])) : g.moveTo(X(p[0]), Y(p[1]))));
    g.closePath(); g.fillStyle = fill; g.fill(); g.strokeStyle = "#333"; g.stroke();
  };
  world.walls.forEach((w) => polygon(w, "#fafafa"));
  world.obstacles.forEach((o) => polygon(o, "#888"));
  if (state.path.length > 1) {
    g.strokeStyle = "#1f77b4"; g.beginPath();
    state.path.forEach((p, i) => (i ? g.lineTo(X(p[0]), Y(p[1])) : g.moveTo(X(p[0]), Y(p[1]))));
    g.stroke();
  }
  const pose = state.path[state.path.length - 1];
  if (!pose) return;
  const [px, py, ph] = pose, robot = state.config.robot, cos = Math.cos(ph), sin = Math.sin(ph);
  const toWorld = (x, y) => [px + x * cos - y * sin, py + x * sin + y * cos];
  const half = robot.cone_deg / 2 * Math.PI / 180;
  if (state.step) {
    robot.mounts.forEach((m, i) => {
      const [mx, my] = toWorld(m.x, m.y), d = Math.min(state.step.distances_m[i], robot.max_range_m);
      const a = ph + m.angle;
      g.beginPath(); g.moveTo(X(mx), Y(my));
      // The canvas's y points down, so world angles turn the other way.
      g.arc(X(mx), Y(my), d * scale, -(a + half), -(a - half));
      g.closePath();
      g.fillStyle = (STATUS_COLOUR[state.step.status[i]] || "#b3261e") + "33"; g.fill();
    });
  }
  const l = robot.length_m / 2, w = robot.width_m / 2;
  polygon([toWorld(l, w), toWorld(l, -w), toWorld(-l, -w), toWorld(-l, w)], "#2b3a42");
  const nose = toWorld(l, 0);
  g.strokeStyle = "#fff"; g.beginPath(); g.moveTo(X(px), Y(py)); g.lineTo(X(nose[0]), Y(nose[1])); g.stroke();
}

function goalLabel(goal, taught) { return taught ? goal + " (taught)" : goal; }

function onStep(s) {
  state.step = s;
  text("step", s.step); text("mode", s.mode); text("goal", s.taught_goal ? goalLabel(s.taught_goal, true) : s.goal);
  $("halted").hidden = !s.halted;
  showSonars(s);
  text("action", s.action);
  text("explored", s.explored ? "yes (random action)" : "no");
  text("motor-forward", fixed(s.motors[0], 2)); text("motor-turn", fixed(s.motors[1], 2));
  if (s.memory) {
    text("memory", s.memory.count + " points" +
         (typeof s.memory.nearest_m === "number" ? ", nearest " + fixed(s.memory.nearest_m, 2) + " m from the body" : "") +
         ", turns allowed left " + fixed(s.memory.turn_limits[0], 2) + " right " + fixed(s.memory.turn_limits[1], 2) +
         (typeof s.memory.back_limit === "number" ? ", backing " + fixed(s.memory.back_limit, 2) : ""));
  }
  text("reward", fixed(s.reward, 3)); text("predicted-reward", fixed(s.predicted_reward, 3));
  state.rewards.push([s.timestamp_ms / 1000, s.reward, s.predicted_reward]);
  if (state.rewards.length > MAX_REWARD_POINTS) state.rewards.shift();
  drawRing(); drawRewards();
  if (state.config.world) drawRoom();
}

function gateDecision(training) {
  const st = training.state || "";
  if (st.startsWith("rejected a candidate")) return st;
  if (st.includes("accepted")) return "accepted the last candidate";
  return training.accepted + training.rejected > 0 ? "(see training)" : "no candidate yet";
}

// A button for each goal the robot was taught (corvidctl goal teach NAME),
// made again only when the names change.
function showTaughtGoals(names) {
  const box = $("taught-goals");
  if (box.dataset.names === names.join("\n")) return;
  box.dataset.names = names.join("\n");
  box.replaceChildren(...names.map((name) => {
    const b = document.createElement("button");
    b.textContent = goalLabel(name, true);
    b.dataset.taughtGoal = name;
    b.disabled = !!state.config.read_only;
    b.addEventListener("click", () => send({request: "set_goal", goal: name}));
    return b;
  }));
}

function onStatus(s) {
  state.status = s;
  const taught = s.taught_goals || [];
  showTaughtGoals(taught);
  text("mode", s.mode); text("goal", goalLabel(s.goal, taught.includes(s.goal)));
  text("epsilon", fixed(s.epsilon, 2));
  // Disarmed (every start is, until an operator arms it): why, in red.
  $("paused-reason").hidden = s.armed !== false;
  text("paused-reason", s.armed === false ? "DISARMED: " + (s.disarmed_reason || "not armed") : "");
  // Boxed in (corvidd's journal says so from 10 s on): how long, and the way out.
  const blocked = s.blocked_s >= 10;
  $("blocked").hidden = !blocked;
  text("blocked", blocked ? "BLOCKED " + fixed(s.blocked_s, 1) + " s: no advance allowed (forget the room frees it)" : "");
  const q = (h) => h.p50 + " / " + h.p99 + " / " + h.max + " us";
  text("jitter", q(s.loop.jitter_us)); text("duration", q(s.loop.duration_us));
  text("overruns", s.loop.overruns); text("realtime", s.loop.realtime);
  const log = s.experience_log;
  text("log", log.frames + " frames, " + log.errors + " errors" + (log.degraded ? ", DEGRADED" : ""));
  text("training", (s.training.active ? "running: " : "") + s.training.state);
  text("gate", gateDecision(s.training));
  text("model", "hidden " + s.model.hidden + " (" + s.model.origin + ")");
  text("models", s.training.accepted + " / " + s.training.rejected);
  const bus = s.devices.bus, md = s.devices.motor_driver;
  text("bus", bus.name + (bus.down ? ": DOWN" : ": up") + ", " + bus.reopens + " reopens" +
       (bus.fault && bus.fault !== "none" ? ", fault " + bus.fault : ""));
  text("motor-driver", md.port + ": " + md.connection + (md.open ? "" : " (closed)") + ", " +
       md.reconnect_attempts + " reconnects, " + md.write_errors + " write errors" +
       (md.fault && md.fault !== "none" ? ", fault " + md.fault : ""));
  const sim = s.devices.simulated_robot;
  if (sim && state.config.world) {
    const [x, y, h] = sim.pose;
    // The simulator's heading keeps counting turns; shown within one turn.
    const degrees = (((h * 180) / Math.PI) % 360 + 360) % 360;
    text("pose", x.toFixed(2) + ", " + y.toFixed(2) + " m, " + degrees.toFixed(0) + " deg");
    text("collisions", sim.collisions);
    const last = state.path[state.path.length - 1];
    if (!last || last[0] !== x || last[1] !== y || last[2] !== h) state.path.push([x, y, h]);
    if (state.path.length > MAX_PATH_POSES) state.path.shift();
    drawRoom();
  }
}

function showLink(connected, message) {
  const link = $("link");
  link.textContent = connected ? "live" : message;
  link.className = connected ? "good" : "bad";
}

// A request to corvidd through the dashboard, behind the page's token.
async function post(request) {
  const response = await fetch("/api/request", {
    method: "POST",
    headers: {"Content-Type": "application/json", "X-Corvid-Token": TOKEN},
    body: JSON.stringify(request),
  });
  return response.json();
}

async function send(request) {
  const reply = $("reply");
  reply.textContent = "sending " + request.request + " ...";
  reply.className = "";
  try {
    const body = await post(request);
    if (body.ok) {
      reply.textContent = request.request + ": ok";
    } else {
      reply.textContent = request.request + ": " + (body.error || JSON.stringify(body));
      reply.className = "error";
    }
  } catch (e) {
    reply.textContent = request.request + ": no answer from the dashboard (" + e + ")";
    reply.className = "error";
  }
}

// The drive pad: while a button is held, its command every 0.15 s, as
// corvidctl drive sends its keys'; corvidd stops the tracks 0.5 s after the
// last. Held means pointer down on it (captured, so sliding off it keeps
// driving): a release, a lost capture, a cancelled touch or a hidden page
// all stop at once.
const kDriveEveryMs = 150;
let driving = null;
async function startDriving(forward, turn) {
  stopDriving();
  const timer = {forward, turn};
  driving = timer;
  if (!state.status || state.status.mode !== "manual") await send({request: "set_mode", mode: "manual"});
  if (driving !== timer) return;  // released while the mode was being set
  const beat = async () => {
    const body = await post({request: "drive", forward, turn}).catch((e) => ({error: String(e)}));
    if (!body.ok) {
      text("reply", "drive: " + (body.error || JSON.stringify(body)));
      $("reply").className = "error";
    }
  };
  beat();
  timer.id = setInterval(beat, kDriveEveryMs);
}
function stopDriving() {
  if (!driving) return;
  clearInterval(driving.id);
  driving = null;
  post({request: "drive", forward: 0, turn: 0}).catch(() => {});
}
function setUpDrivePad() {
  for (const b of document.querySelectorAll("#drive-pad button")) {
    const [forward, turn] = b.dataset.drive.split(",").map(Number);
    b.disabled = !!state.config.read_only;
    b.addEventListener("pointerdown", (e) => {
      e.preventDefault();
      b.setPointerCapture(e.pointerId);
      startDriving(forward, turn);
    });
    for (const end of ["pointerup", "pointercancel", "lostpointercapture"]) b.addEventListener(end, stopDriving);
  }
  document.addEventListener("visibilitychange", () => { if (document.hidden) stopDriving(); });
  const leave = $("drive-leave");
  leave.disabled = !!state.config.read_only;
  leave.addEventListener("click", () => { stopDriving(); send({request: "set_mode", mode: "paused"}); });
}

function setUpButtons() {
  for (const b of document.querySelectorAll("button[data-request]")) {
    if (state.config.read_only) b.disabled = true;
    b.addEventListener("click", () => {
      const r = {request: b.dataset.request};
      if (b.dataset.goal) r.goal = b.dataset.goal;
      if (b.dataset.mode) r.mode = b.dataset.mode;
      send(r);
    });
  }
  $("read-only").hidden = !state.config.read_only;
}

async function start() {
  if (!TOKEN) {
    showLink(false, "no token: open the address corvidctl dashboard printed (it ends in #token=...)");
    return;
  }
  const config = await fetch("/api/config");
  if (!config.ok) {
    showLink(false, (await config.json()).error);
    return;
  }
  state.config = await config.json();
  setUpButtons();
  setUpDrivePad();
  if (state.config.world) {
    $("room-panel").hidden = false;
    text("world-name", state.config.world.name);
    drawRoom();
  }
  drawRing();
  // The session cookie opens the stream: no token in a URL.
  const events = new EventSource("/events");
  events.addEventListener("history", (e) => {
    const h = JSON.parse(e.data);
    state.rewards = h.rewards; state.path = h.path;
  });
  events.addEventListener("link", (e) => {
    const l = JSON.parse(e.data);
    showLink(l.connected, "corvidd: " + l.error);
  });
  events.addEventListener("step", (e) => onStep(JSON.parse(e.data)));
  events.addEventListener("status", (e) => onStatus(JSON.parse(e.data)));
  // EventSource reconnects by itself; until it has, say so.
  events.onerror = () => showLink(false, "lost the dashboard (corvidctl dashboard); retrying");
}

start().catch((e) => showLink(false, "could not start: " + e));
