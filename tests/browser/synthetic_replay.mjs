// A synthetic replay in the "headstart-replay" format (README, "Watching an episode"): a humanoid
// walks an arc and pans its head, a RoboSapien dribbles the ball towards goal B; cameras, filters,
// a grid belief, events and decisions are made up but follow the format's every field. It lets the
// viewer be tested without the simulator.
//   node synthetic_replay.mjs OUT.json [SECONDS]
// Deterministic: a fixed linear congruential stream, no Math.random.
import { writeFileSync } from "node:fs";

const out = process.argv[2];
const seconds = Number(process.argv[3] || 20);
if (!out) {
  console.error("usage: node synthetic_replay.mjs OUT.json [SECONDS]");
  process.exit(2);
}

let state = 12345;
function uniform() {  // Park-Miller, enough for made-up noise
  state = (state * 48271) % 2147483647;
  return state / 2147483647;
}
function gauss() {
  return Math.sqrt(-2 * Math.log(uniform() + 1e-12)) * Math.cos(2 * Math.PI * uniform());
}

const hz = 240, N = Math.round(seconds * hz), cameraEvery = 8;
const field = { length_m: 6, width_m: 4, border_m: 0.7, goal_width_m: 1.5, goal_height_m: 0.8, goal_depth_m: 0.4,
                post_diameter_m: 0.1, ball_radius_m: 0.065 };
const posts = [[-3, 0.8], [-3, -0.8], [3, 0.8], [3, -0.8]];
const round = Math.round;

const time_ms = [], ball = { x_mm: [], y_mm: [] };
const hum = { x_mm: [], y_mm: [], phi_mrad: [] }, head = { pan_mrad: [], tilt_mrad: [] };
const rs = { x_mm: [], y_mm: [], phi_mrad: [] };
const truth = [];
for (let i = 0; i < N; ++i) {
  const t = i / hz, u = t / seconds;
  const hx = -1.5 + 1.2 * Math.sin(0.2 * t), hy = -1.0 + 0.8 * Math.cos(0.2 * t), hphi = Math.atan2(-0.8 * 0.2 * Math.sin(0.2 * t), 1.2 * 0.2 * Math.cos(0.2 * t));
  const pan = 1.6 * Math.sin(0.7 * t), tilt = 0.3 + 0.15 * Math.sin(0.31 * t);
  const bx = -0.5 + 3.7 * u, by = 0.6 * Math.sin(1.5 * u) * (1 - u);
  const dirx = 3.7 / seconds, diry = 0.6 * 1.5 / seconds * Math.cos(1.5 * u) * (1 - u) - 0.6 * Math.sin(1.5 * u) / seconds;
  const rphi = Math.atan2(diry, dirx), rx = bx - 0.2 * Math.cos(rphi), ry = by - 0.2 * Math.sin(rphi);
  time_ms.push(round(t * 1000 * 1000) / 1000);
  ball.x_mm.push(round(bx * 1000)); ball.y_mm.push(round(by * 1000));
  hum.x_mm.push(round(hx * 1000)); hum.y_mm.push(round(hy * 1000)); hum.phi_mrad.push(round(hphi * 1000));
  head.pan_mrad.push(round(pan * 1000)); head.tilt_mrad.push(round(tilt * 1000));
  rs.x_mm.push(round(rx * 1000)); rs.y_mm.push(round(ry * 1000)); rs.phi_mrad.push(round(rphi * 1000));
  truth.push({ hx, hy, hphi, pan, bx, by, rx, ry, rphi });
}

function cameraFrames(robotIndex, hfov, range) {
  const f = [], detections = [], occluded = [];
  for (let i = 0; i < N; i += cameraEvery) {
    const s = truth[i];
    const [x, y, phi, yaw] = robotIndex === 0 ? [s.hx, s.hy, s.hphi, s.hphi + s.pan] : [s.rx, s.ry, s.rphi, s.rphi];
    const dets = [], occ = [];
    const objects = posts.map(function (p, k) { return [k, p[0], p[1]]; }).concat([[4, s.bx, s.by]]);
    for (const [object, ox, oy] of objects) {
      const dx = ox - x, dy = oy - y, r = Math.hypot(dx, dy), b = Math.atan2(dy, dx) - phi;
      const rel = Math.atan2(Math.sin(b - (yaw - phi)), Math.cos(b - (yaw - phi)));
      if (Math.abs(rel) > hfov / 2 || r > range) continue;
      if (object === 2 && robotIndex === 0 && (i / cameraEvery) % 7 === 3) { occ.push(object); continue; }
      if (uniform() < 0.15) continue;  // missed
      const sideKnown = object === 4 || (i / cameraEvery) % 5 !== 0 ? 1 : 0;
      dets.push([object, round((r + 0.03 * r * gauss()) * 1000), round((b + 0.02 * gauss()) * 1000), sideKnown]);
    }
    if ((i / cameraEvery) % 37 === 11) dets.push([4, 1500, 200, 1 | 2]);  // a false positive
    f.push(i); detections.push(dets); occluded.push(occ);
  }
  return { f, detections, occluded };
}

function filterSeries(kind, getTruth, every) {
  const series = { kind, name: kind === "ball" ? "ball filter" : "pose filter", f: [], x_mm: [], y_mm: [], sx_mm: [], sy_mm: [], rho_milli: [] };
  if (kind === "pose") { series.phi_mrad = []; series.sphi_mrad = []; }
  for (let i = 0; i < N; i += every) {
    const t = i / hz, reset = t > 7 && t < 9, [x, y, phi] = getTruth(truth[i]);
    const sx = reset ? 1.2 : 0.05 + 0.1 * Math.abs(Math.sin(0.5 * t)), sy = reset ? 0.9 : 0.04 + 0.08 * Math.abs(Math.cos(0.4 * t));
    series.f.push(i);
    series.x_mm.push(round((x + sx * 0.3 * gauss()) * 1000)); series.y_mm.push(round((y + sy * 0.3 * gauss()) * 1000));
    series.sx_mm.push(round(sx * 1000)); series.sy_mm.push(round(sy * 1000)); series.rho_milli.push(round(600 * Math.sin(0.3 * t)));
    if (kind === "pose") { series.phi_mrad.push(round((phi + 0.05 * gauss()) * 1000)); series.sphi_mrad.push(round((reset ? 1.5 : 0.1) * 1000)); }
  }
  return series;
}

function gridSeries(every) {
  const cell = 0.2, nx = 37, ny = 27, x0 = -3.7, y0 = -2.7, f = [], p = [];
  for (let i = 0; i < N; i += every) {
    const s = truth[i], t = i / hz, spread = t > 7 && t < 9 ? 1.5 : 0.3;
    const values = new Uint8Array(nx * ny);
    let max = 0;
    const raw = new Float64Array(nx * ny);
    for (let iy = 0; iy < ny; ++iy) for (let ix = 0; ix < nx; ++ix) {
      const cx = x0 + (ix + 0.5) * cell, cy = y0 + (iy + 0.5) * cell;
      const v = Math.exp(-((cx - s.rx) ** 2 + (cy - s.ry) ** 2) / (2 * spread * spread)) +
                0.3 * Math.exp(-((cx + s.rx) ** 2 + (cy + s.ry) ** 2) / (2 * spread * spread));
      raw[iy * nx + ix] = v; max = Math.max(max, v);
    }
    for (let k = 0; k < raw.length; ++k) values[k] = Math.round(255 * raw[k] / max);
    f.push(i); p.push(Buffer.from(values).toString("base64"));
  }
  return { x0_m: x0, y0_m: y0, cell_m: cell, nx, ny, f, p };
}

const actions = ["walk_slow", "walk_fast", "turn_left", "turn_right", "stop"];
const decisions = { robot: 1, actions, f: [], action: [], allowed: [], reward: [], reward_name: "r", q: [], extras: { "1-lambda": [], novelty: [] } };
const every = hz / 2;
for (let i = 0; i < N; i += every) {
  const k = i / every;
  decisions.f.push(i);
  const q = actions.map(function (_, a) { return Math.round((0.5 * Math.sin(0.3 * k + a) + 0.1 * a) * 1e4) / 1e4; });
  let best = 0; for (let a = 1; a < q.length; ++a) if (q[a] > q[best]) best = a;
  decisions.action.push(best); decisions.q.push(q);
  decisions.allowed.push(actions.map(function (_, a) { return a === 4 && k % 3 === 0 ? 0 : 1; }));
  decisions.reward.push(i + every >= N ? 1 : 0);
  decisions["extras"]["1-lambda"].push(Math.round(Math.exp(-k / 15) * 1e4) / 1e4);
  decisions["extras"].novelty.push(Math.round((40 + 30 * Math.sin(0.2 * k)) * 100) / 100);
}

// A memory without covariance (as dribbling by vision keeps): the ball a little behind the truth,
// forgotten for a while; null sigmas.
const memory = { kind: "ball", name: "ball memory", f: [], x_mm: [], y_mm: [], sx_mm: [], sy_mm: [], rho_milli: [], valid: [] };
for (let i = 0; i < N; i += cameraEvery) {
  const s = truth[Math.max(0, i - hz / 4)], known = !(i > 12 * hz && i < 13 * hz);
  memory.f.push(i); memory.valid.push(known ? 1 : 0);
  memory.x_mm.push(known ? round(s.bx * 1000) : null); memory.y_mm.push(known ? round(s.by * 1000) : null);
  memory.sx_mm.push(null); memory.sy_mm.push(null); memory.rho_milli.push(null);
}
// Continuous decisions (as scripted play's): the humanoid walks to a field point.
const targets = { robot: 0, actions: [], value_names: ["target_x_m", "target_y_m"], reward_name: "R", f: [], values: [], reward: [], extras: {} };
for (let i = 0; i < N; i += hz / 5) {
  targets.f.push(i); targets.values.push([round(truth[i].bx * 1000) / 1000, round(truth[i].by * 1000) / 1000]);
  targets.reward.push(Math.round(1000 * (0.5 + 0.4 * Math.sin(i / hz))) / 1000);
}

const replay = {
  format: "headstart-replay", version: 1, title: "synthetic replay (viewer test)",
  meta: { run: "synthetic", job: "synthetic-s00", episode: 0, task: "dribble", agent: "none" },
  result: { return: 1, decisions: decisions.f.length, goals: 1, final_reward: 1 },
  field, frame_count: N, camera_period_s: cameraEvery / hz, time_ms, ball,
  robots: [
    { name: "humanoid", kind: "humanoid", radius_m: 0.12, height_m: 0.45,
      camera: { hfov_rad: 60 * Math.PI / 180, vfov_rad: 45 * Math.PI / 180, max_range_m: 6, height_m: 0.42, pitch_rad: 0 },
      pose: hum, head, camera_frames: cameraFrames(0, 60 * Math.PI / 180, 6),
      filters: [filterSeries("pose", function (s) { return [s.hx, s.hy, s.hphi]; }, 1),
                filterSeries("ball", function (s) { return [s.bx, s.by]; }, 1)] },
    { name: "robosapien", kind: "robosapien", radius_m: 0.15, height_m: 0.34,
      camera: { hfov_rad: 120 * Math.PI / 180, vfov_rad: 90 * Math.PI / 180, max_range_m: 4, height_m: 0.3, pitch_rad: 0.6 },
      pose: rs, camera_frames: cameraFrames(1, 120 * Math.PI / 180, 4), grid: gridSeries(cameraEvery), filters: [memory] },
  ],
  events: [{ f: 3 * hz, robot: 0, kind: "kidnapped", text: "kidnapped to test position 0" },
           { f: 3 * hz, robot: 0, kind: "lost" },
           { f: 7 * hz, robot: 0, kind: "filter_reset", text: "pose filter lost" },
           { f: 9 * hz, robot: 0, kind: "relocalised" },
           { f: N - 1, robot: -1, kind: "goal" }],
  decisions: [decisions, targets],
};
writeFileSync(out, JSON.stringify(replay));
// For the test script: the frame count and the last ball position in metres.
console.log(N + " " + ball.x_mm[N - 1] / 1000 + "," + ball.y_mm[N - 1] / 1000);
