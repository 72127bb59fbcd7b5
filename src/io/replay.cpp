#include "io/replay.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <boost/archive/iterators/base64_from_binary.hpp>
#include <boost/archive/iterators/transform_width.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "io/file_system.hpp"
#include "io/h5.hpp"

namespace headstart::io {

namespace internal {
extern const char* const kReplayViewerHtml;  // src/io/replay_viewer.html, embedded at build time
}

namespace {

using nlohmann::json;

constexpr const char* kFormat = "headstart-replay";
constexpr std::int64_t kVersion = 1;
constexpr const char* kDataMarker = "/*HEADSTART_REPLAY_DATA*/";

// Millimetres or milliradians as integers: the page's resolution, and a third of the bytes of
// full doubles. Non-finite values become null.
json Milli(double value) {
  if (!std::isfinite(value)) return nullptr;
  return static_cast<std::int64_t>(std::llround(value * 1000.0));
}

// Five significant digits for values that are read, not measured against (rewards, Q, agent
// values).
json Digits(double value) {
  if (!std::isfinite(value)) return nullptr;
  char text[32];
  std::snprintf(text, sizeof(text), "%.5g", value);
  return std::strtod(text, nullptr);
}

std::string Base64(const std::vector<unsigned char>& bytes) {
  using namespace boost::archive::iterators;
  using Encoder =
      base64_from_binary<transform_width<std::vector<unsigned char>::const_iterator, 6, 8>>;
  // Padded to whole 3-byte groups so the encoder never reads past the end; the zero bytes' output
  // is then replaced by the '=' padding base64 asks for.
  std::vector<unsigned char> padded = bytes;
  const std::size_t pad = (3 - bytes.size() % 3) % 3;
  padded.resize(bytes.size() + pad, 0);
  std::string text(Encoder(padded.cbegin()), Encoder(padded.cend()));
  std::fill(text.end() - static_cast<std::ptrdiff_t>(pad), text.end(), '=');
  return text;
}

void Demand(bool condition, const std::string& message) {
  if (!condition) throw InternalError("replay: " + message);
}

void CheckFrames(const std::vector<std::int64_t>& frames, std::size_t n, const std::string& what) {
  for (std::size_t i = 0; i < frames.size(); ++i) {
    Demand(
        frames[i] >= 0 && static_cast<std::size_t>(frames[i]) < n,
        what + " frame " + std::to_string(frames[i]) + " is outside 0.." + std::to_string(n - 1));
    Demand(i == 0 || frames[i] >= frames[i - 1], what + " frames are not in order");
  }
}

template <typename T, typename F>
std::vector<std::int64_t> FramesOf(const std::vector<T>& items, F frame) {
  std::vector<std::int64_t> frames;
  frames.reserve(items.size());
  for (const T& item : items) frames.push_back(frame(item));
  return frames;
}

json FieldJson(const FieldSpec& f) {
  return {{"length_m", f.length_m},
          {"width_m", f.width_m},
          {"border_m", f.border_m},
          {"goal_width_m", f.goal_width_m},
          {"goal_height_m", f.goal_height_m},
          {"goal_depth_m", f.goal_depth_m},
          {"post_diameter_m", f.post_diameter_m},
          {"ball_radius_m", f.ball_radius_m}};
}

json FilterJson(const ReplayFilter& filter) {
  json f = json::array(), x = json::array(), y = json::array(), sx = json::array(),
       sy = json::array(), rho = json::array(), phi = json::array(), sphi = json::array(),
       valid = json::array();
  const bool pose = filter.kind == "pose";
  bool any_invalid = false;
  for (const ReplayEstimate& e : filter.samples) {
    // A NaN covariance is not known (a memory without one): null sigmas, no ellipse drawn.
    const auto sigma = [](double variance) {
      return std::isnan(variance) ? variance : std::sqrt(std::max(0.0, variance));
    };
    const double sigma_x = sigma(e.cov_xx), sigma_y = sigma(e.cov_yy);
    const double r =
        sigma_x > 0 && sigma_y > 0 ? std::clamp(e.cov_xy / (sigma_x * sigma_y), -1.0, 1.0) : 0.0;
    f.push_back(e.frame);
    x.push_back(Milli(e.x_m));
    y.push_back(Milli(e.y_m));
    sx.push_back(Milli(sigma_x));
    sy.push_back(Milli(sigma_y));
    rho.push_back(Milli(r));
    valid.push_back(e.valid ? 1 : 0);
    any_invalid = any_invalid || !e.valid;
    if (pose) {
      phi.push_back(Milli(e.phi_rad));
      sphi.push_back(Milli(sigma(e.cov_phiphi)));
    }
  }
  json out = {{"name", filter.name}, {"kind", filter.kind}, {"f", f},      {"x_mm", x},
              {"y_mm", y},           {"sx_mm", sx},         {"sy_mm", sy}, {"rho_milli", rho}};
  if (pose) {
    out["phi_mrad"] = phi;
    out["sphi_mrad"] = sphi;
  }
  if (any_invalid) out["valid"] = valid;
  return out;
}

json GridJson(const ReplayGrid& grid) {
  json p = json::array();
  std::vector<unsigned char> bytes(static_cast<std::size_t>(grid.nx) *
                                   static_cast<std::size_t>(grid.ny));
  for (const auto& belief : grid.belief) {
    float top = 0.0f;
    for (float v : belief) top = std::max(top, v);
    for (std::size_t i = 0; i < bytes.size(); ++i) {
      bytes[i] = top > 0.0f ? static_cast<unsigned char>(std::lround(255.0 * belief[i] / top)) : 0;
    }
    p.push_back(Base64(bytes));
  }
  return {{"x0_m", grid.x0_m},
          {"y0_m", grid.y0_m},
          {"cell_m", grid.cell_m},
          {"nx", grid.nx},
          {"ny", grid.ny},
          {"f", grid.frames},
          {"p", p}};
}

json RobotJson(const ReplayRobot& robot) {
  json out = {{"name", robot.name},
              {"kind", robot.kind},
              {"radius_m", robot.radius_m},
              {"height_m", robot.height_m}};
  if (robot.camera) {
    const ReplayCamera& c = *robot.camera;
    out["camera"] = {{"hfov_rad", c.horizontal_fov_rad}, {"vfov_rad", c.vertical_fov_rad},
                     {"max_range_m", c.max_range_m},     {"height_m", c.height_m},
                     {"forward_m", c.forward_m},         {"pitch_rad", c.pitch_rad}};
  }
  json x = json::array(), y = json::array(), phi = json::array();
  for (const Pose2& p : robot.poses) {
    x.push_back(Milli(p.x));
    y.push_back(Milli(p.y));
    phi.push_back(Milli(p.phi));
  }
  out["pose"] = {{"x_mm", x}, {"y_mm", y}, {"phi_mrad", phi}};
  if (!robot.pan_rad.empty()) {
    json pan = json::array(), tilt = json::array();
    for (double v : robot.pan_rad) pan.push_back(Milli(v));
    for (double v : robot.tilt_rad) tilt.push_back(Milli(v));
    out["head"] = {{"pan_mrad", pan}, {"tilt_mrad", tilt}};
  }
  if (!robot.camera_frames.empty()) {
    json f = json::array(), detections = json::array(), occluded = json::array();
    for (const ReplayCameraFrame& frame : robot.camera_frames) {
      f.push_back(frame.frame);
      json list = json::array();
      for (const ReplayDetection& d : frame.detections) {
        list.push_back({d.object, Milli(d.range_m), Milli(d.bearing_rad),
                        (d.side_known ? 1 : 0) | (d.false_positive ? 2 : 0)});
      }
      detections.push_back(std::move(list));
      occluded.push_back(frame.occluded);
    }
    out["camera_frames"] = {{"f", f}, {"detections", detections}, {"occluded", occluded}};
  }
  json filters = json::array();
  for (const ReplayFilter& filter : robot.filters) filters.push_back(FilterJson(filter));
  out["filters"] = filters;
  if (robot.grid) out["grid"] = GridJson(*robot.grid);
  return out;
}

json DecisionsJson(const ReplayDecisions& d) {
  json out = {{"robot", d.robot},
              {"actions", d.actions},
              {"reward_name", d.reward_name},
              {"f", d.frames},
              {"action", d.action}};
  if (!d.allowed.empty()) {
    json allowed = json::array();
    for (const auto& mask : d.allowed) {
      json row = json::array();
      for (bool a : mask) row.push_back(a ? 1 : 0);
      allowed.push_back(row);
    }
    out["allowed"] = allowed;
  }
  const auto values = [](const std::vector<double>& v) {
    json list = json::array();
    for (double x : v) list.push_back(Digits(x));
    return list;
  };
  if (!d.value_names.empty()) {
    out["value_names"] = d.value_names;
    json rows = json::array();
    for (const auto& row : d.values) rows.push_back(values(row));
    out["values"] = rows;
  }
  if (!d.reward.empty()) out["reward"] = values(d.reward);
  if (!d.q.empty()) {
    json q = json::array();
    for (const auto& row : d.q) q.push_back(values(row));
    out["q"] = q;
  }
  json extras = json::object();
  for (const auto& [name, v] : d.extras) extras[name] = values(v);
  out["extras"] = extras;
  return out;
}

// Writes text through a temporary file in the same folder, fsynced and renamed over `path`.
void WriteTextAtomically(const std::string& path, const std::string& text) {
  WriteFileBytesAtomically(path, text, "replay");
}

// Group names 00, 01, ...: sorted like the indices they stand for.
std::string Index(std::size_t i) {
  std::string text = std::to_string(i);
  return text.size() < 2 ? "0" + text : text;
}

std::vector<double> DoubleColumn(const Table& table, const std::string& name,
                                 const std::string& what) {
  const Column* c = table.Find(name);
  if (!c || !std::holds_alternative<std::vector<double>>(c->values))
    throw InputError(what + ": no float column " + name);
  return std::get<std::vector<double>>(c->values);
}
std::vector<std::int64_t> IntColumn(const Table& table, const std::string& name,
                                    const std::string& what) {
  const Column* c = table.Find(name);
  if (!c || !std::holds_alternative<std::vector<std::int64_t>>(c->values))
    throw InputError(what + ": no integer column " + name);
  return std::get<std::vector<std::int64_t>>(c->values);
}
std::vector<std::string> StringColumn(const Table& table, const std::string& name,
                                      const std::string& what) {
  const Column* c = table.Find(name);
  if (!c || !std::holds_alternative<std::vector<std::string>>(c->values))
    throw InputError(what + ": no text column " + name);
  return std::get<std::vector<std::string>>(c->values);
}

double DoubleAttribute(const H5File& file, const std::string& object, const std::string& name) {
  const AttributeValue v = file.GetAttribute(object, name);
  if (std::holds_alternative<double>(v)) return std::get<double>(v);
  if (std::holds_alternative<std::int64_t>(v))
    return static_cast<double>(std::get<std::int64_t>(v));
  throw InputError(file.path() + ": " + object + " attribute " + name + " is not a number");
}
std::string StringAttribute(const H5File& file, const std::string& object,
                            const std::string& name) {
  const AttributeValue v = file.GetAttribute(object, name);
  if (!std::holds_alternative<std::string>(v))
    throw InputError(file.path() + ": " + object + " attribute " + name + " is not text");
  return std::get<std::string>(v);
}

}  // namespace

void CheckReplay(const Replay& r) {
  const std::size_t n = r.frames();
  Demand(n > 0, "no frames");
  Demand(r.ball.size() == n, "ball positions are not one per frame");
  for (std::size_t i = 0; i < r.robots.size(); ++i) {
    const ReplayRobot& robot = r.robots[i];
    const std::string what = "robot " + std::to_string(i) + " (" + robot.name + ")";
    Demand(robot.poses.size() == n, what + " poses are not one per frame");
    Demand(robot.pan_rad.empty() || (robot.pan_rad.size() == n && robot.tilt_rad.size() == n),
           what + " head angles are not one per frame");
    CheckFrames(FramesOf(robot.camera_frames, [](const ReplayCameraFrame& f) { return f.frame; }),
                n, what + " camera");
    for (const ReplayFilter& filter : robot.filters) {
      Demand(filter.kind == "pose" || filter.kind == "ball" || filter.kind == "goal",
             what + " filter kind " + filter.kind + " is not pose, ball or goal");
      CheckFrames(FramesOf(filter.samples, [](const ReplayEstimate& e) { return e.frame; }), n,
                  what + " " + filter.name);
    }
    if (robot.grid) {
      const ReplayGrid& g = *robot.grid;
      Demand(g.nx > 0 && g.ny > 0 && g.cell_m > 0, what + " grid has no cells");
      Demand(g.belief.size() == g.frames.size(), what + " grid beliefs are not one per grid frame");
      for (const auto& b : g.belief)
        Demand(b.size() == static_cast<std::size_t>(g.nx * g.ny),
               what + " grid belief is not nx * ny");
      CheckFrames(g.frames, n, what + " grid");
    }
  }
  CheckFrames(FramesOf(r.events, [](const ReplayEvent& e) { return e.frame; }), n, "event");
  for (const ReplayEvent& e : r.events) {
    Demand(e.robot >= -1 && e.robot < static_cast<int>(r.robots.size()),
           "event robot out of range");
  }
  for (const ReplayDecisions& d : r.decisions) {
    const std::size_t k = d.frames.size();
    Demand(d.robot >= 0 && d.robot < static_cast<int>(r.robots.size()),
           "decisions' robot out of range");
    Demand(d.action.size() == (d.actions.empty() ? 0 : k), "actions are not one per decision");
    Demand(!d.actions.empty() || !d.value_names.empty(), "decisions have no action names");
    Demand(d.values.size() == (d.value_names.empty() ? 0 : k),
           "action values are not one per decision");
    for (const auto& v : d.values)
      Demand(v.size() == d.value_names.size(), "action values are not one per value name");
    Demand(d.allowed.empty() || d.allowed.size() == k, "allowed masks are not one per decision");
    Demand(d.reward.empty() || d.reward.size() == k, "rewards are not one per decision");
    Demand(d.q.empty() || d.q.size() == k, "Q-values are not one per decision");
    for (const auto& [name, v] : d.extras)
      Demand(v.size() == k, name + " values are not one per decision");
    for (const auto& mask : d.allowed)
      Demand(mask.size() == d.actions.size(), "an allowed mask is not one flag per action");
    for (const auto& q : d.q)
      Demand(q.size() == d.actions.size(), "Q-values are not one per action");
    for (int a : d.action)
      Demand(a >= 0 && a < static_cast<int>(d.actions.size()), "an action index is out of range");
    CheckFrames(d.frames, n, "decision");
  }
}

std::string ReplayJson(const Replay& r) {
  CheckReplay(r);
  json time = json::array(), bx = json::array(), by = json::array();
  for (double t : r.time_s) time.push_back(std::round(t * 1e6) / 1e3);  // ms to the microsecond
  for (const Vec2& b : r.ball) {
    bx.push_back(Milli(b.x()));
    by.push_back(Milli(b.y()));
  }
  json meta = json::object(), result = json::object();
  for (const auto& [k, v] : r.meta) meta[k] = v;
  for (const auto& [k, v] : r.result) result[k] = Digits(v);
  json robots = json::array(), events = json::array(), decisions = json::array();
  for (const ReplayRobot& robot : r.robots) robots.push_back(RobotJson(robot));
  for (const ReplayEvent& e : r.events) {
    json event = {{"f", e.frame}, {"robot", e.robot}, {"kind", e.kind}};
    if (!e.text.empty()) event["text"] = e.text;
    events.push_back(event);
  }
  for (const ReplayDecisions& d : r.decisions) decisions.push_back(DecisionsJson(d));
  const json out = {{"format", kFormat},         {"version", kVersion},
                    {"title", r.title},          {"meta", meta},
                    {"result", result},          {"field", FieldJson(r.field)},
                    {"frame_count", r.frames()}, {"camera_period_s", r.camera_period_s},
                    {"time_ms", time},           {"ball", {{"x_mm", bx}, {"y_mm", by}}},
                    {"robots", robots},          {"events", events},
                    {"decisions", decisions}};
  return out.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string ReplayHtml(const Replay& replay) {
  std::string json_text = ReplayJson(replay);
  // "</" inside a script element would end it; "<\/" is the same two characters to JSON.
  std::string escaped;
  escaped.reserve(json_text.size());
  for (std::size_t i = 0; i < json_text.size(); ++i) {
    escaped += json_text[i];
    if (json_text[i] == '<' && i + 1 < json_text.size() && json_text[i + 1] == '/') escaped += '\\';
  }
  std::string page = internal::kReplayViewerHtml;
  const std::size_t at = page.find(kDataMarker);
  HEADSTART_DEMAND(at != std::string::npos, "the viewer template has no data marker");
  page.replace(at, std::string(kDataMarker).size(), escaped);
  return page;
}

std::string LiveViewerHtml(const std::string& script) {
  HEADSTART_DEMAND(script.find("</") == std::string::npos, "a live page's script holds \"</\"");
  std::string page = internal::kReplayViewerHtml;
  const std::size_t at = page.find(kDataMarker);
  HEADSTART_DEMAND(at != std::string::npos, "the viewer template has no data marker");
  page.replace(at, std::string(kDataMarker).size(), "live");
  const std::size_t end = page.rfind("</body>");
  HEADSTART_DEMAND(end != std::string::npos, "the viewer template has no </body>");
  page.insert(end, "<script>\n" + script + "</script>\n");
  return page;
}

void WriteReplayHtml(const std::string& path, const Replay& replay) {
  WriteTextAtomically(path, ReplayHtml(replay));
}

void WriteReplayH5(const std::string& path, const Replay& r) {
  CheckReplay(r);
  WriteFileAtomically(path, [&](H5File& file) {
    file.SetAttribute("/", "format", std::string(kFormat));
    file.SetAttribute("/", "version", kVersion);
    file.SetAttribute("/", "title", r.title);
    file.SetAttribute("/", "camera_period_s", r.camera_period_s);
    for (const auto& [k, v] : r.meta) file.SetAttribute("/", "meta:" + k, v);
    for (const auto& [k, v] : r.result) file.SetAttribute("/", "result:" + k, v);
    const FieldSpec& f = r.field;
    for (const auto& [k, v] :
         std::vector<std::pair<std::string, double>>{{"length_m", f.length_m},
                                                     {"width_m", f.width_m},
                                                     {"border_m", f.border_m},
                                                     {"goal_width_m", f.goal_width_m},
                                                     {"goal_height_m", f.goal_height_m},
                                                     {"goal_depth_m", f.goal_depth_m},
                                                     {"post_diameter_m", f.post_diameter_m},
                                                     {"ball_radius_m", f.ball_radius_m}}) {
      file.SetAttribute("/", "field:" + k, v);
    }
    const auto n = static_cast<Eigen::Index>(r.frames());
    file.WriteMatrix("/time_s", Eigen::Map<const Eigen::VectorXd>(r.time_s.data(), n));
    Eigen::MatrixXd ball(n, 2);
    for (Eigen::Index i = 0; i < n; ++i)
      ball.row(i) = r.ball[static_cast<std::size_t>(i)].transpose();
    file.WriteMatrix("/ball", ball);
    file.CreateGroup("/robots");
    for (std::size_t k = 0; k < r.robots.size(); ++k) {
      const ReplayRobot& robot = r.robots[k];
      const std::string g = "/robots/" + Index(k);
      file.CreateGroup(g);
      file.SetAttribute(g, "name", robot.name);
      file.SetAttribute(g, "kind", robot.kind);
      file.SetAttribute(g, "radius_m", robot.radius_m);
      file.SetAttribute(g, "height_m", robot.height_m);
      if (robot.camera) {
        const ReplayCamera& c = *robot.camera;
        file.SetAttribute(g, "camera_hfov_rad", c.horizontal_fov_rad);
        file.SetAttribute(g, "camera_vfov_rad", c.vertical_fov_rad);
        file.SetAttribute(g, "camera_max_range_m", c.max_range_m);
        file.SetAttribute(g, "camera_height_m", c.height_m);
        file.SetAttribute(g, "camera_forward_m", c.forward_m);
        file.SetAttribute(g, "camera_pitch_rad", c.pitch_rad);
      }
      Eigen::MatrixXd pose(n, 3);
      for (Eigen::Index i = 0; i < n; ++i) {
        const Pose2& p = robot.poses[static_cast<std::size_t>(i)];
        pose.row(i) << p.x, p.y, p.phi;
      }
      file.WriteMatrix(g + "/pose", pose);
      if (!robot.pan_rad.empty()) {
        Eigen::MatrixXd head(n, 2);
        for (Eigen::Index i = 0; i < n; ++i) {
          head.row(i) << robot.pan_rad[static_cast<std::size_t>(i)],
              robot.tilt_rad[static_cast<std::size_t>(i)];
        }
        file.WriteMatrix(g + "/head", head);
      }
      if (!robot.camera_frames.empty()) {
        std::vector<std::int64_t> frames, det_frame, det_object, det_side, det_fp, occ_frame,
            occ_object;
        std::vector<double> det_range, det_bearing;
        for (std::size_t c = 0; c < robot.camera_frames.size(); ++c) {
          const ReplayCameraFrame& cf = robot.camera_frames[c];
          frames.push_back(cf.frame);
          for (const ReplayDetection& d : cf.detections) {
            det_frame.push_back(static_cast<std::int64_t>(c));
            det_object.push_back(d.object);
            det_range.push_back(d.range_m);
            det_bearing.push_back(d.bearing_rad);
            det_side.push_back(d.side_known ? 1 : 0);
            det_fp.push_back(d.false_positive ? 1 : 0);
          }
          for (int o : cf.occluded) {
            occ_frame.push_back(static_cast<std::int64_t>(c));
            occ_object.push_back(o);
          }
        }
        file.WriteInts(g + "/camera_frames", frames);
        file.WriteTable(g + "/detections", Table{{{"camera_frame", det_frame},
                                                  {"object", det_object},
                                                  {"range_m", det_range},
                                                  {"bearing_rad", det_bearing},
                                                  {"side_known", det_side},
                                                  {"false_positive", det_fp}}});
        file.WriteTable(g + "/occluded",
                        Table{{{"camera_frame", occ_frame}, {"object", occ_object}}});
      }
      for (std::size_t j = 0; j < robot.filters.size(); ++j) {
        const ReplayFilter& filter = robot.filters[j];
        const std::string object = g + "/filters/" + Index(j);
        std::vector<std::int64_t> frame, valid;
        std::vector<double> x, y, phi, cxx, cxy, cyy, cpp;
        for (const ReplayEstimate& e : filter.samples) {
          frame.push_back(e.frame);
          x.push_back(e.x_m);
          y.push_back(e.y_m);
          phi.push_back(e.phi_rad);
          cxx.push_back(e.cov_xx);
          cxy.push_back(e.cov_xy);
          cyy.push_back(e.cov_yy);
          cpp.push_back(e.cov_phiphi);
          valid.push_back(e.valid ? 1 : 0);
        }
        file.WriteTable(object, Table{{{"frame", frame},
                                       {"x_m", x},
                                       {"y_m", y},
                                       {"phi_rad", phi},
                                       {"cov_xx", cxx},
                                       {"cov_xy", cxy},
                                       {"cov_yy", cyy},
                                       {"cov_phiphi", cpp},
                                       {"valid", valid}}});
        file.SetAttribute(object, "name", filter.name);
        file.SetAttribute(object, "kind", filter.kind);
      }
      if (robot.grid) {
        const ReplayGrid& grid = *robot.grid;
        Eigen::MatrixXd belief(static_cast<Eigen::Index>(grid.belief.size()), grid.nx * grid.ny);
        for (std::size_t s = 0; s < grid.belief.size(); ++s) {
          for (std::size_t c = 0; c < grid.belief[s].size(); ++c) {
            belief(static_cast<Eigen::Index>(s), static_cast<Eigen::Index>(c)) = grid.belief[s][c];
          }
        }
        file.WriteMatrix(g + "/grid", belief);
        file.WriteInts(g + "/grid_frames", grid.frames);
        file.SetAttribute(g + "/grid", "x0_m", grid.x0_m);
        file.SetAttribute(g + "/grid", "y0_m", grid.y0_m);
        file.SetAttribute(g + "/grid", "cell_m", grid.cell_m);
        file.SetAttribute(g + "/grid", "nx", static_cast<std::int64_t>(grid.nx));
        file.SetAttribute(g + "/grid", "ny", static_cast<std::int64_t>(grid.ny));
      }
    }
    {
      std::vector<std::int64_t> frame, robot;
      std::vector<std::string> kind, text;
      for (const ReplayEvent& e : r.events) {
        frame.push_back(e.frame);
        robot.push_back(e.robot);
        kind.push_back(e.kind);
        text.push_back(e.text);
      }
      file.WriteTable("/events",
                      Table{{{"frame", frame}, {"robot", robot}, {"kind", kind}, {"text", text}}});
    }
    file.CreateGroup("/decisions");
    for (std::size_t k = 0; k < r.decisions.size(); ++k) {
      const ReplayDecisions& d = r.decisions[k];
      const std::string g = "/decisions/" + Index(k);
      file.CreateGroup(g);
      file.SetAttribute(g, "robot", static_cast<std::int64_t>(d.robot));
      file.SetAttribute(g, "reward_name", d.reward_name);
      if (!d.actions.empty()) file.WriteStrings(g + "/actions", d.actions);
      Table steps{{{"frame", d.frames}}};
      if (!d.actions.empty())
        steps.columns.push_back(
            {"action", std::vector<std::int64_t>(d.action.begin(), d.action.end())});
      for (std::size_t v = 0; v < d.value_names.size(); ++v) {
        std::vector<double> column;
        for (const auto& row : d.values) column.push_back(row[v]);
        steps.columns.push_back({"value:" + d.value_names[v], column});
      }
      if (!d.reward.empty()) steps.columns.push_back({"reward", d.reward});
      for (const auto& [name, v] : d.extras) steps.columns.push_back({"extra:" + name, v});
      file.WriteTable(g + "/steps", steps);
      const auto rows = static_cast<Eigen::Index>(d.frames.size());
      const auto cols = static_cast<Eigen::Index>(d.actions.size());
      if (!d.allowed.empty()) {
        Eigen::MatrixXd allowed(rows, cols);
        for (Eigen::Index i = 0; i < rows; ++i)
          for (Eigen::Index a = 0; a < cols; ++a)
            allowed(i, a) =
                d.allowed[static_cast<std::size_t>(i)][static_cast<std::size_t>(a)] ? 1.0 : 0.0;
        file.WriteMatrix(g + "/allowed", allowed);
      }
      if (!d.q.empty()) {
        Eigen::MatrixXd q(rows, cols);
        for (Eigen::Index i = 0; i < rows; ++i)
          for (Eigen::Index a = 0; a < cols; ++a)
            q(i, a) = d.q[static_cast<std::size_t>(i)][static_cast<std::size_t>(a)];
        file.WriteMatrix(g + "/q", q);
      }
    }
  });
}

Replay ReadReplayH5(const std::string& path) {
  const H5File file(path, H5File::Mode::kReadOnly);
  const auto what = [&](const std::string& object) { return path + ": " + object; };
  if (!file.Exists("/time_s") || StringAttribute(file, "/", "format") != kFormat) {
    throw InputError(path + ": not a headstart replay (no format attribute \"" + kFormat + "\")");
  }
  const AttributeValue version = file.GetAttribute("/", "version");
  if (!std::holds_alternative<std::int64_t>(version) ||
      std::get<std::int64_t>(version) != kVersion) {
    throw InputError(path + ": replay format version is not " + std::to_string(kVersion));
  }
  Replay r;
  r.title = StringAttribute(file, "/", "title");
  r.camera_period_s = DoubleAttribute(file, "/", "camera_period_s");
  for (const std::string& name : file.AttributeNames("/")) {
    if (name.rfind("meta:", 0) == 0)
      r.meta.emplace_back(name.substr(5), StringAttribute(file, "/", name));
    if (name.rfind("result:", 0) == 0)
      r.result.emplace_back(name.substr(7), DoubleAttribute(file, "/", name));
  }
  FieldSpec& f = r.field;
  for (auto [k, v] :
       std::vector<std::pair<std::string, double*>>{{"length_m", &f.length_m},
                                                    {"width_m", &f.width_m},
                                                    {"border_m", &f.border_m},
                                                    {"goal_width_m", &f.goal_width_m},
                                                    {"goal_height_m", &f.goal_height_m},
                                                    {"goal_depth_m", &f.goal_depth_m},
                                                    {"post_diameter_m", &f.post_diameter_m},
                                                    {"ball_radius_m", &f.ball_radius_m}}) {
    *v = DoubleAttribute(file, "/", "field:" + k);
  }
  const Eigen::MatrixXd time = file.ReadMatrix("/time_s");
  const Eigen::MatrixXd ball = file.ReadMatrix("/ball");
  if (ball.rows() != time.rows() || ball.cols() != 2)
    throw InputError(what("/ball") + ": not one (x, y) per frame");
  for (Eigen::Index i = 0; i < time.rows(); ++i) {
    r.time_s.push_back(time(i, 0));
    r.ball.emplace_back(ball(i, 0), ball(i, 1));
  }
  for (const std::string& name : file.Children("/robots")) {
    const std::string g = "/robots/" + name;
    ReplayRobot robot;
    robot.name = StringAttribute(file, g, "name");
    robot.kind = StringAttribute(file, g, "kind");
    robot.radius_m = DoubleAttribute(file, g, "radius_m");
    robot.height_m = DoubleAttribute(file, g, "height_m");
    const std::vector<std::string> attributes = file.AttributeNames(g);
    if (std::find(attributes.begin(), attributes.end(), "camera_hfov_rad") != attributes.end()) {
      robot.camera = ReplayCamera{DoubleAttribute(file, g, "camera_hfov_rad"),
                                  DoubleAttribute(file, g, "camera_vfov_rad"),
                                  DoubleAttribute(file, g, "camera_max_range_m"),
                                  DoubleAttribute(file, g, "camera_height_m"),
                                  DoubleAttribute(file, g, "camera_forward_m"),
                                  DoubleAttribute(file, g, "camera_pitch_rad")};
    }
    const Eigen::MatrixXd pose = file.ReadMatrix(g + "/pose");
    if (pose.rows() != time.rows() || pose.cols() != 3)
      throw InputError(what(g + "/pose") + ": not one (x, y, phi) per frame");
    for (Eigen::Index i = 0; i < pose.rows(); ++i)
      robot.poses.push_back({pose(i, 0), pose(i, 1), pose(i, 2)});
    if (file.Exists(g + "/head")) {
      const Eigen::MatrixXd head = file.ReadMatrix(g + "/head");
      if (head.rows() != time.rows() || head.cols() != 2)
        throw InputError(what(g + "/head") + ": not one (pan, tilt) per frame");
      for (Eigen::Index i = 0; i < head.rows(); ++i) {
        robot.pan_rad.push_back(head(i, 0));
        robot.tilt_rad.push_back(head(i, 1));
      }
    }
    if (file.Exists(g + "/camera_frames")) {
      for (std::int64_t frame : file.ReadInts(g + "/camera_frames"))
        robot.camera_frames.push_back({frame, {}, {}});
      const Table det = file.ReadTable(g + "/detections");
      const std::string w = what(g + "/detections");
      const auto cf = IntColumn(det, "camera_frame", w), object = IntColumn(det, "object", w);
      const auto side = IntColumn(det, "side_known", w), fp = IntColumn(det, "false_positive", w);
      const auto range = DoubleColumn(det, "range_m", w),
                 bearing = DoubleColumn(det, "bearing_rad", w);
      for (std::size_t i = 0; i < cf.size(); ++i) {
        if (cf[i] < 0 || static_cast<std::size_t>(cf[i]) >= robot.camera_frames.size())
          throw InputError(w + ": camera_frame out of range");
        robot.camera_frames[static_cast<std::size_t>(cf[i])].detections.push_back(
            {static_cast<int>(object[i]), range[i], bearing[i], side[i] != 0, fp[i] != 0});
      }
      const Table occ = file.ReadTable(g + "/occluded");
      const auto ocf = IntColumn(occ, "camera_frame", what(g + "/occluded")),
                 oobj = IntColumn(occ, "object", what(g + "/occluded"));
      for (std::size_t i = 0; i < ocf.size(); ++i) {
        if (ocf[i] < 0 || static_cast<std::size_t>(ocf[i]) >= robot.camera_frames.size())
          throw InputError(what(g + "/occluded") + ": camera_frame out of range");
        robot.camera_frames[static_cast<std::size_t>(ocf[i])].occluded.push_back(
            static_cast<int>(oobj[i]));
      }
    }
    if (file.IsGroup(g + "/filters")) {
      for (const std::string& fname : file.Children(g + "/filters")) {
        const std::string fp = g + "/filters/" + fname, w = what(fp);
        ReplayFilter filter{
            StringAttribute(file, fp, "name"), StringAttribute(file, fp, "kind"), {}};
        const Table t = file.ReadTable(fp);
        const auto frame = IntColumn(t, "frame", w), valid = IntColumn(t, "valid", w);
        const auto x = DoubleColumn(t, "x_m", w), y = DoubleColumn(t, "y_m", w),
                   phi = DoubleColumn(t, "phi_rad", w);
        const auto cxx = DoubleColumn(t, "cov_xx", w), cxy = DoubleColumn(t, "cov_xy", w),
                   cyy = DoubleColumn(t, "cov_yy", w), cpp = DoubleColumn(t, "cov_phiphi", w);
        for (std::size_t i = 0; i < frame.size(); ++i) {
          filter.samples.push_back(
              {frame[i], x[i], y[i], phi[i], cxx[i], cxy[i], cyy[i], cpp[i], valid[i] != 0});
        }
        robot.filters.push_back(std::move(filter));
      }
    }
    if (file.Exists(g + "/grid")) {
      ReplayGrid grid;
      grid.x0_m = DoubleAttribute(file, g + "/grid", "x0_m");
      grid.y0_m = DoubleAttribute(file, g + "/grid", "y0_m");
      grid.cell_m = DoubleAttribute(file, g + "/grid", "cell_m");
      grid.nx = static_cast<int>(DoubleAttribute(file, g + "/grid", "nx"));
      grid.ny = static_cast<int>(DoubleAttribute(file, g + "/grid", "ny"));
      grid.frames = file.ReadInts(g + "/grid_frames");
      const Eigen::MatrixXd belief = file.ReadMatrix(g + "/grid");
      if (belief.rows() != static_cast<Eigen::Index>(grid.frames.size()) ||
          belief.cols() != grid.nx * grid.ny) {
        throw InputError(what(g + "/grid") + ": not one nx * ny belief per grid frame");
      }
      for (Eigen::Index s = 0; s < belief.rows(); ++s) {
        std::vector<float> b(static_cast<std::size_t>(belief.cols()));
        for (Eigen::Index c = 0; c < belief.cols(); ++c)
          b[static_cast<std::size_t>(c)] = static_cast<float>(belief(s, c));
        grid.belief.push_back(std::move(b));
      }
      robot.grid = std::move(grid);
    }
    r.robots.push_back(std::move(robot));
  }
  {
    const Table t = file.ReadTable("/events");
    const auto frame = IntColumn(t, "frame", what("/events")),
               robot = IntColumn(t, "robot", what("/events"));
    const auto kind = StringColumn(t, "kind", what("/events")),
               text = StringColumn(t, "text", what("/events"));
    for (std::size_t i = 0; i < frame.size(); ++i)
      r.events.push_back({frame[i], static_cast<int>(robot[i]), kind[i], text[i]});
  }
  for (const std::string& name : file.Children("/decisions")) {
    const std::string g = "/decisions/" + name, w = what(g + "/steps");
    ReplayDecisions d;
    d.robot = static_cast<int>(DoubleAttribute(file, g, "robot"));
    d.reward_name = StringAttribute(file, g, "reward_name");
    if (file.Exists(g + "/actions")) d.actions = file.ReadStrings(g + "/actions");
    const Table steps = file.ReadTable(g + "/steps");
    d.frames = IntColumn(steps, "frame", w);
    if (!d.actions.empty()) {
      for (std::int64_t a : IntColumn(steps, "action", w)) d.action.push_back(static_cast<int>(a));
    }
    if (steps.Find("reward")) d.reward = DoubleColumn(steps, "reward", w);
    for (const Column& c : steps.columns) {
      if (c.name.rfind("extra:", 0) == 0)
        d.extras.emplace_back(c.name.substr(6), DoubleColumn(steps, c.name, w));
      if (c.name.rfind("value:", 0) == 0) {
        const std::vector<double> column = DoubleColumn(steps, c.name, w);
        if (d.values.empty()) d.values.resize(column.size());
        if (column.size() != d.values.size()) throw InputError(w + ": " + c.name + " is short");
        for (std::size_t i = 0; i < column.size(); ++i) d.values[i].push_back(column[i]);
        d.value_names.push_back(c.name.substr(6));
      }
    }
    const auto matrix_rows = [&](const std::string& object) {
      const Eigen::MatrixXd m = file.ReadMatrix(object);
      if (m.rows() != static_cast<Eigen::Index>(d.frames.size()) ||
          m.cols() != static_cast<Eigen::Index>(d.actions.size())) {
        throw InputError(what(object) + ": not one row per decision and one column per action");
      }
      return m;
    };
    if (file.Exists(g + "/allowed")) {
      const Eigen::MatrixXd m = matrix_rows(g + "/allowed");
      for (Eigen::Index i = 0; i < m.rows(); ++i) {
        std::vector<bool> mask;
        for (Eigen::Index a = 0; a < m.cols(); ++a) mask.push_back(m(i, a) != 0.0);
        d.allowed.push_back(mask);
      }
    }
    if (file.Exists(g + "/q")) {
      const Eigen::MatrixXd m = matrix_rows(g + "/q");
      for (Eigen::Index i = 0; i < m.rows(); ++i) {
        std::vector<double> row;
        for (Eigen::Index a = 0; a < m.cols(); ++a) row.push_back(m(i, a));
        d.q.push_back(row);
      }
    }
    r.decisions.push_back(std::move(d));
  }
  try {
    CheckReplay(r);
  } catch (const InternalError& e) {
    throw InputError(path + ": " + e.what());
  }
  return r;
}

}  // namespace headstart::io
