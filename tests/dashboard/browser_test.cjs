// The dashboard in a real browser: corvidd --sim, corvidctl dashboard and
// Debian's chromium (headless, driven over the DevTools protocol by
// puppeteer-core). Exits 77, which ctest shows as skipped (and scripts/test
// fails unless tests/allowed-skips names it), when puppeteer-core or
// chromium is not installed; a chromium that does not start fails. Never
// passes without having looked at the page.
// Usage: node browser_test.cjs CORVIDD CORVIDCTL SOURCE_DIR WORK_DIR
"use strict";
const {spawn, execFileSync} = require("child_process");
const fs = require("fs");
const http = require("http");
const path = require("path");

const SKIP = 77;
const [corvidd, corvidctl, source, work] = process.argv.slice(2);
const chromium = process.env.CORVID_CHROMIUM || "/usr/bin/chromium";
const children = [];

function skip(why) {
  console.log("dashboard browser test: SKIPPED: " + why);
  process.exit(SKIP);
}
function fail(why) {
  console.error("dashboard browser test: FAILED: " + why);
  for (const f of ["corvidd.log", "dashboard.log"]) {
    const p = path.join(work, f);
    if (fs.existsSync(p)) console.error("--- " + f + "\n" + fs.readFileSync(p, "utf8").slice(-3000));
  }
  process.exit(1);
}
process.on("exit", () => children.forEach((c) => c.kill("SIGKILL")));

let puppeteer;
try {
  puppeteer = require("puppeteer-core");
} catch (e) {
  skip("puppeteer-core is not installed (scripts/bootstrap installs it under build/node)");
}
if (!fs.existsSync(chromium)) skip(chromium + " is not installed (scripts/bootstrap installs Debian's chromium)");

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
async function until(what, deadlineMs, probe) {
  const end = Date.now() + deadlineMs;
  let last;
  while (Date.now() < end) {
    try {
      last = await probe();
      if (last) return last;
    } catch (e) {
      last = e.message;
    }
    await sleep(100);
  }
  fail(what + " within " + deadlineMs + " ms (last: " + JSON.stringify(last) + ")");
}

// Waits until the element shows exactly `want`; a failure names what it showed.
async function untilText(page, selector, want, deadlineMs) {
  return until(selector + " showing " + JSON.stringify(want), deadlineMs, async () => {
    const shown = await page.$eval(selector, (e) => e.textContent);
    if (shown !== want) throw new Error("shows " + JSON.stringify(shown));
    return shown;
  });
}

// A page of another origin (another loopback port) that tries what any web
// page the operator has open could try against the dashboard: a simple
// cross-origin fetch (text/plain needs no preflight), a form post into a
// hidden frame, a JSON fetch (which needs a preflight) and reading /events.
function attackerPage(dashboardUrl) {
  const target = dashboardUrl + "api/request";
  return `<!doctype html><html><body>
<iframe name="sink"></iframe>
<form id="f" method="POST" action="${target}" enctype="text/plain" target="sink">
<input name='{"request":"set_mode","mode":"explore","x":"' value='"}'></form>
<script>
window.results = {};
const explore = JSON.stringify({request: "set_mode", mode: "explore"});
const settle = (name, p) => p.then((r) => (results[name] = "answered " + r.type + " " + r.status),
                                   (e) => (results[name] = "failed: " + e));
settle("simple", fetch("${target}", {method: "POST", mode: "no-cors", body: explore}));
settle("json", fetch("${target}", {method: "POST", headers: {"Content-Type": "application/json"}, body: explore}));
const events = new EventSource("${dashboardUrl}events");
events.onmessage = () => (results.events = "read");
events.onerror = () => { results.events = results.events || "refused"; events.close(); };
document.getElementById("f").submit();
results.form = "submitted";
</script></body></html>`;
}

function start(program, args, log) {
  const out = fs.openSync(path.join(work, log), "w");
  const child = spawn(program, args, {stdio: ["ignore", "pipe", out]});
  children.push(child);
  child.output = "";
  child.stdout.on("data", (d) => (child.output += d));
  return child;
}

const socket = path.join(work, "control.sock");
const status = () => JSON.parse(execFileSync(corvidctl, ["--socket", socket, "--json", "status"], {encoding: "utf8"}));

async function main() {
  fs.rmSync(work, {recursive: true, force: true});
  fs.mkdirSync(work, {recursive: true});
  const world = path.join(source, "worlds/thesis-arena.toml");
  // Real time: one step per 0.3 s, so the page and a status request a few
  // milliseconds later usually describe the same step.
  start(corvidd, ["--config", path.join(source, "config/corvid.toml"), "--sim", world, "--time-scale", "1",
                  "--state-dir", path.join(work, "state"), "--socket", socket], "corvidd.log");
  await until("corvidd answering status with a step", 15000, () => status().last_step);
  const dashboard = start(corvidctl, ["--socket", socket, "dashboard", "--listen", "127.0.0.1:0", "--world", world],
                          "dashboard.log");
  const url = await until("the dashboard printing its address with its token", 10000,
                          () => (dashboard.output.match(/http:\/\/127\.0\.0\.1:\d+\/#token=[0-9a-f]{32}/) || [])[0]);
  const origin = url.slice(0, url.indexOf("#"));

  let browser;
  try {
    browser = await puppeteer.launch({executablePath: chromium, headless: true,
                                      args: ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"]});
  } catch (e) {
    // Installed but not starting is a failure, not a skip: the suite
    // would otherwise pass a browser check that never ran.
    fail("chromium is installed but did not start: " + e.message.split("\n")[0]);
  }
  try {
    const page = await browser.newPage();
    await page.setViewport({width: 1400, height: 1000});
    const pageErrors = [];
    page.on("pageerror", (e) => pageErrors.push(e.message));
    // The token reaches the dashboard in a header only: no URL the page
    // loads holds it, and the address bar drops it once it is kept.
    const token = url.slice(url.indexOf("#token=") + 7);
    const tokenUrls = [];
    // (puppeteer shows the navigation with its fragment, which is never sent.)
    page.on("request", (r) => { if (r.url().split("#")[0].includes(token)) tokenUrls.push(r.url()); });
    await page.goto(url);
    await untilText(page, "#link", "live", 10000);
    if (page.url() !== origin) fail("the address bar still holds the token: " + page.url());
    if (tokenUrls.length) fail("the page loaded URLs holding the token: " + tokenUrls.join(" "));
    await page.reload();
    await untilText(page, "#link", "live", 10000);
    console.log("token kept out of every URL, the page live again after a reload");

    // The ring's numbers against the daemon's own, for one step seen by both.
    const compared = await until("the ring showing the distances of a step the daemon reports", 20000, async () => {
      const shown = await page.evaluate(() => ({
        timestamp: Number(document.getElementById("ring").dataset.timestamp),
        distances: [...Array(8).keys()].map((i) => document.getElementById("d-" + i).textContent),
      }));
      const s = status().last_step;
      if (s.timestamp_ms !== shown.timestamp) return false;
      const expected = s.distances_m.map((d) => d.toFixed(3));
      if (JSON.stringify(expected) !== JSON.stringify(shown.distances)) {
        fail("step " + s.step + ": the ring shows " + shown.distances + ", corvidd reports " + expected);
      }
      return shown;
    });
    console.log("ring matches corvidd at timestamp " + compared.timestamp + " ms: " + compared.distances.join(" "));

    // A goal taught while the robot stands (disarmed) gets a button.
    execFileSync(corvidctl, ["--socket", socket, "goal", "teach", "dock"], {encoding: "utf8"});
    await until("a button for the taught goal", 5000,
                () => page.evaluate(() => !!document.querySelector('button[data-taught-goal="dock"]')));

    // corvidd starts disarmed: the page says so, and its arm button arms.
    if (status().armed !== false) fail("corvidd started armed without --arm");
    await untilText(page, "#paused-reason", "DISARMED: not armed: a first start; corvidctl arm drives", 5000);
    await page.click('button[data-request="arm"]');
    await until("corvidctl status reporting armed after the click", 5000, () => status().armed === true);
    await until("the page's disarmed banner hidden", 5000,
                () => page.evaluate(() => document.getElementById("paused-reason").hidden));
    console.log("armed by a click");

    // In curriculum mode the daemon redraws the goal itself; a mode button
    // first, so only the goal button can change it.
    await page.click('button[data-mode="goal"]');
    await until("corvidctl status reporting mode goal after the click", 5000, () => status().mode === "goal");
    const before = status().goal;
    const wanted = before === "keep_forward_distance" ? "maximize_distances" : "keep_forward_distance";
    await page.click(`button[data-goal="${wanted}"]`);
    await until("corvidctl status reporting goal " + wanted + " after the click", 5000, () => status().goal === wanted);
    await untilText(page, "#reply", "set_goal: ok", 5000);
    await untilText(page, "#goal", wanted, 5000);
    console.log("goal " + before + " -> " + wanted + " by a click");
    await page.click('button[data-taught-goal="dock"]');
    await until("corvidctl status reporting goal dock after the click", 5000, () => status().goal === "dock");
    await untilText(page, "#goal", "dock (taught)", 5000);
    console.log("the taught goal dock by a click");

    await crossOrigin(browser, origin);

    // The drive pad: held, manual mode and the robot turning; released, the
    // tracks stopped (by the release's stop, or at worst corvidd's 0.5 s
    // dead-man); leaving pauses.
    const pad = await page.$('#drive-pad button[data-drive="0,0.6"]');
    const box = await pad.boundingBox();
    await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
    await page.mouse.down();
    await until("manual mode and a turn while the pad is held", 5000, () => {
      const s = status();
      return s.mode === "manual" && Math.abs(s.last_step.motors[1]) > 0;
    });
    await page.mouse.up();
    await until("the tracks stopped after the release", 3000, () => {
      const m = status().last_step.motors;
      return m[0] === 0 && m[1] === 0;
    });
    await page.click("#drive-leave");
    await until("paused after leaving manual", 5000, () => status().mode === "paused");
    console.log("driven by the pad: turned while held, stopped on release, paused on leaving");

    await sleep(1000);  // a second of path in the room for the screenshot
    const shot = path.join(work, "dashboard.png");
    await page.screenshot({path: shot, fullPage: true});
    console.log("screenshot: " + shot);
    if (pageErrors.length) fail("errors in the page: " + pageErrors.join("; "));
  } finally {
    await browser.close();
  }
}

// The attacker's page on another port of 127.0.0.1: what the dashboard
// answered each attempt, and the mode unchanged after all of them.
async function crossOrigin(browser, dashboardUrl) {
  const server = http.createServer((req, res) => {
    res.writeHead(200, {"Content-Type": "text/html"});
    res.end(attackerPage(dashboardUrl));
  });
  await new Promise((resolve) => server.listen(0, "127.0.0.1", resolve));
  const attacker = "http://127.0.0.1:" + server.address().port + "/";
  const modeBefore = status().mode;
  if (modeBefore === "explore") fail("the mode is explore before the attack; the test could not see it change");
  const page = await browser.newPage();
  const answers = [];
  page.on("response", async (r) => {
    if (!r.url().startsWith(dashboardUrl)) return;
    let body = "";
    try { body = await r.text(); } catch (e) { body = "(" + e.message.split("\n")[0] + ")"; }
    answers.push(r.request().method() + " " + r.url().slice(dashboardUrl.length - 1) + " -> " + r.status() + " " + body);
  });
  try {
    await page.goto(attacker);
    const results = await until("the attacker's four attempts settling", 10000, async () => {
      const r = await page.evaluate(() => window.results);
      return r && r.simple && r.json && r.events && r.form && answers.some((a) => a.startsWith("POST")) ? r : false;
    });
    await sleep(500);  // the form's frame to load its answer too
    console.log("cross-origin page " + attacker + ": " + JSON.stringify(results));
    for (const a of answers) console.log("  dashboard answered " + a);
    if (results.events === "read") fail("a page of another origin read /events");
    if (results.json.startsWith("answered")) fail("a page of another origin got an answer to a JSON POST: " + results.json);
    const posts = answers.filter((a) => a.startsWith("POST"));
    if (posts.length === 0) fail("no cross-origin POST reached the dashboard: the test saw nothing refused");
    for (const a of posts) if (!/ -> (403|415) /.test(a)) fail("a cross-origin POST was not refused: " + a);
    const modeAfter = status().mode;
    if (modeAfter !== modeBefore) fail("a page of another origin changed the mode " + modeBefore + " -> " + modeAfter);
    console.log("mode still " + modeAfter + " after the cross-origin page");
  } finally {
    await page.close();
    server.close();
  }
}

main().then(() => process.exit(0), (e) => fail(e.stack || String(e)));
