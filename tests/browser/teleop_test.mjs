// Opens the teleop page of a running `headstart teleop` in headless Chromium and drives the robot:
// presses the given keys one at a time (turn-based pacing: each press is one decision), waiting
// for the server's answer to each, until the episode has ended. Checks: the page connects and
// shows the keys, each press adds a decision (or ends the episode), no console errors, no request
// outside the server, the viewer draws the live episode, the tally counts the recorded episode; a
// second page is refused while the first drives. Prints the actions pressed, in order, as
// "actions: a,b,c" for the caller to compare with demos.h5.
//   node teleop_test.mjs URL --keys w,a,d,s [--screenshot OUT.png]
// Exit 0 when every check passes, 1 when one fails, 2 on bad usage.
import { parseArgs } from "node:util";
import { existsSync } from "node:fs";
import { createRequire } from "node:module";
import { join } from "node:path";

const driver = process.env.HEADSTART_BROWSER_DRIVER;
if (!driver || !existsSync(join(driver, "node_modules", "puppeteer-core"))) {
  console.error("teleop_test: no puppeteer-core in HEADSTART_BROWSER_DRIVER=" + driver +
                " (tools/test installs it: bash tests/browser/driver.sh install)");
  process.exit(2);
}
const puppeteer = createRequire(join(driver, "package.json"))("puppeteer-core");

let args;
try {
  args = parseArgs({
    allowPositionals: true,
    options: {
      keys: { type: "string" },
      hold: { type: "string" },  // real time: hold this key for two decisions, then let go
      partial: { type: "boolean", default: false },  // press the keys, leave the episode open
      screenshot: { type: "string" },
      chromium: { type: "string", default: process.env.CHROMIUM || "/usr/bin/chromium" },
    },
  });
} catch (e) {
  console.error("teleop_test: " + e.message);
  process.exit(2);
}
const url = args.positionals[0];
if (!url || !(args.values.keys || args.values.hold) || !url.startsWith("http://127.0.0.1:")) {
  console.error("usage: node teleop_test.mjs http://127.0.0.1:PORT/ --keys w,a,d,s | --hold KEY [--screenshot OUT.png]");
  process.exit(2);
}
const keys = args.values.keys ? args.values.keys.split(",") : [];

let passed = 0, failed = 0;
function check(ok, what, detail) {
  if (ok) { passed++; console.log("ok   " + what); }
  else { failed++; console.log("FAIL " + what + (detail ? ": " + detail : "")); }
}

const browser = await puppeteer.launch({
  executablePath: args.values.chromium,
  headless: true,
  args: ["--no-sandbox", "--disable-dev-shm-usage", "--window-size=1400,1000", "--hide-scrollbars"],
  defaultViewport: { width: 1400, height: 1000, deviceScaleFactor: 1 },
  protocolTimeout: 60000,
});
try {
  const page = await browser.newPage();
  const problems = [];
  page.on("console", (m) => { if (m.type() === "error" || m.type() === "warn") problems.push(m.type() + ": " + m.text()); });
  page.on("pageerror", (e) => problems.push("page error: " + e.message));
  await page.setRequestInterception(true);
  const origin = new URL(url).origin;
  page.on("request", (r) => {
    if (!r.url().startsWith(origin) && !r.url().startsWith("data:")) { problems.push("network request: " + r.url()); r.abort(); }
    else r.continue();
  });
  await page.goto(url, { waitUntil: "load", timeout: 30000 });
  await page.waitForFunction(() => window.headstartTeleop && window.headstartTeleop.hello, { timeout: 60000 });
  const hello = await page.evaluate(() => window.headstartTeleop.hello);
  if (args.values.hold) {
    // Real time: the world moves on the clock with the held key; released, the robot stops.
    check(hello.pacing === "realtime", "real-time pacing", hello.pacing);
    const key = args.values.hold, action = hello.keys.find((k) => k.key === key).action;
    await page.bringToFront();
    await page.keyboard.down(key);
    await page.waitForFunction((a) => window.headstartTeleop.state.decision >= 2 && window.headstartTeleop.state.held === a,
                               { timeout: 60000 }, action);
    await page.keyboard.up(key);
    await page.waitForFunction(() => window.headstartTeleop.episodeEnds.length >= 1, { timeout: 60000 });
    const end = await page.evaluate(() => window.headstartTeleop.episodeEnds[0]);
    const chosen = end.replay.decisions[0].action.map((a) => hello.actions[a]);
    check(end.recorded && chosen.includes(action) && chosen[chosen.length - 1] === "stop",
          "held " + key + " acted on the clock, released the robot stopped", chosen.join(","));
    check(problems.length === 0, "no console errors or warnings, no outside requests", problems.join("; "));
    console.log("actions: " + chosen.join(","));
    throw { done: true };
  }
  check(hello.pacing === "turn", "turn-based pacing", hello.pacing);
  const keyText = await page.evaluate(() => document.getElementById("teleop-keys").textContent);
  const bound = {};
  for (const k of hello.keys) bound[k.key] = k.action;
  check(hello.keys.every((k) => keyText.includes(k.key) && keyText.includes(k.action.replace(/_/g, " "))),
        "the page shows every key and its action", keyText);
  check(await page.evaluate(() => window.headstartViewer && window.headstartViewer.frameCount >= 1),
        "the viewer shows the episode's start");

  // A second page may load but not drive: its WebSocket is refused while the first is connected.
  const second = await browser.newPage();
  await second.goto(url, { waitUntil: "load", timeout: 30000 });
  await second.waitForFunction(() => window.headstartTeleop && window.headstartTeleop.closed, { timeout: 60000 });
  check(await second.evaluate(() => !window.headstartTeleop.hello), "a second client is refused");
  const refusedText = await second.evaluate(() => document.getElementById("teleop-connection").textContent);
  check(refusedText.includes("another page is driving the robot"), "the second page says why", refusedText);
  await second.close();

  const pressed = [];
  let ended = false;
  const startEpisode = hello.state.episode;
  for (const key of keys) {
    if (!(key in bound)) { check(false, "key " + key + " is bound"); break; }
    const before = await page.evaluate(() => ({ d: window.headstartTeleop.state.decision, ends: window.headstartTeleop.episodeEnds.length, errors: window.headstartTeleop.errors.length }));
    await page.bringToFront();
    await page.keyboard.press(key);
    pressed.push(bound[key]);
    await page.waitForFunction((b) => {
      const t = window.headstartTeleop;
      return t.episodeEnds.length > b.ends || t.errors.length > b.errors || (t.state && t.state.decision > b.d);
    }, { timeout: 60000 }, before);
    const after = await page.evaluate(() => ({ d: window.headstartTeleop.state.decision, ends: window.headstartTeleop.episodeEnds.length, errors: window.headstartTeleop.errors.slice() }));
    check(after.errors.length === before.errors, "key " + key + " (" + bound[key] + ") accepted", after.errors.join("; "));
    if (after.ends > before.ends) { ended = true; break; }
    check(after.d === before.d + 1, "key " + key + " took one decision", before.d + " -> " + after.d);
  }
  if (args.values.partial) {
    // The caller kills the server in the middle of this episode.
    check(!ended, "the episode is still open after " + pressed.length + " decisions");
    check(problems.length === 0, "no console errors or warnings, no outside requests", problems.join("; "));
    console.log("actions: " + pressed.join(","));
    throw { done: true };
  }
  check(ended, "the episode ended after " + pressed.length + " decisions");
  if (ended) {
    const end = await page.evaluate(() => window.headstartTeleop.episodeEnds[0]);
    check(end.recorded === true, "the episode was recorded", JSON.stringify({ recorded: end.recorded }));
    check(end.episode === startEpisode && end.decisions === pressed.length,
          "the end names the episode and its decisions", end.episode + ", " + end.decisions);
    check(end.replay && end.replay.decisions && end.replay.decisions[0].action.length === pressed.length,
          "the final replay holds every decision");
    // The next episode is shown once the last frames have played.
    await page.waitForFunction((e) => window.headstartTeleop.state.episode === e + 1 &&
                                      document.getElementById("teleop-tally").textContent.includes("recorded " + (window.headstartTeleop.state.recorded)),
                               { timeout: 60000 }, startEpisode);
    const tally = await page.evaluate(() => document.getElementById("teleop-tally").textContent);
    check(tally.includes("episode " + (startEpisode + 1)), "the tally moves to the next episode", tally);
    // The goals of every recorded episode, this session's and the file's earlier ones.
    const goals = hello.state.recorded_goals + end.goals;
    check(tally.includes("recorded " + (hello.state.recorded + 1) + " episodes, " + goals + " goals"),
          "the tally counts the recorded episodes and their goals", tally);
    console.log("goals: " + goals);
  }
  // Malformed messages from the page's own socket get an error and the session goes on.
  const errorsBefore = await page.evaluate(() => window.headstartTeleop.errors.length);
  await page.evaluate(() => { window.headstartTeleop.send("not json"); window.headstartTeleop.send({ type: "key", key: "z" }); });
  await page.waitForFunction((n) => window.headstartTeleop.errors.length >= n + 2, { timeout: 60000 }, errorsBefore);
  check(await page.evaluate(() => window.headstartTeleop.connected), "malformed messages get errors, the page stays connected");
  if (args.values.screenshot) await page.screenshot({ path: args.values.screenshot });
  check(problems.length === 0, "no console errors or warnings, no outside requests", problems.join("; "));
  console.log("actions: " + pressed.join(","));
} catch (e) {
  if (!e.done) check(false, "the test ran to its end", e.message);
} finally {
  await browser.close();
}
console.log(passed + " passed, " + failed + " failed");
process.exit(failed ? 1 : 0);
