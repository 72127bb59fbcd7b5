#include "perception/grid_localiser.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.hpp"

namespace headstart::perception {
namespace {

void CheckPositive(const char* key, double value) {
  if (std::isfinite(value) && value > 0.0) return;
  std::ostringstream error;
  error << "grid localiser parameter " << key << " must be finite and > 0, got " << value;
  throw InputError(error.str());
}

void CheckNonNegative(const char* key, double value) {
  if (std::isfinite(value) && value >= 0.0) return;
  std::ostringstream error;
  error << "grid localiser parameter " << key << " must be finite and >= 0, got " << value;
  throw InputError(error.str());
}

int Modulo(int value, int count) {
  const int m = value % count;
  return m < 0 ? m + count : m;
}

// One pass of the 3-tap kernel [w, 1 - 2w, w] along a strided line; the ends replicate their
// value, which keeps the mass on the grid (the robot cannot leave the carpet).
void BlurLine(double* line, int count, int stride, double w, bool periodic, double* tmp) {
  for (int i = 0; i < count; ++i) tmp[i] = line[i * stride];
  for (int i = 0; i < count; ++i) {
    const int lo = i - 1, hi = i + 1;
    const double left = lo >= 0 ? tmp[lo] : (periodic ? tmp[count - 1] : tmp[0]);
    const double right = hi < count ? tmp[hi] : (periodic ? tmp[0] : tmp[count - 1]);
    line[i * stride] = (1.0 - 2.0 * w) * tmp[i] + w * (left + right);
  }
}

// Splits a variance (in cells^2) into passes of the 3-tap kernel, each adding 2w <= 0.5.
void PassesFor(double variance, int& passes, double& w) {
  passes = std::min(50, static_cast<int>(std::ceil(variance / 0.5)));
  w = passes > 0 ? std::min(0.25, variance / (2.0 * passes)) : 0.0;
}

}  // namespace

void ValidateGridLocaliserParams(const GridLocaliserParams& params) {
  CheckPositive("cell_size_m", params.cell_size_m);
  if (params.heading_bins < 4 || params.heading_bins > 360) {
    std::ostringstream error;
    error << "grid localiser parameter heading_bins must be in [4, 360], got "
          << params.heading_bins;
    throw InputError(error.str());
  }
  CheckNonNegative("translation_noise_per_m", params.translation_noise_per_m);
  CheckNonNegative("rotation_noise_per_rad", params.rotation_noise_per_rad);
  CheckNonNegative("rotation_noise_per_m", params.rotation_noise_per_m);
  CheckPositive("motion_apply_fraction", params.motion_apply_fraction);
  if (!(params.outlier_weight >= 0.0 && params.outlier_weight < 1.0)) {
    std::ostringstream error;
    error << "grid localiser parameter outlier_weight must be in [0, 1), got "
          << params.outlier_weight;
    throw InputError(error.str());
  }
  CheckPositive("noise_floor.range_sigma_m", params.noise_floor.range_sigma_m);
  CheckPositive("noise_floor.bearing_sigma_rad", params.noise_floor.bearing_sigma_rad);
}

GridLocaliser::GridLocaliser(const FieldSpec& field, GridLocaliserParams params)
    : params_((ValidateGridLocaliserParams(params), params)) {
  const double cell = params_.cell_size_m;
  const double extent_x = field.length_m + 2.0 * field.border_m;
  const double extent_y = field.width_m + 2.0 * field.border_m;
  nx_ = std::max(1, static_cast<int>(std::ceil(extent_x / cell - 1e-9)));
  ny_ = std::max(1, static_cast<int>(std::ceil(extent_y / cell - 1e-9)));
  nh_ = params_.heading_bins;
  if (static_cast<double>(nx_) * ny_ * nh_ > 5e7) {
    throw InputError("grid localiser: cell_size_m and heading_bins give more than 5e7 cells");
  }
  x0_ = -0.5 * nx_ * cell;
  y0_ = -0.5 * ny_ * cell;
  bin_ = 2.0 * kPi / nh_;
  for (int i = 0; i < nx_; ++i) xs_.push_back(x0_ + (i + 0.5) * cell);
  for (int j = 0; j < ny_; ++j) ys_.push_back(y0_ + (j + 0.5) * cell);
  for (int h = 0; h < nh_; ++h) {
    cos_.push_back(std::cos(h * bin_));
    sin_.push_back(std::sin(h * bin_));
  }
  for (int post = 0; post < kPostCount; ++post) posts_.push_back(field.PostPosition(post));
  const double cell_var = cell * cell / 6.0;
  post_cells_.reserve(static_cast<std::size_t>(kPostCount) * nx_ * ny_);
  for (const Vec2& landmark : posts_) {
    for (int j = 0; j < ny_; ++j) {
      for (int i = 0; i < nx_; ++i) {
        const double dx = landmark.x() - xs_[i], dy = landmark.y() - ys_[j];
        const double range = std::hypot(dx, dy);
        post_cells_.push_back({range, std::atan2(dy, dx), cell_var / std::max(range * range, 0.01)});
      }
    }
  }
  ResetUniform();
}

void GridLocaliser::ResetUniform() {
  p_.assign(static_cast<std::size_t>(CellCount()), 1.0 / CellCount());
  pending_ = {};
  Changed();
}

void GridLocaliser::Reset(const Pose2& pose, double sigma_xy_m, double sigma_phi_rad) {
  const double sxy = std::max(sigma_xy_m, 0.5 * params_.cell_size_m);
  const double sphi = std::max(sigma_phi_rad, 0.5 * bin_);
  for (int h = 0; h < nh_; ++h) {
    const double eh = AngleDifference(h * bin_, pose.phi) / sphi;
    for (int j = 0; j < ny_; ++j) {
      const double ey = (ys_[j] - pose.y) / sxy;
      for (int i = 0; i < nx_; ++i) {
        const double ex = (xs_[i] - pose.x) / sxy;
        p_[Index(i, j, h)] = std::exp(-0.5 * (ex * ex + ey * ey + eh * eh));
      }
    }
  }
  pending_ = {};
  Changed();
  if (!Normalise()) ++counters_.resets;
}

void GridLocaliser::Predict(const Odometry& odometry) {
  if (!std::isfinite(odometry.dx_m) || !std::isfinite(odometry.dy_m) ||
      !std::isfinite(odometry.dphi_rad)) {
    ++counters_.rejected_non_finite;
    return;
  }
  // Compose in the body frame of the first pending reading.
  const double c = std::cos(pending_.phi), s = std::sin(pending_.phi);
  pending_.x += c * odometry.dx_m - s * odometry.dy_m;
  pending_.y += s * odometry.dx_m + c * odometry.dy_m;
  pending_.phi += odometry.dphi_rad;
  const double fraction = params_.motion_apply_fraction;
  if (std::hypot(pending_.x, pending_.y) >= fraction * params_.cell_size_m ||
      std::abs(pending_.phi) >= fraction * bin_) {
    ApplyMotion();
  }
}

void GridLocaliser::ApplyMotion() {
  const double cell = params_.cell_size_m;
  const double dx = pending_.x, dy = pending_.y, dphi = pending_.phi;
  const double turn_bins = dphi / bin_;
  const int shift_h = static_cast<int>(std::floor(turn_bins));
  const double fh = turn_bins - shift_h;
  scratch_.assign(p_.size(), 0.0);
  for (int h = 0; h < nh_; ++h) {
    // Each heading plane moves rigidly by the odometry rotated into that heading; bilinear weights
    // spread the fractional part over the four neighbouring cells and the two heading planes.
    const double sx = (cos_[h] * dx - sin_[h] * dy) / cell;
    const double sy = (sin_[h] * dx + cos_[h] * dy) / cell;
    const int ix = static_cast<int>(std::floor(sx)), iy = static_cast<int>(std::floor(sy));
    const double fx = sx - ix, fy = sy - iy;
    const int h0 = Modulo(h + shift_h, nh_), h1 = Modulo(h + shift_h + 1, nh_);
    const double wx[2] = {1.0 - fx, fx}, wy[2] = {1.0 - fy, fy}, wh[2] = {1.0 - fh, fh};
    const int planes[2] = {h0, h1};
    for (int j = 0; j < ny_; ++j) {
      for (int i = 0; i < nx_; ++i) {
        const double v = p_[Index(i, j, h)];
        if (v == 0.0) continue;
        for (int b = 0; b < 2; ++b) {
          const int tj = std::clamp(j + iy + b, 0, ny_ - 1);  // walls: mass stays on the carpet
          for (int a = 0; a < 2; ++a) {
            const int ti = std::clamp(i + ix + a, 0, nx_ - 1);
            const double w = v * wx[a] * wy[b];
            scratch_[Index(ti, tj, planes[0])] += w * wh[0];
            scratch_[Index(ti, tj, planes[1])] += w * wh[1];
          }
        }
      }
    }
  }
  p_.swap(scratch_);
  const double distance = std::hypot(dx, dy);
  const double sigma_xy = params_.translation_noise_per_m * distance / cell;
  const double sigma_h =
      (params_.rotation_noise_per_rad * std::abs(dphi) + params_.rotation_noise_per_m * distance) /
      bin_;
  Blur(sigma_xy * sigma_xy, sigma_h * sigma_h);
  pending_ = {};
  Changed();
  ++counters_.motion_updates;
  if (!Normalise()) ++counters_.resets;
}

void GridLocaliser::Blur(double var_xy_cells, double var_heading_bins) {
  int passes = 0;
  double w = 0.0;
  std::vector<double> tmp(static_cast<std::size_t>(std::max({nx_, ny_, nh_})));
  PassesFor(var_xy_cells, passes, w);
  for (int pass = 0; pass < passes; ++pass) {
    for (int h = 0; h < nh_; ++h) {
      for (int j = 0; j < ny_; ++j) BlurLine(&p_[Index(0, j, h)], nx_, 1, w, false, tmp.data());
      for (int i = 0; i < nx_; ++i) BlurLine(&p_[Index(i, 0, h)], ny_, nx_, w, false, tmp.data());
    }
  }
  PassesFor(var_heading_bins, passes, w);
  for (int pass = 0; pass < passes; ++pass) {
    for (int j = 0; j < ny_; ++j) {
      for (int i = 0; i < nx_; ++i) {
        BlurLine(&p_[Index(i, j, 0)], nh_, nx_ * ny_, w, true, tmp.data());
      }
    }
  }
}

UpdateStatus GridLocaliser::Update(const Detection& detection) {
  const std::vector<int> candidates = PostCandidates(detection);
  if (candidates.empty()) {
    ++counters_.ignored_detections;
    return UpdateStatus::kIgnored;
  }
  const Eigen::Matrix2d noise = RangeBearingNoise(detection, params_.noise_floor);
  if (!std::isfinite(detection.range_m) || !std::isfinite(detection.bearing_rad) ||
      !noise.allFinite()) {
    ++counters_.rejected_non_finite;
    return UpdateStatus::kRejectedNonFinite;
  }
  // The cell's extent (and up to half a cell of not-yet-applied motion) widens the likelihood, so
  // that a coarse grid does not become overconfident.
  const double cell_var = params_.cell_size_m * params_.cell_size_m / 6.0;
  const double range_var = noise(0, 0) + cell_var;
  const double bearing_var = noise(1, 1) + bin_ * bin_ / 12.0;
  const double z_range = detection.range_m, z_bearing = WrapAngle(detection.bearing_rad);
  const double mixture = 1.0 / static_cast<double>(candidates.size());

  scratch_.assign(p_.size(), 0.0);
  const int plane = nx_ * ny_;
  for (const int post : candidates) {
    const PostCell* cells = &post_cells_[static_cast<std::size_t>(post) * plane];
    for (int k = 0; k < plane; ++k) {
      const PostCell& cell = cells[k];
      const double er = z_range - cell.range_m;
      const double range_term = -0.5 * er * er / range_var;
      if (range_term < -40.0) continue;  // exp underflows to nothing worth adding
      const double bv = bearing_var + cell.cell_bearing_var;
      // Expected bearing is atan2(dy, dx) - theta_h; the residual wraps into [-pi, pi).
      const double base = WrapAngle(z_bearing - cell.bearing_rad);
      // Only headings whose residual can pass the cut below are visited: |e| < reach, widened
      // by a bin on each side against rounding; the cut itself decides exactly as before.
      const double reach = std::sqrt(2.0 * bv * (40.0 + range_term));
      const int first = static_cast<int>(std::floor((-base - reach) / bin_)) - 1;
      const int last = static_cast<int>(std::ceil((-base + reach) / bin_)) + 1;
      const bool all = last - first + 1 >= nh_;
      for (int step = all ? 0 : first; step <= (all ? nh_ - 1 : last); ++step) {
        const int h = all ? step : Modulo(step, nh_);
        double e = base + h * bin_;
        while (e >= kPi) e -= 2.0 * kPi;
        const double term = range_term - 0.5 * e * e / bv;
        if (term > -40.0) scratch_[static_cast<std::size_t>(h) * plane + k] += mixture * std::exp(term);
      }
    }
  }
  const double floor = params_.outlier_weight;
  for (std::size_t k = 0; k < p_.size(); ++k) p_[k] *= floor + (1.0 - floor) * scratch_[k];
  Changed();
  if (!Normalise()) {
    ++counters_.resets;
    return UpdateStatus::kReset;
  }
  ++counters_.accepted;
  return UpdateStatus::kAccepted;
}

void GridLocaliser::Update(const CameraFrame& frame) {
  for (const Detection& detection : frame.detections) Update(detection);
}

bool GridLocaliser::Normalise() {
  double sum = 0.0;
  for (const double v : p_) sum += v;
  if (!(sum > 1e-300) || !std::isfinite(sum)) {
    ResetUniform();
    return false;
  }
  const double scale = 1.0 / sum;
  for (double& v : p_) v *= scale;
  Changed();
  return true;
}

double GridLocaliser::Entropy() const {
  double entropy = 0.0;
  for (const double v : p_) {
    if (v > 0.0) entropy -= v * std::log(v);
  }
  return entropy;
}

Pose2 GridLocaliser::MapPose() const {
  const auto best = std::max_element(p_.begin(), p_.end()) - p_.begin();
  const int i = static_cast<int>(best % nx_);
  const int j = static_cast<int>((best / nx_) % ny_);
  const int h = static_cast<int>(best / (static_cast<std::ptrdiff_t>(nx_) * ny_));
  return WithPending(Pose2{xs_[i], ys_[j], WrapAngle(h * bin_)});
}

Pose2 GridLocaliser::WithPending(const Pose2& pose) const {
  const Vec2 p = pose.ToParent(Vec2(pending_.x, pending_.y));
  return {p.x(), p.y(), WrapAngle(pose.phi + pending_.phi)};
}

PoseEstimate GridLocaliser::Estimate() const {
  if (!estimate_valid_) {
    estimate_ = GridEstimate();
    estimate_valid_ = true;
  }
  return {WithPending(estimate_.mean), estimate_.covariance};
}

PoseEstimate GridLocaliser::GridEstimate() const {
  std::vector<double> px(nx_, 0.0), py(ny_, 0.0), ph(nh_, 0.0);
  double mx = 0.0, my = 0.0, sum_sin = 0.0, sum_cos = 0.0;
  for (int h = 0; h < nh_; ++h) {
    for (int j = 0; j < ny_; ++j) {
      for (int i = 0; i < nx_; ++i) {
        const double v = p_[Index(i, j, h)];
        mx += v * xs_[i];
        my += v * ys_[j];
        ph[h] += v;
      }
    }
    sum_sin += ph[h] * sin_[h];
    sum_cos += ph[h] * cos_[h];
  }
  const double mphi = std::atan2(sum_sin, sum_cos);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int h = 0; h < nh_; ++h) {
    const double dphi = AngleDifference(h * bin_, mphi);
    for (int j = 0; j < ny_; ++j) {
      for (int i = 0; i < nx_; ++i) {
        const double v = p_[Index(i, j, h)];
        if (v == 0.0) continue;
        const Vec3 d(xs_[i] - mx, ys_[j] - my, dphi);
        cov.noalias() += v * d * d.transpose();
      }
    }
  }
  // The spread within one cell: a belief in a single cell still leaves its extent uncertain.
  const double cell = params_.cell_size_m;
  cov += Vec3(cell * cell / 12.0, cell * cell / 12.0, bin_ * bin_ / 12.0).asDiagonal();
  return {Pose2{mx, my, mphi}, cov};
}

PoseVariances GridLocaliser::Variances() const { return VariancesOf(Estimate()); }

double GridLocaliser::Uncertainty(const UncertaintyWeights& weights) const {
  return RobotUncertainty(weights, Variances());
}

double GridLocaliser::CellProbability(const Pose2& pose) const {
  const int i = static_cast<int>(std::floor((pose.x - x0_) / params_.cell_size_m));
  const int j = static_cast<int>(std::floor((pose.y - y0_) / params_.cell_size_m));
  if (i < 0 || i >= nx_ || j < 0 || j >= ny_ || !std::isfinite(pose.phi)) return 0.0;
  const int h = Modulo(static_cast<int>(std::lround(WrapAngle(pose.phi) / bin_)), nh_);
  return p_[Index(i, j, h)];
}

}  // namespace headstart::perception
