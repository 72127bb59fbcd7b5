// Opens a replay page in headless Chromium (Debian package chromium) over the DevTools protocol and
// checks it: no console errors and no network requests, the frame count, that scrubbing to the last
// frame draws the ball where the expected position says, that a screenshot is not blank; then it
// plays the episode for a while and reports the frame time.
//   node replay_test.mjs PAGE.html --frames N --ball X,Y [--screenshot OUT.png] [--play-seconds S]
// Exit 0 when every check passes, 1 when one fails, 2 on bad usage.
import { parseArgs } from "node:util";
import { existsSync, writeFileSync } from "node:fs";
import { createRequire } from "node:module";
import { join, resolve } from "node:path";
import { pathToFileURL } from "node:url";

// The driver lives in the cache folder tests/browser/driver.sh names (installed once by tools/test).
const driver = process.env.HEADSTART_BROWSER_DRIVER;
if (!driver || !existsSync(join(driver, "node_modules", "puppeteer-core"))) {
  console.error("replay_test: no puppeteer-core in HEADSTART_BROWSER_DRIVER=" + driver +
                " (tools/test installs it: bash tests/browser/driver.sh install)");
  process.exit(2);
}
const puppeteer = createRequire(join(driver, "package.json"))("puppeteer-core");

let args;
try {
  args = parseArgs({
    allowPositionals: true,
    options: {
      frames: { type: "string" },
      ball: { type: "string" },
      screenshot: { type: "string" },
      "play-seconds": { type: "string", default: "2" },
      chromium: { type: "string", default: process.env.CHROMIUM || "/usr/bin/chromium" },
    },
  });
} catch (e) {
  console.error("replay_test: " + e.message);
  process.exit(2);
}
const page_path = args.positionals[0];
if (!page_path || !args.values.frames || !args.values.ball) {
  console.error("usage: node replay_test.mjs PAGE.html --frames N --ball X,Y [--screenshot OUT.png] [--play-seconds S]");
  process.exit(2);
}
if (!existsSync(args.values.chromium)) {
  console.error("replay_test: no Chromium at " + args.values.chromium + " (Debian package chromium; tools/setup.sh installs it)");
  process.exit(2);
}
const expected_frames = Number(args.values.frames);
const expected_ball = args.values.ball.split(",").map(Number);
const play_seconds = Number(args.values["play-seconds"]);

let passed = 0, failed = 0;
function check(ok, what, detail) {
  if (ok) { passed++; console.log("ok   " + what); }
  else { failed++; console.log("FAIL " + what + (detail ? ": " + detail : "")); }
}

const browser = await puppeteer.launch({
  executablePath: args.values.chromium,
  headless: true,
  // --no-sandbox: CI runs as root, where Chromium's sandbox cannot start.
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
  const url = pathToFileURL(resolve(page_path)).href;
  page.on("request", (r) => {
    // The page must be self-contained: the only request allowed is the page itself.
    if (r.url() !== url && !r.url().startsWith("data:")) { problems.push("network request: " + r.url()); r.abort(); }
    else r.continue();
  });
  const t_open = Date.now();
  await page.goto(url, { waitUntil: "load", timeout: 30000 });
  await page.waitForFunction(() => window.headstartViewer !== undefined, { timeout: 10000 });
  const open_ms = Date.now() - t_open;

  const frames = await page.evaluate(() => window.headstartViewer.frameCount);
  check(frames === expected_frames, "frame count " + frames + " equals the episode's " + expected_frames);
  const slider_max = await page.$eval("#scrub", (s) => Number(s.max));
  check(slider_max === expected_frames - 1, "scrub slider spans every frame", "max " + slider_max);

  // Scrub to the last frame with the slider's own keyboard handling, then look at the ball's pixel
  // with the layers drawn over it switched off (keys 1..8 toggle them).
  await page.focus("#scrub");
  await page.keyboard.press("End");
  await page.$eval("#scrub", (s) => s.dispatchEvent(new Event("input")));
  await page.evaluate(() => document.activeElement.blur());
  const last = await page.evaluate(() => window.headstartViewer.frame);
  check(last === expected_frames - 1, "scrubbing to the end shows the last frame", "frame " + last);
  for (const key of ["1", "2", "3", "4", "6", "7"]) await page.keyboard.press(key);
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  const probe = await page.evaluate((bx, by) => {
    const v = window.headstartViewer, canvas = document.getElementById("field");
    const ratio = canvas.width / canvas.clientWidth;
    // One read-back of the whole canvas (several small ones make Chromium warn).
    const d = canvas.getContext("2d").getImageData(0, 0, canvas.width, canvas.height).data;
    const at = (x, y) => {
      const p = v.fieldToClient(x, y), o = 4 * (Math.round(p[1] * ratio) * canvas.width + Math.round(p[0] * ratio));
      return [d[o], d[o + 1], d[o + 2]];
    };
    return { ball: at(bx, by), aside: at(bx, by + 0.4), drawn: v.ballAt(v.frameCount - 1) };
  }, expected_ball[0], expected_ball[1]);
  const orange = (c) => c[0] > 200 && c[1] > 100 && c[1] < 180 && c[2] < 80;
  check(orange(probe.ball), "the ball is drawn at (" + expected_ball.join(", ") + ") m in the last frame",
        "pixel " + probe.ball + ", the data's last ball " + probe.drawn);
  check(!orange(probe.aside), "0.4 m beside the ball is not ball-coloured", "pixel " + probe.aside);
  check(Math.hypot(probe.drawn[0] - expected_ball[0], probe.drawn[1] - expected_ball[1]) < 0.002,
        "the page's last ball position equals the expected one to 2 mm", "page " + probe.drawn);
  for (const key of ["1", "2", "3", "4", "6", "7"]) await page.keyboard.press(key);

  // Screenshot, read back into the page: enough distinct colours that it is not blank.
  await page.evaluate(() => window.headstartViewer.setFrame(Math.floor(window.headstartViewer.frameCount * 0.4)));
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  const png = await page.screenshot({ type: "png" });
  if (args.values.screenshot) writeFileSync(args.values.screenshot, png);
  const colours = await page.evaluate(async (b64) => {
    const img = new Image();
    img.src = "data:image/png;base64," + b64;
    await img.decode();
    const c = document.createElement("canvas"); c.width = img.width; c.height = img.height;
    const g = c.getContext("2d"); g.drawImage(img, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data, seen = new Set();
    for (let i = 0; i < d.length; i += 4 * 7) seen.add((d[i] >> 3) << 10 | (d[i + 1] >> 3) << 5 | (d[i + 2] >> 3));
    return seen.size;
  }, Buffer.from(png).toString("base64"));
  check(colours > 50, "the screenshot is not blank", colours + " distinct colours");

  // Play from the start at 1x and measure the frame time.
  await page.evaluate(() => { const v = window.headstartViewer; v.setFrame(0); v.setSpeed(1); v.resetStats(); v.play(); });
  await new Promise((r) => setTimeout(r, play_seconds * 1000));
  const stats = await page.evaluate(() => { const v = window.headstartViewer; v.pause(); return { frame: v.frame, ...v.stats() }; });
  const sync_draw_ms = await page.evaluate(() => window.headstartViewer.timeDraws(0, 300));
  check(stats.frame > 0, "playing advances the frame", "frame " + stats.frame);
  const sorted = (a) => a.slice().sort((x, y) => x - y);
  const mean = (a) => a.reduce((s, x) => s + x, 0) / Math.max(1, a.length);
  const intervals = stats.rafIntervals, draws = sorted(stats.drawMs);
  const report = {
    page: page_path, open_ms, frames,
    fps: Number((1000 / mean(intervals)).toFixed(1)),
    frame_interval_p95_ms: Number((sorted(intervals)[Math.floor(intervals.length * 0.95)] || 0).toFixed(2)),
    draw_mean_ms: Number(mean(draws).toFixed(2)),
    draw_p95_ms: Number((draws[Math.floor(draws.length * 0.95)] || 0).toFixed(2)),
    sync_draw_ms: Number(sync_draw_ms.toFixed(2)),
  };
  console.log("measured " + JSON.stringify(report));
  check(problems.length === 0, "no console errors, warnings or network requests", problems.join(" | "));
} finally {
  await browser.close();
}
console.log(passed + " passed, " + failed + " failed");
process.exit(failed ? 1 : 0);
