#pragma once
// One episode as a replay: every frame's ground truth (robot poses, head angles, ball), what each
// camera detected and what it could not see, the filters' means and covariances, the grid
// localiser's belief, events, and the decisions with their values. Plain data in SI units; the
// farm fills it from a re-simulated episode, io writes it as a self-contained HTML viewer page or
// as an HDF5 file (both formats in README.md, "Watching an episode").

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/field.hpp"
#include "core/geometry.hpp"

namespace headstart::io {

/// One detection of a camera frame, relative to the robot's body (range on the ground, bearing from
/// the body's forward axis). object: ObjectId's value (0..3 posts, 4 ball, 5 a robot).
struct ReplayDetection {
  int object = 0;
  double range_m = 0.0;
  double bearing_rad = 0.0;
  bool side_known = true;
  bool false_positive = false;
};

struct ReplayCameraFrame {
  std::int64_t frame = 0;  // index into Replay::time_s
  std::vector<ReplayDetection> detections;
  std::vector<int> occluded;  // objects inside the field of view but hidden
};

/// A filter's estimate at one frame: mean and covariance over (x, y[, phi]).
struct ReplayEstimate {
  std::int64_t frame = 0;
  double x_m = 0.0, y_m = 0.0, phi_rad = 0.0;                         // phi only for pose filters
  double cov_xx = 0.0, cov_xy = 0.0, cov_yy = 0.0, cov_phiphi = 0.0;  // m^2, m^2, m^2, rad^2
  // (NaN: the estimate has no covariance, e.g. a memory of sightings)
  bool valid = true;  // false: the filter has no estimate (ball never seen)
};

struct ReplayFilter {
  std::string name;                     // "pose filter", "ball filter", ...
  std::string kind;                     // pose | ball | goal (a remembered goal centre)
  std::vector<ReplayEstimate> samples;  // frames increasing; each holds until the next
};

/// The grid localiser's belief summed over headings: cells [iy * nx + ix], iy = 0 at y0_m.
struct ReplayGrid {
  double x0_m = 0.0, y0_m = 0.0, cell_m = 0.2;
  int nx = 0, ny = 0;
  std::vector<std::int64_t> frames;
  std::vector<std::vector<float>> belief;  // one per frame, probabilities (any scale)
};

struct ReplayCamera {
  double horizontal_fov_rad = 0.0, vertical_fov_rad = 0.0, max_range_m = 0.0;
  double height_m = 0.0;   // optical centre above the carpet
  double forward_m = 0.0;  // ahead of the body's origin
  double pitch_rad = 0.0;  // fixed downward pitch (positive: down), added to the head tilt
};

struct ReplayRobot {
  std::string name;        // e.g. "humanoid"
  std::string kind;        // humanoid | robosapien
  double radius_m = 0.12;  // footprint, for drawing
  double height_m = 0.4;
  std::optional<ReplayCamera> camera;
  std::vector<Pose2> poses;               // one per frame, true pose
  std::vector<double> pan_rad, tilt_rad;  // one per frame, or empty: no head (tilt positive: down)
  std::vector<ReplayCameraFrame> camera_frames;
  std::vector<ReplayFilter> filters;
  std::optional<ReplayGrid> grid;
};

struct ReplayEvent {
  std::int64_t frame = 0;
  int robot = -1;    // index into robots, -1: none (e.g. a goal)
  std::string kind;  // filter_reset | relocalised | lost | goal | ball_out | kidnapped | ...
  std::string text;  // optional label
};

/// The decisions of one controlled robot: at frame[k] it chose action[k] among allowed[k] (or,
/// for continuous actions, the values[k] named by value_names); the reward, Q-values and agent
/// values (novelty, motivation, 1 - lambda, ...) belong to decision k.
struct ReplayDecisions {
  int robot = 0;
  std::vector<std::string> actions;         // discrete actions; empty for continuous ones
  std::vector<std::string> value_names;     // continuous actions, e.g. target_x_m, target_y_m
  std::vector<std::vector<double>> values;  // per decision, one per value name
  std::string reward_name = "R";
  std::vector<std::int64_t> frames;
  std::vector<int> action;
  std::vector<std::vector<bool>> allowed;  // per decision, one flag per action; may be empty
  std::vector<double> reward;              // per decision; may be empty
  std::vector<std::vector<double>> q;      // per decision, one per action; may be empty
  std::vector<std::pair<std::string, std::vector<double>>> extras;  // per decision each
};

struct Replay {
  std::string title;
  std::vector<std::pair<std::string, std::string>> meta;  // run, job, episode, task, agent, ...
  std::vector<std::pair<std::string, double>> result;  // the episode's row: return, decisions, ...
  FieldSpec field;
  double camera_period_s = 1.0 / 30.0;
  std::vector<double> time_s;  // one per frame, since the episode started
  std::vector<Vec2> ball;      // one per frame, true position
  std::vector<ReplayRobot> robots;
  std::vector<ReplayEvent> events;
  std::vector<ReplayDecisions> decisions;

  std::size_t frames() const { return time_s.size(); }
};

/// Throws InternalError when the parts disagree (a robot's poses not one per frame, a sample's
/// frame out of range or not increasing, a decision's values not one per decision).
void CheckReplay(const Replay& replay);

/// The replay as "headstart-replay" JSON (version 1): positions in mm, angles in mrad, as
/// integers; the grid as base64 bytes scaled to each sample's maximum.
std::string ReplayJson(const Replay& replay);

/// The viewer page (inline JS and CSS, no network) with the replay embedded.
std::string ReplayHtml(const Replay& replay);

/// The viewer page in live mode (no data; README "Driving the robot yourself"): `script` runs after
/// the viewer's and calls window.headstartStartViewer with each update.
std::string LiveViewerHtml(const std::string& script);

/// Writes the page or the HDF5 replay through a temporary file renamed over `path`. Throws
/// InputError when the folder is not writable or the disk is full.
void WriteReplayHtml(const std::string& path, const Replay& replay);
void WriteReplayH5(const std::string& path, const Replay& replay);

/// Reads an HDF5 replay back. Throws InputError naming the file and the object when it is not one.
Replay ReadReplayH5(const std::string& path);

}  // namespace headstart::io
