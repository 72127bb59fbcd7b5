#include "farm/experiment.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <set>
#include <sstream>

#include "core/error.hpp"
#include "core/field.hpp"
#include "farm/job_world.hpp"
#include "farm/jobs.hpp"
#include "farm/task_kinds.hpp"
#include "sim/camera.hpp"

#ifndef HEADSTART_ASSETS_DIR
#define HEADSTART_ASSETS_DIR "assets"
#endif

namespace headstart::farm {

namespace {

constexpr const char* kRunKeyNotSwept =
    "the run.* keys set up the run, not its jobs (independent repetitions come from run.seeds)";
constexpr const char* kCheckpointKeyNotSwept =
    "checkpoints say when jobs save their state, which no result depends on";

void AddRunKeys(io::ConfigSchema& s) {
  s.Add(io::NotSwept(
      io::StringKey("run.name", "headstart",
                    "Name of the experiment; the default output folder is runs/<name>-<UTC time>."),
      kRunKeyNotSwept));
  s.Add(io::NotSwept(io::IntKey("run.seed", 1, "1",
                                "Base seed: every random stream is derived from it, the seed "
                                "index, the job and its purpose.",
                                0, 9.0e15),
                     kRunKeyNotSwept));
  s.Add(io::NotSwept(
      io::IntKey("run.seeds", 1, "1",
                 "Number of seeds (independent repetitions) of every job; --set run.seeds=3 "
                 "shrinks any experiment for a quick look.",
                 1, 10000),
      kRunKeyNotSwept));
  s.Add(io::NotSwept(
      io::IntKey("run.threads", 0, "1",
                 "Worker threads (0 = all cores). Results do not depend on it.", 0, 1024),
      kRunKeyNotSwept));
  s.Add(io::NotSwept(
      io::StringKey(
          "run.sweep_design", "grid",
          "How the [sweep] axes combine: grid (every combination of their values) or "
          "one_at_a_time (the first value of every axis is the baseline point; then each other "
          "value of one axis, every other axis at its first value).",
          {"grid", "one_at_a_time"}),
      kRunKeyNotSwept));
  s.Add(io::NotSwept(
      io::StringKey(
          "run.assets", "",
          "Folder holding robots/*.urdf; empty means $HEADSTART_ASSETS, else the installed "
          "share/headstart/assets beside the executable, else the source tree's assets/."),
      kRunKeyNotSwept));
}

void AddFieldKeys(io::ConfigSchema& s) {
  const FieldSpec f;
  // The minimum is the smallest field on which every task finds its episode starts
  // (core/field.hpp): a smaller one is refused here, before any output folder exists.
  s.Add(io::DoubleKey("field.length", f.length_m, "m",
                      "Touchline length, goal line to goal line (2012 KidSize field: 6 m; the "
                      "minimum is the smallest on which every task finds its episode starts).",
                      kMinFieldLengthM, 30));
  s.Add(io::DoubleKey("field.width", f.width_m, "m",
                      "Goal line length (2012 KidSize field: 4 m; the minimum is the smallest on "
                      "which every task finds its episode starts).",
                      kMinFieldWidthM, 20));
  s.Add(io::DoubleKey("field.border", f.border_m, "m",
                      "Carpet beyond the lines, up to the boundary wall.", 0.1, 5));
  s.Add(io::DoubleKey("field.goal_width", f.goal_width_m, "m",
                      "Inner distance between the goal posts (2012 KidSize: 1.5 m).", 0.2, 10));
  s.Add(io::DoubleKey("field.goal_height", f.goal_height_m, "m",
                      "Crossbar height (2012 KidSize: 0.8 m).", 0.1, 5));
  s.Add(io::DoubleKey("field.goal_depth", f.goal_depth_m, "m",
                      "Depth of the goal behind its line (the net).", 0.1, 2));
  s.Add(io::DoubleKey("field.post_diameter", f.post_diameter_m, "m",
                      "Diameter of posts and crossbar.", 0.01, 0.5));
  s.Add(io::DoubleKey("field.ball_radius", f.ball_radius_m, "m", "Ball radius.", 0.02, 0.5));
  s.Add(io::DoubleKey("field.ball_mass", f.ball_mass_kg, "kg", "Ball mass.", 0.01, 5));
  s.Add(io::DoubleKey("field.wall_height", f.wall_height_m, "m",
                      "Height of the boundary wall around the carpet.", 0.05, 2));
}

void AddPhysicsKeys(io::ConfigSchema& s) {
  const sim::PhysicsSpec p;
  s.Add(io::DoubleKey("physics.hz", p.physics_hz, "Hz",
                      "Fixed physics step rate (one Bullet internal step per step).", 30, 10000));
  s.Add(io::IntKey("physics.solver_iterations", p.solver_iterations, "1",
                   "Sequential-impulse solver iterations per step.", 1, 500));
  s.Add(io::DoubleKey("physics.gravity", p.gravity_mps2, "m/s^2", "Gravity.", 0, 100));
  s.Add(io::DoubleKey("physics.ground_friction", p.ground_friction, "1",
                      "Coulomb friction of the carpet.", 0, 5));
  s.Add(io::DoubleKey("physics.ball_restitution", p.ball_restitution, "1",
                      "Bounce of the ball off posts, walls and robots.", 0, 1));
  s.Add(io::DoubleKey("physics.ball_rolling_friction", p.ball_rolling_friction, "1",
                      "Bullet rolling friction of the ball (slows a rolling ball).", 0, 1));
  s.Add(io::DoubleKey("physics.ball_spinning_friction", p.ball_spinning_friction, "1",
                      "Bullet spinning friction of the ball.", 0, 1));
  s.Add(io::DoubleKey("physics.ball_linear_damping", p.ball_linear_damping, "1/s",
                      "Linear damping of the ball (air drag and carpet pile): the fraction of its "
                      "speed lost per second.",
                      0, 1));
}

void AddCheckpointKeys(io::ConfigSchema& s) {
  s.Add(io::NotSwept(
      io::IntKey("checkpoint.episodes", 20, "1",
                 "A job writes its checkpoint (DIR/jobs/ID.h5) after this many episodes.", 1, 1e9),
      kCheckpointKeyNotSwept));
  s.Add(io::NotSwept(
      io::DoubleKey("checkpoint.seconds", 60, "s",
                    "... or after this much wall-clock time, whichever comes first.", 0.1, 86400),
      kCheckpointKeyNotSwept));
}

void AddPerceptionKeys(io::ConfigSchema& s) {
  const perception::UncertaintyWeights w;
  s.Add(io::DoubleKey("perception.c_r", w.c_r, "1/m^2",
                      "Weight of the robot position variance in the uncertainty terms and the "
                      "localisation reward (eq. 2).",
                      0, 1e6));
  s.Add(io::DoubleKey("perception.c_phi", w.c_phi, "1/rad^2",
                      "Weight of the robot heading variance (eq. 2).", 0, 1e6));
  s.Add(io::DoubleKey("perception.c_b", w.c_b, "1/m^2",
                      "Weight of the ball position variance (eq. 2).", 0, 1e6));
}

// The sensor difficulty model of one robot (sim/robot_model.hpp): defaults are today's camera and
// odometry, a profile (configs/profiles/) sets them, difficulty_scale moves between the two.
void AddSensorKeys(io::ConfigSchema& s, sim::RobotKind kind) {
  const std::string r = sim::RobotName(kind) + ".";
  const sim::CameraModel c = sim::DefaultCamera(kind);
  const sim::LocomotionModel l = sim::DefaultLocomotion(kind);
  s.Add(io::DoubleKey(r + "detect_near", c.detect_probability_near, "1",
                      "Chance of detecting a visible object at 0 m (falls linearly to detect_far "
                      "at the camera's range).",
                      0, 1));
  s.Add(io::DoubleKey(r + "detect_far", c.detect_probability_far, "1",
                      "Chance of detecting a visible object at the camera's maximum range.", 0, 1));
  s.Add(io::DoubleKey(r + "edge_detect_loss", c.edge_detect_loss, "1",
                      "Share of the detection chance lost at the image edge, growing with "
                      "(off-axis angle / half field of view)^2.",
                      0, 1));
  s.Add(io::DoubleKey(r + "range_sigma_fraction", c.range_sigma_fraction, "1",
                      "Range noise sigma per metre of range.", 0, 10));
  s.Add(io::DoubleKey(r + "range_sigma_floor", c.range_sigma_floor_m, "m",
                      "Range noise sigma at 0 m.", 0, 10));
  s.Add(io::DoubleKey(r + "bearing_sigma", c.bearing_sigma_rad, "rad",
                      "Bearing noise sigma at 0 m.", 0, 1));
  s.Add(io::DoubleKey(r + "bearing_sigma_per_m", c.bearing_sigma_per_m, "rad/m",
                      "Growth of the bearing noise sigma per metre of range.", 0, 1));
  s.Add(io::DoubleKey(
      r + "false_positives", c.false_positive_rate, "1/frame",
      "Expected false detections (a random post or the ball at a random place in view) per frame.",
      0, 50));
  s.Add(io::DoubleKey(r + "clutter_balls", c.clutter_ball_rate, "1/frame",
                      "Expected ball-coloured clutter beyond the field lines, reported as the "
                      "ball, per frame (when in view).",
                      0, 50));
  s.Add(io::DoubleKey(r + "wrong_goal", c.wrong_goal_probability, "1",
                      "Chance per frame and goal that its posts are reported as the other goal's "
                      "(colour confusion).",
                      0, 0.5));
  s.Add(io::DoubleKey(r + "side_lost", c.side_lost_probability, "1",
                      "Chance that a post whose partner is in view still comes without its side.",
                      0, 1));
  s.Add(io::DoubleKey(r + "blur_threshold", c.blur_threshold_radps, "rad/s",
                      "Nothing is recognised while the head turns faster than this.", 0.05, 1e6));
  s.Add(io::DoubleKey(
      r + "head_blur_loss", c.head_blur_loss_per_radps, "s/rad",
      "Share of the detection chance lost per rad/s of head speed below the blur threshold.", 0,
      100));
  s.Add(io::DoubleKey(
      r + "walk_blur_loss", c.walk_blur_loss, "1",
      "Share of the detection chance lost while walking or turning at top speed (linear in speed).",
      0, 1));
  s.Add(io::DoubleKey(
      r + "latency", c.latency_s, "s",
      "Delay from image to detections (the filters get each frame this much later).", 0, 2));
  s.Add(io::DoubleKey(
      r + "odometry_noise", l.odometry_noise_fraction, "1",
      "Odometry error sigma per metre walked and per radian turned (the filters are tuned to it).",
      0, 2));
  s.Add(io::DoubleKey(r + "difficulty_scale", 1.0, "1",
                      "Moves every key above from today's default (0) to its configured value (1), "
                      "and beyond (clamped to its range): the axis of the difficulty map.",
                      0, 10));
}

void AddRobotKeys(io::ConfigSchema& s) {
  s.Add(io::StringKey("humanoid.urdf", "robots/kidsize.urdf",
                      "URDF of the KidSize humanoid, relative to run.assets (or absolute)."));
  s.Add(io::StringKey("robosapien.urdf", "robots/robosapien.urdf",
                      "URDF of the RoboSapien, relative to run.assets (or absolute)."));
  s.Add(io::StringKey(
      "robots.extra", "",
      "Extra robots on the field in every task's world, after the task's own: comma-separated "
      "'KIND X_M Y_M PHI_DEG [TEAM]' (kind humanoid or robosapien, a pose inside the carpet, team "
      "0 or 1, default 1), e.g. 'robosapien 1.5 -1 180, humanoid -2 1 0 0'. Scripted play drives "
      "them like its own robots; other tasks leave them standing (obstacles, opponents)."));
  AddSensorKeys(s, sim::RobotKind::kHumanoid);
  AddSensorKeys(s, sim::RobotKind::kRoboSapien);
}

// robots.extra: one placement per comma-separated item.
std::vector<sim::RobotPlacement> ExtraRobots(const io::Config& c, const FieldSpec& field) {
  std::vector<sim::RobotPlacement> robots;
  std::stringstream text(c.GetString("robots.extra"));
  std::string item;
  while (std::getline(text, item, ',')) {
    if (item.find_first_not_of(" \t") == std::string::npos) continue;
    std::istringstream in(item);
    std::string kind, rest;
    double x = 0, y = 0, phi_deg = 0;
    int team = 1;
    const auto bad = [&](const std::string& why) {
      return InputError(
          c.Origin("robots.extra") + ": robots.extra lists '" + item + "': " + why +
          " (give 'KIND X_M Y_M PHI_DEG [TEAM]', kind humanoid or robosapien, team 0 or 1)");
    };
    if (!(in >> kind >> x >> y >> phi_deg)) throw bad("not a kind and three numbers");
    if (std::string word; in >> word) {
      if (word != "0" && word != "1") throw bad("team '" + word + "' is not 0 or 1");
      team = word == "0" ? 0 : 1;
    }
    if (in >> rest) throw bad("too many values");
    sim::RobotPlacement r;
    if (kind == "humanoid")
      r.kind = sim::RobotKind::kHumanoid;
    else if (kind == "robosapien")
      r.kind = sim::RobotKind::kRoboSapien;
    else
      throw bad("unknown kind '" + kind + "'");
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(phi_deg))
      throw bad("numbers must be finite");
    if (std::abs(x) > 0.5 * field.length_m + field.border_m ||
        std::abs(y) > 0.5 * field.width_m + field.border_m) {
      throw bad("the position is off the carpet");
    }
    if (team != 0 && team != 1) throw bad("team must be 0 or 1");
    r.pose = {x, y, DegToRad(phi_deg)};
    r.team = team;
    robots.push_back(r);
  }
  return robots;
}

void ApplySensorKeys(const io::Config& c, sim::RobotModel& model) {
  const std::string r = sim::RobotName(model.kind) + ".";
  sim::CameraModel camera = model.camera;
  camera.detect_probability_near = c.GetDouble(r + "detect_near");
  camera.detect_probability_far = c.GetDouble(r + "detect_far");
  camera.edge_detect_loss = c.GetDouble(r + "edge_detect_loss");
  camera.range_sigma_fraction = c.GetDouble(r + "range_sigma_fraction");
  camera.range_sigma_floor_m = c.GetDouble(r + "range_sigma_floor");
  camera.bearing_sigma_rad = c.GetDouble(r + "bearing_sigma");
  camera.bearing_sigma_per_m = c.GetDouble(r + "bearing_sigma_per_m");
  camera.false_positive_rate = c.GetDouble(r + "false_positives");
  camera.clutter_ball_rate = c.GetDouble(r + "clutter_balls");
  camera.wrong_goal_probability = c.GetDouble(r + "wrong_goal");
  camera.side_lost_probability = c.GetDouble(r + "side_lost");
  camera.blur_threshold_radps = c.GetDouble(r + "blur_threshold");
  camera.head_blur_loss_per_radps = c.GetDouble(r + "head_blur_loss");
  camera.walk_blur_loss = c.GetDouble(r + "walk_blur_loss");
  camera.latency_s = c.GetDouble(r + "latency");
  sim::LocomotionModel locomotion = model.locomotion;
  locomotion.odometry_noise_fraction = c.GetDouble(r + "odometry_noise");
  const double scale = c.GetDouble(r + "difficulty_scale");
  model.camera = sim::ScaleDifficulty(sim::DefaultCamera(model.kind), camera, scale);
  model.locomotion = sim::ScaleDifficulty(sim::DefaultLocomotion(model.kind), locomotion, scale);
}

// The value as the stream key writes it: letters, digits, '.' and '_' kept, '-' as 'm', the rest
// dropped (not one-to-one: kept as it was so that every job draws the numbers it always drew).
std::string StreamKeyValue(const std::string& text) {
  std::string out;
  for (const char c : text) {
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_')
      out += c;
    else if (c == '-')
      out += 'm';
  }
  return out;
}

// The value as a job id writes it: letters, digits and . _ + - kept, every other byte as %XX
// (upper-case hex), so no '=', '/', ':', space or glob character reaches an id and two values
// never share one spelling.
std::string IdValue(const std::string& text) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (std::isalnum(byte) || c == '.' || c == '_' || c == '+' || c == '-') {
      out += c;
    } else {
      out += '%';
      out += kHex[byte >> 4];
      out += kHex[byte & 0xF];
    }
  }
  return out;
}

// The key as a job id writes it: without its section, unless another key of the point has the
// same name in another section.
std::string IdKey(const std::string& key,
                  const std::vector<std::pair<std::string, std::string>>& sweep_point) {
  const auto name = [](const std::string& k) { return k.substr(k.find('.') + 1); };
  for (const auto& other : sweep_point)
    if (other.first != key && name(other.first) == name(key)) return key;
  return name(key);
}

// Sections whose keys affect every task; a sweep over one of them multiplies every task's jobs.
// The sections BuildWorldSpec reads: a job that sweeps one of them needs a world of its own.
bool IsWorldSection(const std::string& section) {
  return section == "field" || section == "physics" || section == "humanoid" ||
         section == "robosapien" || section == "robots";
}

bool IsSharedSection(const std::string& section) {
  return IsWorldSection(section) || section == "perception";
}

std::string SectionOf(const std::string& key) { return key.substr(0, key.find('.')); }

// The number of sweep points that apply to `task`, counted without building them (saturating at
// kMaxJobs + 1), and the axes that make them, as "key (N)" for a message.
std::int64_t CountSweepPoints(const io::Config& config, const std::string& task,
                              std::string& axes) {
  const bool one_at_a_time = config.GetString("run.sweep_design") == "one_at_a_time";
  std::int64_t points = 1;
  for (const io::SweepAxis& axis : config.sweep()) {
    const std::string section = SectionOf(axis.key);
    if (section != task && !IsSharedSection(section)) continue;
    const auto values = static_cast<std::int64_t>(axis.values.size());
    // One at a time: the baseline plus each axis's other values.
    points = one_at_a_time
                 ? points + values - 1
                 : (points > (kMaxJobs + 1) / std::max<std::int64_t>(values, 1) ? kMaxJobs + 1
                                                                                : points * values);
    points = std::min(points, kMaxJobs + 1);
    axes += (axes.empty() ? "" : " x ") + axis.key + " (" + std::to_string(values) + ")";
  }
  return points;
}

// The sweep points that apply to `task`: the grid over axes in the task's own section or a shared
// one.
std::vector<std::vector<std::pair<std::string, std::string>>> SweepPoints(const io::Config& config,
                                                                          const std::string& task) {
  std::vector<std::vector<std::pair<std::string, std::string>>> points{{}};
  const bool one_at_a_time = config.GetString("run.sweep_design") == "one_at_a_time";
  for (const io::SweepAxis& axis : config.sweep()) {
    const std::string section = SectionOf(axis.key);
    if (section != task && !IsSharedSection(section)) continue;
    std::vector<std::vector<std::pair<std::string, std::string>>> grown;
    for (std::size_t p = 0; p < points.size(); ++p) {
      for (std::size_t v = 0; v < axis.values.size(); ++v) {
        // One at a time: a point that already left the baseline (every point but the first)
        // takes only this axis's first value. The points stay in grid order.
        if (one_at_a_time && p > 0 && v > 0) continue;
        auto next = points[p];
        next.emplace_back(axis.key, axis.values[v]);
        grown.push_back(std::move(next));
      }
    }
    points = std::move(grown);
  }
  return points;
}

std::string ResolveAsset(const std::string& assets_dir, const std::string& path) {
  if (std::filesystem::path(path).is_absolute()) return path;
  return (std::filesystem::path(assets_dir) / path).string();
}

std::string AssetsDirOf(const io::Config& c) {
  return c.GetString("run.assets").empty() ? DefaultAssetsDir() : c.GetString("run.assets");
}

}  // namespace

const io::ConfigSchema& ExperimentSchema() {
  static const io::ConfigSchema schema = [] {
    io::ConfigSchema s;
    AddRunKeys(s);
    AddFieldKeys(s);
    AddPhysicsKeys(s);
    AddRobotKeys(s);
    AddPerceptionKeys(s);
    AddCheckpointKeys(s);
    for (const TaskKind& kind : TaskKinds()) kind.add_keys(s);
    return s;
  }();
  return schema;
}

std::vector<std::string> ListValue(const io::Config& config, const std::string& key,
                                   const std::vector<std::string>& allowed) {
  std::vector<std::string> items;
  std::stringstream text(config.GetString(key));
  std::string item;
  while (std::getline(text, item, ',')) {
    const auto begin = item.find_first_not_of(" \t");
    const auto end = item.find_last_not_of(" \t");
    if (begin == std::string::npos) continue;
    item = item.substr(begin, end - begin + 1);
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), item) == allowed.end()) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw InputError(config.Origin(key) + ": " + key + " lists '" + item + "': allowed " + list);
    }
    if (std::find(items.begin(), items.end(), item) != items.end()) {
      throw InputError(config.Origin(key) + ": " + key + " lists '" + item +
                       "' twice: list each item once");
    }
    items.push_back(item);
  }
  if (items.empty())
    throw InputError(config.Origin(key) + ": " + key + " is empty: list at least one item");
  return items;
}

perception::UncertaintyWeights UncertaintyWeightsFrom(const io::Config& c) {
  return {c.GetDouble("perception.c_r"), c.GetDouble("perception.c_phi"),
          c.GetDouble("perception.c_b")};
}

std::shared_ptr<const sim::WorldSpec> BuildWorldSpec(const io::Config& c) {
  auto spec = std::make_shared<sim::WorldSpec>();
  FieldSpec& f = spec->field;
  f.length_m = c.GetDouble("field.length");
  f.width_m = c.GetDouble("field.width");
  f.border_m = c.GetDouble("field.border");
  f.goal_width_m = c.GetDouble("field.goal_width");
  f.goal_height_m = c.GetDouble("field.goal_height");
  f.goal_depth_m = c.GetDouble("field.goal_depth");
  f.post_diameter_m = c.GetDouble("field.post_diameter");
  f.ball_radius_m = c.GetDouble("field.ball_radius");
  f.ball_mass_kg = c.GetDouble("field.ball_mass");
  f.wall_height_m = c.GetDouble("field.wall_height");
  // The constraints between keys, checked here with their origins so that the world never
  // rejects a config (sim::ValidateWorldSpec holds the same rules for code that builds a
  // WorldSpec). "key = value (origin)": a constraint between two keys names where both values came
  // from.
  const auto value = [&](const std::string& key) {
    return key + " = " + c.GetText(key) + " (" + c.Origin(key) + ")";
  };
  if (f.goal_width_m + 2 * f.post_diameter_m >= f.width_m) {
    throw InputError(c.PlaceOf({"field.goal_width", "field.post_diameter", "field.width"}) + ": " +
                     value("field.goal_width") + " plus two posts (" +
                     value("field.post_diameter") + ") does not fit on a goal line of " +
                     value("field.width"));
  }
  if (f.border_m <= f.goal_depth_m) {
    throw InputError(c.PlaceOf({"field.border", "field.goal_depth"}) + ": " +
                     value("field.border") + " must exceed " + value("field.goal_depth") +
                     " (the goals stand on the carpet inside the wall)");
  }
  if (f.goal_depth_m <= f.post_diameter_m) {
    throw InputError(c.PlaceOf({"field.goal_depth", "field.post_diameter"}) + ": " +
                     value("field.goal_depth") + " must exceed " + value("field.post_diameter"));
  }
  sim::PhysicsSpec& p = spec->physics;
  p.physics_hz = c.GetDouble("physics.hz");
  p.solver_iterations = static_cast<int>(c.GetInt("physics.solver_iterations"));
  p.gravity_mps2 = c.GetDouble("physics.gravity");
  p.ground_friction = c.GetDouble("physics.ground_friction");
  p.ball_restitution = c.GetDouble("physics.ball_restitution");
  p.ball_rolling_friction = c.GetDouble("physics.ball_rolling_friction");
  p.ball_spinning_friction = c.GetDouble("physics.ball_spinning_friction");
  p.ball_linear_damping = c.GetDouble("physics.ball_linear_damping");
  const std::string assets = AssetsDirOf(c);
  // A URDF that cannot be read names the key that led to it, and run.assets when the path is
  // relative (a wrong assets folder fails for both robots).
  const auto load = [&](const std::string& key, sim::RobotKind kind) {
    const std::string& urdf = c.GetString(key);
    try {
      return sim::LoadRobotModel(ResolveAsset(assets, urdf), kind);
    } catch (const InputError& e) {
      const bool in_assets = !std::filesystem::path(urdf).is_absolute();
      // An empty run.assets means $HEADSTART_ASSETS when it is set, else the installed assets.
      const char* env = std::getenv("HEADSTART_ASSETS");
      const bool from_env = c.GetString("run.assets").empty() && env != nullptr && *env != '\0';
      const std::string assets_origin = !c.GetString("run.assets").empty() ? c.Origin("run.assets")
                                        : from_env                         ? "$HEADSTART_ASSETS"
                                                                           : "the default";
      std::string place = in_assets ? c.PlaceOf({key, "run.assets"}) : c.Origin(key);
      if (in_assets && place == io::kDefaultOrigin && from_env) place = "$HEADSTART_ASSETS";
      std::string where = place + ": " + key + " = " + io::ShownValue(urdf);
      if (in_assets) {
        where += " in run.assets = " + io::ShownValue(assets) + " (" + assets_origin + ")";
      }
      throw InputError(where + ": " + e.what());
    }
  };
  spec->humanoid = load("humanoid.urdf", sim::RobotKind::kHumanoid);
  spec->robosapien = load("robosapien.urdf", sim::RobotKind::kRoboSapien);
  ApplySensorKeys(c, spec->humanoid);
  ApplySensorKeys(c, spec->robosapien);
  spec->extra_robots = ExtraRobots(c, f);
  return spec;
}

std::string DefaultAssetsDir() {
  if (const char* env = std::getenv("HEADSTART_ASSETS"); env && *env) return env;
  // Installed: PREFIX/bin/headstart finds PREFIX/share/headstart/assets, wherever PREFIX is.
  std::error_code error;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", error);
  if (!error) {
    const std::filesystem::path installed =
        exe.parent_path().parent_path() / "share" / "headstart" / "assets";
    if (std::filesystem::is_directory(installed / "robots", error)) return installed.string();
  }
  return HEADSTART_ASSETS_DIR;
}

std::shared_ptr<const sim::WorldSpec> WorldFor(const JobSpec& job,
                                               const ExperimentSpec& experiment) {
  for (const auto& point : job.sweep_point) {
    if (IsWorldSection(SectionOf(point.first))) return BuildWorldSpec(*job.config);
  }
  return experiment.world;
}

std::string ResolveInputFile(const io::Config& config, const std::string& key) {
  const std::string path = config.GetString(key);
  std::error_code ec;
  if (path.empty() || std::filesystem::path(path).is_absolute() ||
      std::filesystem::exists(path, ec)) {
    return path;
  }
  const std::string in_assets = ResolveAsset(AssetsDirOf(config), path);
  return std::filesystem::exists(in_assets, ec) ? in_assets : path;
}

std::vector<std::string> UsedUrdfFiles(const ExperimentSpec& experiment) {
  std::vector<std::string> files;
  const auto add = [&](const io::Config& c) {
    for (const char* key : {"humanoid.urdf", "robosapien.urdf"}) {
      const std::string path = ResolveAsset(AssetsDirOf(c), c.GetString(key));
      if (std::find(files.begin(), files.end(), path) == files.end()) files.push_back(path);
    }
  };
  add(*experiment.config);
  for (const JobSpec& job : experiment.jobs) add(*job.config);
  return files;
}

namespace {

// The file of expert values `job` reads (TaskKind::expert_file), "" when it reads none.
std::string ExpertFileOf(const JobSpec& job) {
  const TaskKind* kind = FindTaskKind(job.task);
  return kind && kind->expert_file ? kind->expert_file(job) : "";
}

}  // namespace

std::vector<std::string> UsedExpertFiles(const ExperimentSpec& experiment) {
  std::vector<std::string> files;
  for (const JobSpec& job : experiment.jobs) {
    const std::string path = ExpertFileOf(job);
    std::error_code ec;
    if (path.empty() || !std::filesystem::is_regular_file(path, ec)) continue;
    if (std::find(files.begin(), files.end(), path) == files.end()) files.push_back(path);
  }
  return files;
}

std::int64_t ExperimentSpec::total_episodes() const {
  std::int64_t total = 0;
  for (const auto& job : jobs) total += job.episodes;
  return total;
}

const JobSpec* ExperimentSpec::FindJob(const std::string& id) const {
  for (const auto& job : jobs)
    if (job.id == id) return &job;
  return nullptr;
}

std::string JobId(const std::string& task, const std::string& agent,
                  const std::vector<std::pair<std::string, std::string>>& sweep_point,
                  std::int64_t seed_index) {
  std::ostringstream id;
  id << task << "-" << agent;
  for (const auto& [key, value] : sweep_point)
    id << "-" << IdKey(key, sweep_point) << "=" << IdValue(value);
  id << "-s" << (seed_index < 10 ? "0" : "") << seed_index;
  return id.str();
}

std::string StreamKey(const std::string& task, const std::string& agent,
                      const std::vector<std::pair<std::string, std::string>>& sweep_point,
                      std::int64_t seed_index) {
  std::ostringstream key;
  key << task << "-" << agent;
  for (const auto& [name, value] : sweep_point)
    key << "-" << name.substr(name.find('.') + 1) << StreamKeyValue(value);
  key << "-s" << (seed_index < 10 ? "0" : "") << seed_index;
  return key.str();
}

void ExpandTask(ExperimentSpec& spec, const std::string& task,
                const std::vector<std::string>& agents, const std::function<void(JobSpec&)>& fill,
                std::size_t jobs_elsewhere) {
  std::string axes;
  const std::int64_t points = CountSweepPoints(*spec.config, task, axes);
  const std::int64_t per_point = static_cast<std::int64_t>(agents.size()) * spec.seeds;
  const auto existing = static_cast<std::int64_t>(spec.jobs.size() + jobs_elsewhere);
  if (points > (kMaxJobs - existing) / std::max<std::int64_t>(per_point, 1)) {
    const io::Config& c = *spec.config;
    throw InputError(
        "the experiment would hold more jobs than allowed: " + task + " makes " +
        (points > kMaxJobs ? "over " + std::to_string(kMaxJobs) : std::to_string(points)) +
        " sweep points (" + (axes.empty() ? std::string("no [sweep] axis") : axes) + ") x " +
        std::to_string(agents.size()) + " agents x run.seeds = " + c.GetText("run.seeds") + " (" +
        c.Origin("run.seeds") + "), beside " + std::to_string(existing) +
        " jobs of other tasks; allowed at most " + std::to_string(kMaxJobs) +
        " jobs: fewer seeds, agents or sweep values, several runs, or run.sweep_design = "
        "one_at_a_time");
  }
  for (const auto& point : SweepPoints(*spec.config, task)) {
    io::Config point_config = *spec.config;
    for (const auto& [key, value] : point) {
      // Where the list was given, so that a message about one of its values points at it.
      std::string origin = "[sweep] " + key;
      for (const io::SweepAxis& axis : spec.config->sweep()) {
        if (axis.key == key && !axis.origin.empty()) origin = axis.origin;
      }
      point_config = point_config.With(key, value, origin);
    }
    auto shared = std::make_shared<const io::Config>(std::move(point_config));
    for (const std::string& agent : agents) {
      for (std::int64_t s = 0; s < spec.seeds; ++s) {
        JobSpec job;
        job.task = task;
        job.agent = agent;
        job.seed_index = s;
        job.sweep_point = point;
        job.config = shared;
        job.id = JobId(task, agent, point, s);
        fill(job);
        spec.jobs.push_back(std::move(job));
      }
    }
  }
}

namespace {

// Tasks, agents and the world check their parameters without knowing where the values came from:
// name the origin (file:line or --set) of every key such a message mentions.
std::string WithOrigins(const std::string& message, const io::Config& config) {
  std::string origins;
  for (const io::KeySpec& key : ExperimentSchema().keys()) {
    for (auto at = message.find(key.name); at != std::string::npos;
         at = message.find(key.name, at + 1)) {
      const auto end = at + key.name.size();
      const bool whole =
          (at == 0 || !(std::isalnum(static_cast<unsigned char>(message[at - 1])) ||
                        message[at - 1] == '_')) &&
          (end == message.size() ||
           !(std::isalnum(static_cast<unsigned char>(message[end])) || message[end] == '_'));
      if (!whole) continue;
      // A key left at its default is named in the message already, and "default" says nothing of
      // where to look (it was a key mentioned in a hint, such as "x and y must match").
      if (config.Origin(key.name) == io::kDefaultOrigin) break;
      // A message that names the key's origin itself ("file:line: key = ..." or
      // "key = value (file:line)") needs no other.
      if (message.find(config.Origin(key.name) + ": " + key.name) != std::string::npos) break;
      if (message.find(key.name + " = " + config.GetText(key.name) + " (" +
                       config.Origin(key.name) + ")") != std::string::npos) {
        break;
      }
      origins += (origins.empty() ? "" : ", ") + config.Origin(key.name) + " (" + key.name + " = " +
                 config.GetText(key.name).substr(0, 60) + ")";
      break;
    }
  }
  return origins.empty() ? message : origins + ": " + message;
}

// Makes one job of every task, agent and sweep point that needs no other job's results, so that
// every value their constructors reject is reported now, once, before any folder is touched.
void ValidateJobsAtConfigTime(const ExperimentSpec& spec, JobChecks checks) {
  std::set<std::string> seen;
  for (const JobSpec& job : spec.jobs) {
    if (!job.depends_on.empty()) continue;
    if (checks == JobChecks::kSkipMissingExpertFiles) {
      const std::string file = ExpertFileOf(job);
      std::error_code ec;
      if (!file.empty() && !std::filesystem::exists(file, ec)) continue;
    }
    std::string point = job.task + "|" + job.agent;
    for (const auto& [key, value] : job.sweep_point) point += "|" + key + "=" + value;
    if (!seen.insert(point).second) continue;
    try {
      MakeJob(job, spec, {});
    } catch (const InputError& error) {
      throw InputError(WithOrigins(error.what(), *job.config));
    }
  }
}

void ValidateWorldAtConfigTime(const ExperimentSpec& spec) {
  try {
    sim::ValidateWorldSpec(*spec.world);
  } catch (const InputError& error) {
    throw InputError(WithOrigins(error.what(), *spec.config));
  }
}

}  // namespace

ExperimentSpec BuildExperiment(std::shared_ptr<const io::Config> config, JobChecks checks) {
  ExperimentSpec spec;
  const io::Config& c = *config;
  spec.config = config;
  spec.name = c.GetString("run.name");
  if (spec.name.empty() || spec.name.find('/') != std::string::npos) {
    throw InputError(c.Origin("run.name") + ": run.name = '" + spec.name +
                     "' must be a non-empty name without '/'");
  }
  // It names the default output folder, runs/<name>-<UTC time>, which must fit a file name.
  if (spec.name.size() > kMaxRunNameLength) {
    throw InputError(c.Origin("run.name") + ": run.name is " + std::to_string(spec.name.size()) +
                     " characters long; at most " + std::to_string(kMaxRunNameLength) +
                     " (it becomes a folder name, runs/<name>-<UTC time>)");
  }
  spec.seed = static_cast<std::uint64_t>(c.GetInt("run.seed"));
  spec.seeds = c.GetInt("run.seeds");
  spec.threads = static_cast<int>(c.GetInt("run.threads"));
  spec.assets_dir = AssetsDirOf(c);
  spec.world = BuildWorldSpec(c);

  for (const TaskKind& kind : TaskKinds()) kind.expand(spec);
  // An axis of a task the config does not run makes no job: said, since the run is then no sweep
  // over it (a note, not an error: running one task of a config with --set TASK.enabled=false
  // keeps the other tasks' axes).
  for (const io::SweepAxis& axis : c.sweep()) {
    const std::string task = SectionOf(axis.key);
    const bool runs = std::any_of(spec.jobs.begin(), spec.jobs.end(),
                                  [&](const JobSpec& job) { return job.task == task; });
    if (FindTaskKind(task) == nullptr || runs) continue;
    const std::string enabled = task + ".enabled";
    spec.notes.push_back("[sweep] " + axis.key +
                         (axis.origin.empty() ? std::string() : " (" + axis.origin + ")") +
                         " is ignored: the " + task + " task does not run (" + enabled + " = " +
                         c.GetText(enabled) + ", " + c.Origin(enabled) + ")");
  }
  // Each task's grid was checked before it was built; the experiment as a whole is checked too.
  if (static_cast<std::int64_t>(spec.jobs.size()) > kMaxJobs) {
    throw InputError("the experiment makes " + std::to_string(spec.jobs.size()) +
                     " jobs; allowed at most " + std::to_string(kMaxJobs) +
                     ": split it into several runs (a task's [sweep] points, agents or run.seeds)");
  }
  // After the kinds have settled each job's sweep point (an expert drops the keys it ignores).
  for (JobSpec& job : spec.jobs)
    job.stream_key = StreamKey(job.task, job.agent, job.sweep_point, job.seed_index);
  if (spec.jobs.empty()) {
    throw InputError(
        "the config enables no task: set at least one of scripted.enabled, head.enabled, "
        "dribble.enabled, duel.enabled to true");
  }
  ValidateJobsAtConfigTime(spec, checks);
  ValidateWorldAtConfigTime(spec);
  // Ids must be unique for results and checkpoints to find their jobs.
  std::vector<std::string> ids;
  for (const auto& job : spec.jobs) ids.push_back(job.id);
  std::sort(ids.begin(), ids.end());
  const auto dup = std::adjacent_find(ids.begin(), ids.end());
  HEADSTART_DEMAND(dup == ids.end(),
                   "duplicate job id " + (dup == ids.end() ? std::string() : *dup));
  return spec;
}

}  // namespace headstart::farm
