// Opens a replay page in headless Chromium (Debian package chromium) over the DevTools protocol and
// checks it: no console errors and no network requests, the frame count, that scrubbing to the last
// frame draws the ball where the expected position says, that a screenshot is not blank; then it
// plays the episode for a while and reports the frame time (requestAnimationFrame intervals while
// playing, and the drawing time; reported, never asserted). Optional checks: an event kind is
// marked on the timeline and on the field (--event KIND), an estimate is drawn (--estimate
// NAME[:mean], ":mean" when it has no ellipse), the decision panel's text (--decision-text TEXT).
//   node replay_test.mjs PAGE.html --frames N --ball X,Y [--ball-tolerance M] [--screenshot OUT.png]
//        [--play-seconds S] [--event KIND]... [--estimate NAME[:mean]]... [--decision-text TEXT]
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
      "ball-tolerance": { type: "string", default: "0.002" },
      event: { type: "string", multiple: true, default: [] },
      estimate: { type: "string", multiple: true, default: [] },
      "decision-text": { type: "string" },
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
const ball_tolerance = Number(args.values["ball-tolerance"]);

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
  // Pixels are read from a copy in a canvas made for reading (several reads of the page's own
  // canvases make Chromium warn).
  await page.evaluate(() => {
    window.testPixels = (id, x, y, w, h) => {
      const source = document.getElementById(id), copy = document.createElement("canvas");
      copy.width = w; copy.height = h;
      const g = copy.getContext("2d", { willReadFrequently: true });
      g.drawImage(source, x, y, w, h, 0, 0, w, h);
      return g.getImageData(0, 0, w, h).data;
    };
  });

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
  // Every layer but the grid (5) and the events (6) off: trails, cone, detections, filters, labels,
  // camera truth, action targets.
  const overlays = ["1", "2", "3", "4", "7", "8", "9"];
  for (const key of overlays) await page.keyboard.press(key);
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  const probe = await page.evaluate((bx, by) => {
    const v = window.headstartViewer, canvas = document.getElementById("field");
    const ratio = canvas.width / canvas.clientWidth;
    const d = window.testPixels("field", 0, 0, canvas.width, canvas.height);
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
  check(Math.max(Math.abs(probe.drawn[0] - expected_ball[0]), Math.abs(probe.drawn[1] - expected_ball[1])) <= ball_tolerance,
        "the page's last ball position equals the expected one to " + ball_tolerance * 1000 + " mm in x and y", "page " + probe.drawn);

  // Events: each asked-for kind has a tick on the timeline (read back in its colour) and a ring on
  // the field at its frame (with the other layers still off).
  const pixelOf = (canvas_id, x, y) => page.evaluate((id, x, y) => {
    const c = document.getElementById(id), ratio = c.width / c.clientWidth;
    const px = Math.min(c.width - 1, Math.max(0, Math.round(x * ratio))), py = Math.min(c.height - 1, Math.max(0, Math.round(y * ratio)));
    const d = window.testPixels(id, px, py, 1, 1);
    return [d[0], d[1], d[2]];
  }, canvas_id, x, y);
  const hex = (h) => [1, 3, 5].map((i) => parseInt(h.slice(i, i + 2), 16));
  const near = (a, b) => Math.max(...a.map((v, i) => Math.abs(v - b[i]))) <= 24;
  for (const kind of args.values.event) {
    const events = await page.evaluate((k) => window.headstartViewer.events().filter((e) => e.kind === k), kind);
    check(events.length > 0, "the replay has a '" + kind + "' event", "none");
    if (!events.length) continue;
    const colour = hex(await page.evaluate((k) => window.headstartViewer.eventColour(k), kind));
    const ev = events[0];
    // The timeline with the cursor away from the tick (at the last frame, or the first).
    await page.evaluate((f) => window.headstartViewer.drawFrame(f), ev.f === expected_frames - 1 ? 0 : expected_frames - 1);
    const tick = (await page.evaluate(() => window.headstartViewer.timelineEventMarks())).find((m) => m.kind === kind && m.f === ev.f);
    const tick_pixel = tick ? await pixelOf("timeline", tick.x, tick.y) : null;
    check(tick && near(tick_pixel, colour), "a '" + kind + "' tick on the timeline at frame " + ev.f,
          tick ? "pixel " + tick_pixel + ", colour " + colour : "no tick");
    await page.evaluate((f) => window.headstartViewer.drawFrame(f), ev.f);
    const ring = (await page.evaluate(() => window.headstartViewer.fieldEventMarks())).find((m) => m.kind === kind && m.f === ev.f);
    const ring_pixel = ring ? await pixelOf("field", ring.x + ring.r, ring.y) : null;
    check(ring && near(ring_pixel, colour), "a '" + kind + "' ring on the field at frame " + ev.f + (ev.text ? " (" + ev.text + ")" : ""),
          ring ? "pixel " + ring_pixel + ", colour " + colour : "no ring");
  }
  for (const key of overlays) await page.keyboard.press(key);

  // Estimates: drawn at some frame (a sample of 40 frames), the filters layer (key 4) changing
  // the pixel at the drawn mean; ":mean" ones without an ellipse.
  for (const spec of args.values.estimate) {
    const [name, form] = spec.split(":");
    const found = await page.evaluate((name, frames) => {
      const v = window.headstartViewer;
      for (let k = 1; k <= 40; ++k) {
        const f = Math.floor(k * (frames - 1) / 40);
        v.drawFrame(f);
        const e = v.drawnEstimates().find((d) => d.name === name);
        if (e) return { f, ...e };
      }
      return null;
    }, name, expected_frames);
    check(found !== null, "the '" + name + "' estimate is drawn", "not at any of 40 frames");
    if (!found) continue;
    check(form === "mean" ? !found.ellipse : found.ellipse, "the '" + name + "' estimate is drawn " +
          (form === "mean" ? "as a mean without an ellipse (no covariance kept)" : "with its 2-sigma ellipse"), "ellipse " + found.ellipse);
    const drawn_pixels = await page.evaluate((f, x, y) => {
      // Any pixel within 8 px of the mean that the filters layer changes.
      const v = window.headstartViewer, c = document.getElementById("field"), ratio = c.width / c.clientWidth;
      const box = () => window.testPixels("field", Math.round((x - 8) * ratio), Math.round((y - 8) * ratio), Math.round(16 * ratio), Math.round(16 * ratio));
      v.drawFrame(f);
      const a = box();
      document.getElementById("layer-filters").click();
      v.drawFrame(f);
      const b = box();
      document.getElementById("layer-filters").click();
      v.drawFrame(f);
      let changed = 0;
      for (let i = 0; i < a.length; i += 4) if (a[i] !== b[i] || a[i + 1] !== b[i + 1] || a[i + 2] !== b[i + 2]) ++changed;
      return changed;
    }, found.f, found.x, found.y);
    check(drawn_pixels > 5, "the filters layer draws '" + name + "' at frame " + found.f, drawn_pixels + " pixels change");
  }
  if (args.values["decision-text"] !== undefined) {
    await page.evaluate((f) => window.headstartViewer.drawFrame(f), expected_frames - 1);
    const text = await page.evaluate(() => window.headstartViewer.decisionText());
    check(text.includes(args.values["decision-text"]), "the decision panel says '" + args.values["decision-text"] + "'", text);
  }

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
  const sync_draw_ms = await page.evaluate(() => window.headstartViewer.timeDraws(0, 120));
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
