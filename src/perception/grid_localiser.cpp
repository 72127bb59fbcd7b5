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

// Cells below this fraction of the most probable cell are set to 0 after each update: about 7
// sightings against a cell at outlier_weight 0.02, a cell that could not come back anyway.
constexpr double kPruneRatio = 1e-12;

int Modulo(int value, int count) {
  const int m = value % count;
  return m < 0 ? m + count : m;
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
        post_cells_.push_back(
            {range, std::atan2(dy, dx), cell_var / std::max(range * range, 0.01)});
      }
    }
  }
  ResetUniform();
}

void GridLocaliser::ResetUniform() {
  p_.assign(static_cast<std::size_t>(CellCount()), 1.0 / CellCount());
  scratch_.assign(p_.size(), 0.0);
  pending_ = {};
  ActivateAll();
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
  ActivateAll();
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
  const int plane = nx_ * ny_;
  scratch_.assign(p_.size(), 0.0);
  line_.assign(static_cast<std::size_t>(plane), 0.0);
  for (int h = 0; h < nh_; ++h) {
    // Each heading plane moves rigidly by the odometry rotated into that heading. The bilinear
    // shift is separable: along x into line_, then along y and onto the two heading planes, one
    // whole row at a time (rows are contiguous, so the compiler vectorises the inner loops).
    const double sx = (cos_[h] * dx - sin_[h] * dy) / cell;
    const double sy = (sin_[h] * dx + cos_[h] * dy) / cell;
    const int ix = static_cast<int>(std::floor(sx)), iy = static_cast<int>(std::floor(sy));
    const double fx = sx - ix, fy = sy - iy;
    const double* in = &p_[static_cast<std::size_t>(h) * plane];
    std::fill(line_.begin(), line_.end(), 0.0);
    for (int j = 0; j < ny_; ++j) {
      const double* row = in + static_cast<std::ptrdiff_t>(j) * nx_;
      double* out = &line_[static_cast<std::size_t>(j) * nx_];
      // Interior: a gather; cells pushed past a wall pile up on it (the robot cannot leave).
      for (int ti = 0; ti < nx_; ++ti) {
        const int i0 = ti - ix, i1 = ti - ix - 1;  // sources with weights 1 - fx and fx
        double v = 0.0;
        if (i0 >= 0 && i0 < nx_) v += (1.0 - fx) * row[i0];
        if (i1 >= 0 && i1 < nx_) v += fx * row[i1];
        out[ti] = v;
      }
      for (int i = 0; i < nx_; ++i) {
        if (i + ix < 0) out[0] += (1.0 - fx) * row[i];
        if (i + ix + 1 < 0) out[0] += fx * row[i];
        if (i + ix >= nx_) out[nx_ - 1] += (1.0 - fx) * row[i];
        if (i + ix + 1 >= nx_) out[nx_ - 1] += fx * row[i];
      }
    }
    const int planes[2] = {Modulo(h + shift_h, nh_), Modulo(h + shift_h + 1, nh_)};
    const double wh[2] = {1.0 - fh, fh}, wy[2] = {1.0 - fy, fy};
    for (int j = 0; j < ny_; ++j) {
      const double* row = &line_[static_cast<std::size_t>(j) * nx_];
      for (int b = 0; b < 2; ++b) {
        const int tj = std::clamp(j + iy + b, 0, ny_ - 1);  // walls: mass stays on the carpet
        for (int k = 0; k < 2; ++k) {
          const double w = wy[b] * wh[k];
          double* out = &scratch_[static_cast<std::size_t>(planes[k]) * plane +
                                  static_cast<std::size_t>(tj) * nx_];
          for (int i = 0; i < nx_; ++i) out[i] += w * row[i];
        }
      }
    }
  }
  p_.swap(scratch_);
  ActivateAll();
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
  const int plane = nx_ * ny_;
  // The 3-tap kernel [w, 1 - 2w, w]: whole rows (x), whole rows against their neighbours (y) and
  // whole planes against theirs (heading, periodic), so every inner loop runs over contiguous
  // memory. The ends of x and y replicate their value, which keeps the mass on the carpet. The
  // arithmetic per cell is the one of a strided line pass.
  PassesFor(var_xy_cells, passes, w);
  for (int pass = 0; pass < passes; ++pass) {
    for (int h = 0; h < nh_; ++h) {
      double* in = &p_[static_cast<std::size_t>(h) * plane];
      for (int j = 0; j < ny_; ++j) {
        double* row = in + static_cast<std::ptrdiff_t>(j) * nx_;
        double left = row[0];
        for (int i = 0; i < nx_; ++i) {
          const double centre = row[i];
          const double right = i + 1 < nx_ ? row[i + 1] : row[nx_ - 1];
          row[i] = (1.0 - 2.0 * w) * centre + w * (left + right);
          left = centre;
        }
      }
      line_.assign(in, in + plane);
      for (int j = 0; j < ny_; ++j) {
        const double* up = &line_[static_cast<std::size_t>(std::min(j + 1, ny_ - 1)) * nx_];
        const double* down = &line_[static_cast<std::size_t>(std::max(j - 1, 0)) * nx_];
        const double* centre = &line_[static_cast<std::size_t>(j) * nx_];
        double* out = in + static_cast<std::ptrdiff_t>(j) * nx_;
        for (int i = 0; i < nx_; ++i) out[i] = (1.0 - 2.0 * w) * centre[i] + w * (down[i] + up[i]);
      }
    }
  }
  PassesFor(var_heading_bins, passes, w);
  for (int pass = 0; pass < passes; ++pass) {
    scratch_ = p_;
    for (int h = 0; h < nh_; ++h) {
      const double* centre = &scratch_[static_cast<std::size_t>(h) * plane];
      const double* prev = &scratch_[static_cast<std::size_t>(Modulo(h - 1, nh_)) * plane];
      const double* next = &scratch_[static_cast<std::size_t>(Modulo(h + 1, nh_)) * plane];
      double* out = &p_[static_cast<std::size_t>(h) * plane];
      for (int k = 0; k < plane; ++k)
        out[k] = (1.0 - 2.0 * w) * centre[k] + w * (prev[k] + next[k]);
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

  // Only columns (x, y cells) that still hold mass are visited: the rest stay 0 whatever the
  // likelihood. Terms are gathered first and exponentiated in one vectorised Eigen call.
  const int plane = nx_ * ny_;
  terms_.clear();
  targets_.clear();
  for (const int post : candidates) {
    const PostCell* cells = &post_cells_[static_cast<std::size_t>(post) * plane];
    for (const int k : active_) {
      const PostCell& cell = cells[k];
      const double er = z_range - cell.range_m;
      const double range_term = -0.5 * er * er / range_var;
      if (range_term < -40.0) continue;  // exp underflows to nothing worth adding
      const double bv = bearing_var + cell.cell_bearing_var;
      // Expected bearing is atan2(dy, dx) - theta_h; the residual wraps into [-pi, pi).
      const double base = WrapAngle(z_bearing - cell.bearing_rad);
      // Only headings whose residual can pass the cut below are visited: |e| < reach, widened
      // by a bin on each side against rounding.
      const double reach = std::sqrt(2.0 * bv * (40.0 + range_term));
      const int first = static_cast<int>(std::floor((-base - reach) / bin_)) - 1;
      const int last = static_cast<int>(std::ceil((-base + reach) / bin_)) + 1;
      const bool all = last - first + 1 >= nh_;
      for (int step = all ? 0 : first; step <= (all ? nh_ - 1 : last); ++step) {
        const int h = all ? step : Modulo(step, nh_);
        double e = base + h * bin_;
        while (e >= kPi) e -= 2.0 * kPi;
        const double term = range_term - 0.5 * e * e / bv;
        if (term > -40.0) {
          terms_.push_back(term);
          targets_.push_back(h * plane + k);
        }
      }
    }
  }
  Eigen::Map<Eigen::ArrayXd> terms(terms_.data(), static_cast<Eigen::Index>(terms_.size()));
  terms = terms.exp();
  for (const int k : active_) {
    for (int h = 0; h < nh_; ++h) scratch_[static_cast<std::size_t>(h) * plane + k] = 0.0;
  }
  for (std::size_t t = 0; t < terms_.size(); ++t)
    scratch_[static_cast<std::size_t>(targets_[t])] += mixture * terms_[t];
  const double floor = params_.outlier_weight;
  for (const int k : active_) {
    for (int h = 0; h < nh_; ++h) {
      const std::size_t c = static_cast<std::size_t>(h) * plane + k;
      p_[c] *= floor + (1.0 - floor) * scratch_[c];
    }
  }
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
  // Over the columns that held mass (all after a motion update or a reset): the others are 0.
  const int plane = nx_ * ny_;
  double sum = 0.0, peak = 0.0;
  for (const int k : active_) {
    for (int h = 0; h < nh_; ++h) {
      const double v = p_[static_cast<std::size_t>(h) * plane + k];
      sum += v;
      peak = std::max(peak, v);
    }
  }
  if (!(sum > 1e-300) || !std::isfinite(sum)) {
    ResetUniform();
    return false;
  }
  const double scale = 1.0 / sum;
  // Cells below prune_ratio of the most probable one become exactly 0, so that a localised
  // belief is sparse and later updates visit only the columns that still hold mass.
  const double prune = kPruneRatio * peak * scale;
  std::size_t kept = 0;
  for (const int k : active_) {
    bool any = false;
    for (int h = 0; h < nh_; ++h) {
      double& v = p_[static_cast<std::size_t>(h) * plane + k];
      v *= scale;
      if (v < prune) v = 0.0;
      any = any || v > 0.0;
    }
    if (any) active_[kept++] = k;
  }
  active_.resize(kept);
  Changed();
  return true;
}

void GridLocaliser::ActivateAll() {
  active_.resize(static_cast<std::size_t>(nx_) * ny_);
  for (std::size_t k = 0; k < active_.size(); ++k) active_[k] = static_cast<int>(k);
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
  // Moments from marginals in one pass over the grid: the (x, y) marginal, and per heading plane
  // its mass and first moments in x and y; every other sum runs over a plane or the headings.
  const int plane = nx_ * ny_;
  line_.assign(static_cast<std::size_t>(plane), 0.0);
  std::vector<double> mass(nh_, 0.0), sum_x(nh_, 0.0), sum_y(nh_, 0.0);
  for (int h = 0; h < nh_; ++h) {
    const double* in = &p_[static_cast<std::size_t>(h) * plane];
    for (int k = 0; k < plane; ++k) line_[k] += in[k];
    for (int j = 0; j < ny_; ++j) {
      const double* row = in + static_cast<std::ptrdiff_t>(j) * nx_;
      double row_mass = 0.0, row_x = 0.0;
      for (int i = 0; i < nx_; ++i) {
        row_mass += row[i];
        row_x += row[i] * xs_[i];
      }
      mass[h] += row_mass;
      sum_x[h] += row_x;
      sum_y[h] += row_mass * ys_[j];
    }
  }
  double mx = 0.0, my = 0.0, sum_sin = 0.0, sum_cos = 0.0;
  for (int h = 0; h < nh_; ++h) {
    mx += sum_x[h];
    my += sum_y[h];
    sum_sin += mass[h] * sin_[h];
    sum_cos += mass[h] * cos_[h];
  }
  const double mphi = std::atan2(sum_sin, sum_cos);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int j = 0; j < ny_; ++j) {
    const double ey = ys_[j] - my;
    const double* row = &line_[static_cast<std::size_t>(j) * nx_];
    for (int i = 0; i < nx_; ++i) {
      const double ex = xs_[i] - mx;
      cov(0, 0) += row[i] * ex * ex;
      cov(0, 1) += row[i] * ex * ey;
      cov(1, 1) += row[i] * ey * ey;
    }
  }
  for (int h = 0; h < nh_; ++h) {
    const double dphi = AngleDifference(h * bin_, mphi);
    cov(0, 2) += (sum_x[h] - mass[h] * mx) * dphi;
    cov(1, 2) += (sum_y[h] - mass[h] * my) * dphi;
    cov(2, 2) += mass[h] * dphi * dphi;
  }
  cov(1, 0) = cov(0, 1);
  cov(2, 0) = cov(0, 2);
  cov(2, 1) = cov(1, 2);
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
