// The dashboard in a real browser: corvidd --sim, corvidctl dashboard and
// Debian's chromium (headless, driven over the DevTools protocol by
// puppeteer-core). Exits 77, which ctest shows as skipped, when no browser
// can start here; never passes without having looked at the page.
// Usage: node browser_test.cjs CORVIDD CORVIDCTL SOURCE_DIR WORK_DIR
"use strict";
const {spawn, execFileSync} = require("child_process");
const fs = require("fs");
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
  const url = await until("the dashboard printing its address", 10000,
                          () => (dashboard.output.match(/http:\/\/127\.0\.0\.1:\d+\//) || [])[0]);

  let browser;
  try {
    browser = await puppeteer.launch({executablePath: chromium, headless: true,
                                      args: ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"]});
  } catch (e) {
    skip("chromium cannot start here: " + e.message.split("\n")[0]);
  }
  try {
    const page = await browser.newPage();
    await page.setViewport({width: 1400, height: 1000});
    const pageErrors = [];
    page.on("pageerror", (e) => pageErrors.push(e.message));
    await page.goto(url);
    await until("the page showing the link as live", 10000,
                () => page.$eval("#link", (e) => e.textContent === "live" || e.textContent));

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

    // In curriculum mode the daemon redraws the goal itself; a mode button
    // first, so only the goal button can change it.
    await page.click('button[data-mode="goal"]');
    await until("corvidctl status reporting mode goal after the click", 5000, () => status().mode === "goal");
    const before = status().goal;
    const wanted = before === "keep_forward_distance" ? "maximize_distances" : "keep_forward_distance";
    await page.click(`button[data-goal="${wanted}"]`);
    await until("corvidctl status reporting goal " + wanted + " after the click", 5000, () => status().goal === wanted);
    await until("the page showing the daemon's reply", 5000,
                () => page.$eval("#reply", (e) => e.textContent === "set_goal: ok" || e.textContent));
    await until("the page showing the new goal", 5000, () => page.$eval("#goal", (e, w) => e.textContent === w || e.textContent, wanted));
    console.log("goal " + before + " -> " + wanted + " by a click");

    await sleep(1000);  // a second of path in the room for the screenshot
    const shot = path.join(work, "dashboard.png");
    await page.screenshot({path: shot, fullPage: true});
    console.log("screenshot: " + shot);
    if (pageErrors.length) fail("errors in the page: " + pageErrors.join("; "));
  } finally {
    await browser.close();
  }
}

main().then(() => process.exit(0), (e) => fail(e.stack || String(e)));
