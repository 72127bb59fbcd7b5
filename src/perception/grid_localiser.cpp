#include "perception/grid_localiser.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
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
// Sightings between two full normalisations (which also prune); in between, only the cells a
// sighting's likelihood reaches are touched.
constexpr int kUpdatesPerNormalisation = 8;
// With the outlier floor a likelihood term L multiplies its cell by 1 + gain L (see Update). Terms
// with gain L below this are not added: none would change its cell by more than one part in a
// million, far below what the estimate or the hand-off to the UKF can tell.
constexpr double kLargestSkippedChange = 1e-6;
// Without a floor the cells a sighting does not reach become 0, so terms are kept down to this
// (natural log, relative to a perfect match).
constexpr double kLogCutWithoutFloor = -40.0;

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

// The geometry of a carpet, cell size and number of heading bins: what every grid with them
// shares. Built once per process and shape (a lost robot's grid is built every episode, and these
// tables cost as much as hundreds of physics steps).
std::shared_ptr<const GridLocaliser::Geometry> GridLocaliser::SharedGeometry(const FieldSpec& field,
                                                                             double cell, int nx,
                                                                             int ny, int nh) {
  std::vector<double> key = {cell, static_cast<double>(nx), static_cast<double>(ny),
                             static_cast<double>(nh)};
  std::vector<Vec2> posts;
  for (int post = 0; post < kPostCount; ++post) {
    posts.push_back(field.PostPosition(post));
    key.push_back(posts.back().x());
    key.push_back(posts.back().y());
  }
  // Kept while unused too (grids come and go between episodes), up to a few shapes: a sweep over
  // field sizes drops those no grid holds.
  constexpr std::size_t kKeptUnused = 8;
  static std::mutex mutex;
  static std::map<std::vector<double>, std::shared_ptr<const Geometry>> built;
  const std::lock_guard<std::mutex> lock(mutex);
  if (const auto found = built.find(key); found != built.end()) return found->second;
  if (built.size() >= kKeptUnused)
    std::erase_if(built, [](const auto& entry) { return entry.second.use_count() == 1; });
  auto geometry = std::make_shared<Geometry>();
  Geometry& g = *geometry;
  const double x0 = -0.5 * nx * cell, y0 = -0.5 * ny * cell, bin = 2.0 * kPi / nh;
  for (int i = 0; i < nx; ++i) g.xs.push_back(x0 + (i + 0.5) * cell);
  for (int j = 0; j < ny; ++j) g.ys.push_back(y0 + (j + 0.5) * cell);
  for (int h = 0; h < nh; ++h) {
    g.cos.push_back(std::cos(h * bin));
    g.sin.push_back(std::sin(h * bin));
  }
  const int plane = nx * ny;
  g.column_centres.resize(plane, 2);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) g.column_centres.row(j * nx + i) << g.xs[i], g.ys[j];
  }
  g.posts = posts;
  const double cell_var = cell * cell / 6.0;
  g.post_cells.reserve(static_cast<std::size_t>(kPostCount) * plane);
  for (const Vec2& landmark : g.posts) {
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        const double dx = landmark.x() - g.xs[i], dy = landmark.y() - g.ys[j];
        const double range = std::hypot(dx, dy);
        g.post_cells.push_back(
            {range, std::atan2(dy, dx), cell_var / std::max(range * range, 0.01)});
      }
    }
  }
  built[key] = geometry;
  return geometry;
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
  geometry_ = SharedGeometry(field, cell, nx_, ny_, nh_);
  const int plane = nx_ * ny_;
  marginal_.assign(static_cast<std::size_t>(plane), 0.0);
  line_.assign(static_cast<std::size_t>(plane), 0.0);
  plane_mass_.setZero(nh_);
  plane_first_.setZero(nh_, 2);
  ResetUniform();
}

void GridLocaliser::ResetUniform() {
  p_.assign(static_cast<std::size_t>(CellCount()), 1.0 / CellCount());
  // Both are 0 everywhere between updates: only a new grid needs them filled.
  if (likelihood_.size() != p_.size()) likelihood_.assign(p_.size(), 0.0);
  if (scratch_.size() != p_.size()) scratch_.assign(p_.size(), 0.0);
  pending_ = {};
  ActivateAll();
  Summarise(1.0, 0.0);
}

void GridLocaliser::Reset(const Pose2& pose, double sigma_xy_m, double sigma_phi_rad) {
  const double sxy = std::max(sigma_xy_m, 0.5 * params_.cell_size_m);
  const double sphi = std::max(sigma_phi_rad, 0.5 * bin_);
  for (int h = 0; h < nh_; ++h) {
    const double eh = AngleDifference(h * bin_, pose.phi) / sphi;
    for (int j = 0; j < ny_; ++j) {
      const double ey = (geometry_->ys[j] - pose.y) / sxy;
      for (int i = 0; i < nx_; ++i) {
        const double ex = (geometry_->xs[i] - pose.x) / sxy;
        p_[Index(i, j, h)] = std::exp(-0.5 * (ex * ex + ey * ey + eh * eh));
      }
    }
  }
  pending_ = {};
  ActivateAll();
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

namespace {

// Cells lo..hi (inclusive) of a row, or rows lo..hi of the grid; empty while hi < lo.
struct Span {
  int lo, hi;
};

// The smallest span holding both.
Span Union(Span a, Span b) { return {std::min(a.lo, b.lo), std::max(a.hi, b.hi)}; }

// Sets the box rows x columns of a plane of rows of width cells to 0.
void ClearBox(double* plane, int width, Span rows, Span columns) {
  for (int j = rows.lo; j <= rows.hi; ++j) {
    double* row = plane + static_cast<std::ptrdiff_t>(j) * width;
    std::fill(row + columns.lo, row + columns.hi + 1, 0.0);
  }
}

// A 1-D kernel: weights for offsets first, first + 1, ... (cells or heading bins).
struct Kernel {
  int first = 0;
  std::vector<double> weights;
};

// The bilinear split of a shift by `cells` (weights 1 - f at floor(cells) and f above it),
// convolved with the blur's 3-tap passes [w, 1 - 2w, w].
Kernel ShiftAndBlur(double cells, double blur_variance) {
  Kernel kernel;
  kernel.first = static_cast<int>(std::floor(cells));
  const double f = cells - kernel.first;
  kernel.weights = {1.0 - f, f};
  int passes = 0;
  double w = 0.0;
  PassesFor(blur_variance, passes, w);
  for (int pass = 0; pass < passes; ++pass) {
    std::vector<double> wider(kernel.weights.size() + 2, 0.0);
    for (std::size_t t = 0; t < kernel.weights.size(); ++t) {
      wider[t] += w * kernel.weights[t];
      wider[t + 1] += (1.0 - 2.0 * w) * kernel.weights[t];
      wider[t + 2] += w * kernel.weights[t];
    }
    kernel.weights.swap(wider);
    --kernel.first;
  }
  return kernel;
}

// Where the sources [lo, hi] of a row of n cells land under the kernel (the walls clamp).
Span Targets(const Kernel& kernel, Span sources, int n) {
  const int last_tap = kernel.first + static_cast<int>(kernel.weights.size()) - 1;
  return {std::clamp(sources.lo + kernel.first, 0, n - 1),
          std::clamp(sources.hi + last_tap, 0, n - 1)};
}

// out[t] += sum over taps of weight * in[t - offset] along one row of n cells whose sources
// outside [sources.lo, sources.hi] are 0; what a tap pushes past either end piles up on that end
// (the robot cannot leave the carpet). Only out[Targets(kernel, sources, n)] changes.
void ScatterRow(const Kernel& kernel, const double* in, double* out, int n, Span sources) {
  const int s_end = sources.hi + 1;
  for (std::size_t t = 0; t < kernel.weights.size(); ++t) {
    const double w = kernel.weights[t];
    if (w == 0.0) continue;
    const int offset = kernel.first + static_cast<int>(t);
    // Sources [lo, hi) land inside; those below lo pile on 0, those from hi on n - 1.
    const int lo = std::clamp(-offset, 0, n), hi = std::clamp(n - offset, 0, n);
    double* to = out + offset;
    for (int s = std::max(lo, sources.lo); s < std::min(hi, s_end); ++s) to[s] += w * in[s];
    if (sources.lo < lo) {
      double below = 0.0;
      for (int s = sources.lo; s < std::min(lo, s_end); ++s) below += in[s];
      out[0] += w * below;
    }
    if (hi < s_end) {
      double above = 0.0;
      for (int s = std::max(hi, sources.lo); s < s_end; ++s) above += in[s];
      out[n - 1] += w * above;
    }
  }
}

// The same across rows: row first + r of the grid (r < n, taken from in[r]) goes to row
// first + r + offset of `out`, which has `rows` rows of width cells; only the cells `columns`
// of each row are moved (the others are 0).
void ScatterRows(const Kernel& kernel, const double* in, double* out, int first, int n, int rows,
                 int width, Span columns) {
  for (std::size_t t = 0; t < kernel.weights.size(); ++t) {
    const double w = kernel.weights[t];
    if (w == 0.0) continue;
    const int offset = kernel.first + static_cast<int>(t);
    for (int r = 0; r < n; ++r) {
      const double* from = in + static_cast<std::ptrdiff_t>(r) * width;
      double* to =
          out + static_cast<std::ptrdiff_t>(std::clamp(first + r + offset, 0, rows - 1)) * width;
      for (int e = columns.lo; e <= columns.hi; ++e) to[e] += w * from[e];
    }
  }
}

}  // namespace

void GridLocaliser::ApplyMotion() {
  const double cell = params_.cell_size_m;
  const double dx = pending_.x, dy = pending_.y, dphi = pending_.phi;
  const double distance = std::hypot(dx, dy);
  const double sigma_xy = params_.translation_noise_per_m * distance / cell;
  const double sigma_h =
      (params_.rotation_noise_per_rad * std::abs(dphi) + params_.rotation_noise_per_m * distance) /
      bin_;
  // Each heading plane moves rigidly by the odometry rotated into that heading, blurred by the
  // odometry noise. Shift and blur are one separable kernel per axis: x along each row, y over
  // whole rows, heading over whole planes (periodic), so every inner loop is contiguous.
  const Kernel turn = ShiftAndBlur(dphi / bin_, sigma_h * sigma_h);
  const int plane = nx_ * ny_;
  // Only the box of rows and columns that hold mass moves: a localised belief costs its box, not
  // the carpet. Cells outside it are 0, and adding their zeros would change no sum.
  Span rows{ny_, -1}, columns{nx_, -1};
  for (const int k : active_) {
    rows = Union(rows, {k / nx_, k / nx_});
    columns = Union(columns, {k % nx_, k % nx_});
  }
  if (rows.hi < 0) {  // no mass: cannot happen after Normalise, which resets such a grid
    pending_ = {};
    return;
  }
  Span target_rows{ny_, -1}, target_columns{nx_, -1};
  shifted_.assign(static_cast<std::size_t>(plane), 0.0);
  for (int h = 0; h < nh_; ++h) {
    const Kernel along_x =
        ShiftAndBlur((geometry_->cos[h] * dx - geometry_->sin[h] * dy) / cell, sigma_xy * sigma_xy);
    const Kernel along_y =
        ShiftAndBlur((geometry_->sin[h] * dx + geometry_->cos[h] * dy) / cell, sigma_xy * sigma_xy);
    const Span to_rows = Targets(along_y, rows, ny_), to_columns = Targets(along_x, columns, nx_);
    target_rows = Union(target_rows, to_rows);
    target_columns = Union(target_columns, to_columns);
    const double* in = &p_[static_cast<std::size_t>(h) * plane];
    for (int j = rows.lo; j <= rows.hi; ++j) {
      double* row = &line_[static_cast<std::size_t>(j) * nx_];
      std::fill(row + to_columns.lo, row + to_columns.hi + 1, 0.0);
      ScatterRow(along_x, in + static_cast<std::ptrdiff_t>(j) * nx_, row, nx_, columns);
    }
    ScatterRows(along_y, &line_[static_cast<std::size_t>(rows.lo) * nx_], shifted_.data(), rows.lo,
                rows.hi - rows.lo + 1, ny_, nx_, to_columns);
    for (std::size_t t = 0; t < turn.weights.size(); ++t) {
      const double w = turn.weights[t];
      if (w == 0.0) continue;
      double* out =
          &scratch_[static_cast<std::size_t>(Modulo(h + turn.first + static_cast<int>(t), nh_)) *
                    plane];
      for (int j = to_rows.lo; j <= to_rows.hi; ++j) {
        const std::ptrdiff_t row = static_cast<std::ptrdiff_t>(j) * nx_;
        for (int i = to_columns.lo; i <= to_columns.hi; ++i) out[row + i] += w * shifted_[row + i];
      }
    }
    ClearBox(shifted_.data(), nx_, to_rows, to_columns);
  }
  // scratch_ is 0 everywhere between motion updates: clear the old belief's box after the swap.
  p_.swap(scratch_);
  for (int h = 0; h < nh_; ++h) {
    ClearBox(&scratch_[static_cast<std::size_t>(h) * plane], nx_, rows, columns);
  }
  active_.clear();
  for (int j = target_rows.lo; j <= target_rows.hi; ++j) {
    for (int i = target_columns.lo; i <= target_columns.hi; ++i) active_.push_back(j * nx_ + i);
  }
  pending_ = {};
  ++counters_.motion_updates;
  if (!Normalise()) ++counters_.resets;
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
  const double floor = params_.outlier_weight;
  const double gain = floor > 0.0 ? (1.0 - floor) / floor : 0.0;
  const double log_cut = floor > 0.0 ? std::log(kLargestSkippedChange / gain) : kLogCutWithoutFloor;
  const int plane = nx_ * ny_;
  const bool all = AllActive();
  const std::size_t columns = active_.size();

  // The likelihood of a column's headings is separable: exp(range term) times a Gaussian of the
  // bearing residual e_h = wrap(base + h * bin). From the best heading (|e| <= bin / 2) outwards,
  // neighbouring values differ by the factor exp(-(e bin + bin^2 / 2) / var), which itself
  // changes by exp(-bin^2 / var) per step, so a column costs three exps (taken below in three
  // vectorised calls, one per kind) and two products per heading. Only columns that still hold
  // mass are visited: the rest stay 0 whatever the likelihood.
  const std::size_t n_max = candidates.size() * columns;
  exponents_.resize(3 * n_max);
  sight_columns_.resize(n_max);
  sight_headings_.resize(n_max);
  sight_up_steps_.resize(n_max);
  std::size_t n = 0;
  // One (candidate post, column) pair: the exponents of its likelihood, unless its range term
  // is below the cut, when nothing of its headings would be added.
  const auto visit = [&](const PostCell* cells, int k) {
    const PostCell& cell = cells[k];
    const double er = z_range - cell.range_m;
    const double range_term = -0.5 * er * er / range_var;
    if (range_term < log_cut) return;
    const double inverse_var = 1.0 / (bearing_var + cell.cell_bearing_var);
    // Expected bearing is atan2(dy, dx) - theta_h; the residual wraps into [-pi, pi). Both
    // angles are in [-pi, pi], so one turn at most is added or taken.
    double base = z_bearing - cell.bearing_rad;
    if (base >= kPi) base -= 2.0 * kPi;
    if (base < -kPi) base += 2.0 * kPi;
    // The nearest whole number of bins to -base (a positive argument, so truncation rounds).
    const int steps = static_cast<int>(-base / bin_ + 0.5 + nh_) - nh_;
    const double e = base + steps * bin_;  // the best heading's residual, |e| <= bin / 2
    exponents_[n] = range_term - 0.5 * e * e * inverse_var;
    exponents_[n_max + n] = -0.5 * bin_ * bin_ * inverse_var;
    exponents_[2 * n_max + n] = e * bin_ * inverse_var;
    sight_columns_[n] = k;
    sight_headings_[n] = steps < 0 ? steps + nh_ : steps;  // steps is within +-nh / 2
    // Headings above the best one whose residual e + d bin stays below pi: ceil((pi - e) /
    // bin) - 1, the argument positive, so the ceiling is the truncation, plus one if short.
    const double above = (kPi - e) / bin_;
    const int whole = static_cast<int>(above);
    sight_up_steps_[n] = std::clamp(whole + (whole < above ? 1 : 0) - 1, 0, nh_ - 1);
    ++n;
  };
  // A lost robot's belief holds every column, but a sighting's range term passes the cut only
  // on a ring around the post: in each row at most two runs of columns, found from the ring's
  // radii widened by a cell (so that no rounding can drop a column the test above would keep).
  // They are visited in column order, as all columns would be, so the sums are the same.
  const double cell_m = params_.cell_size_m;
  const double band = std::sqrt(-2.0 * log_cut * range_var) + cell_m;
  const double outer = z_range + band, inner = std::max(0.0, z_range - band);
  // The column whose centre is at x, moved by `shift` columns and truncated: with shift -1 no
  // later than the first column a run needs, with +2 no earlier than its last. Clamped before the
  // conversion, so that a far ring cannot overflow the int.
  const auto column_of = [&](double x, double shift) {
    return static_cast<int>(std::clamp(shift + (x - x0_) / cell_m - 0.5, -1.0, double(nx_)));
  };
  for (const int post : candidates) {
    const PostCell* cells = &geometry_->post_cells[static_cast<std::size_t>(post) * plane];
    if (!all) {
      for (std::size_t a = 0; a < columns; ++a) visit(cells, active_[a]);
      continue;
    }
    if (!(outer >= 0.0)) continue;  // no range is that short
    const Vec2& at = geometry_->posts[static_cast<std::size_t>(post)];
    for (int j = 0; j < ny_; ++j) {
      const double dy = at.y() - geometry_->ys[j];
      const double reach_sq = outer * outer - dy * dy;
      if (!(reach_sq >= 0.0)) continue;
      const double reach = std::sqrt(reach_sq);
      const double hole = inner > std::abs(dy) ? std::sqrt(inner * inner - dy * dy) : 0.0;
      // Columns whose centre x has |x - post x| in [hole, reach], one more on either side.
      Span left{std::max(0, column_of(at.x() - reach, -1.0)),
                std::min(nx_ - 1, column_of(at.x() - hole, 2.0))};
      Span right{std::max(0, column_of(at.x() + hole, -1.0)),
                 std::min(nx_ - 1, column_of(at.x() + reach, 2.0))};
      if (left.hi + 1 >= right.lo) {
        left = Union(left, right);
        right = {nx_, -1};
      }
      for (const Span run : {left, right}) {
        for (int i = run.lo; i <= run.hi; ++i) visit(cells, j * nx_ + i);
      }
    }
  }
  for (int part = 0; part < 3; ++part) {
    Eigen::Map<Eigen::ArrayXd> block(&exponents_[static_cast<std::size_t>(part) * n_max],
                                     static_cast<Eigen::Index>(n));
    block = block.exp();
  }
  // Each (candidate post, column) t reaches a run of the column's headings around the best one:
  // put(d, value) gives the likelihood of heading best + d (d = 0, 1, ..., up, then -1, ...,
  // -down, taken mod nh_), and the run is returned as a span.
  const double cut = std::exp(log_cut);
  const auto heading_run = [&](std::size_t t, auto&& put) {
    const double peak = exponents_[t];
    const int best = sight_headings_[t];
    put(0, mixture * peak);
    int up_done = 0, down_done = 0;
    const double half = exponents_[n_max + t];
    // Past half a bin the values are below the cut whenever exp(-bin^2 / 2var) is this small.
    if (half > 1e-70) {
      const double tilt = exponents_[2 * n_max + t], step = half * half;
      const int up = sight_up_steps_[t];
      double value = peak, ratio = half / tilt;
      for (; up_done < up; ++up_done) {
        value *= ratio;
        ratio *= step;
        if (!(value > cut)) break;
        put(up_done + 1, mixture * value);
      }
      value = peak;
      ratio = half * tilt;
      for (; down_done < nh_ - 1 - up; ++down_done) {
        value *= ratio;
        ratio *= step;
        if (!(value > cut)) break;
        put(-down_done - 1, mixture * value);
      }
    }
    return HeadingSpan{sight_columns_[t], Modulo(best - down_done, nh_), 1 + up_done + down_done};
  };
  // With the outlier floor, p (floor + (1 - floor) L) is floor p (1 + gain L), and the constant
  // floor cancels in the normalisation: only the cells the likelihood reaches change, and the
  // sums the estimate needs change with them. A span's cells are one plane apart, wrapping from
  // heading nh - 1 back to 0.
  double added = 0.0;
  double* mass = plane_mass_.data();
  double* first_x = plane_first_.col(0).data();
  double* first_y = plane_first_.col(1).data();
  const std::ptrdiff_t wrap = static_cast<std::ptrdiff_t>(nh_) * plane;
  // take(d, cell) is the likelihood of the span's d-th cell.
  const auto multiply_in = [&](const HeadingSpan& span, auto&& take) {
    const double x = geometry_->column_centres(span.column, 0),
                 y = geometry_->column_centres(span.column, 1);
    double column_added = 0.0;
    double* cell =
        p_.data() + span.column + static_cast<std::ptrdiff_t>(span.first_heading) * plane;
    for (int d = 0, h = span.first_heading; d < span.count; ++d) {
      const double delta = *cell * gain * take(d, cell);
      *cell += delta;
      column_added += delta;
      mass[h] += delta;
      first_x[h] += delta * x;
      first_y[h] += delta * y;
      cell += plane;
      if (++h == nh_) {
        h = 0;
        cell -= wrap;
      }
    }
    marginal_[static_cast<std::size_t>(span.column)] += column_added;
    added += column_added;
  };
  if (floor > 0.0 && candidates.size() == 1) {
    // One post: no cell is reached twice, so a run is multiplied in as soon as it is known, from
    // run_, lowest heading first.
    run_.resize(static_cast<std::size_t>(2 * nh_ + 1));
    double* const at_best = run_.data() + nh_;
    for (std::size_t t = 0; t < n; ++t) {
      if (!(exponents_[t] > cut)) continue;
      const HeadingSpan span =
          heading_run(t, [at_best](int d, double value) { at_best[d] = value; });
      const double* run = at_best - (sight_headings_[t] - span.first_heading + nh_) % nh_;
      multiply_in(span, [run](int d, const double*) { return run[d]; });
    }
  } else {
    // Two candidate posts sum their likelihoods: gathered into likelihood_ (0 everywhere between
    // updates) first, and each column's run of reached headings listed in spans_ (the runs of
    // the two posts may overlap: a cell's second visit finds its likelihood already used and set
    // back to 0).
    double* likelihood = likelihood_.data();
    spans_.clear();
    for (std::size_t t = 0; t < n; ++t) {
      if (!(exponents_[t] > cut)) continue;
      // The column's cells are one plane apart: heading 0 at first, nh - 1 at last. The run is
      // walked from the best heading up, then from it down, as put is called.
      double* const first = likelihood + sight_columns_[t];
      double* const last = first + static_cast<std::ptrdiff_t>(nh_ - 1) * plane;
      double* const at_best = first + static_cast<std::ptrdiff_t>(sight_headings_[t]) * plane;
      double *up = at_best, *down = at_best;
      spans_.push_back(heading_run(t, [&](int d, double value) {
        if (d == 0) {
          *at_best += value;
        } else if (d > 0) {
          up = up == last ? first : up + plane;
          *up += value;
        } else {
          down = down == first ? last : down - plane;
          *down += value;
        }
      }));
    }
    if (floor > 0.0) {
      // The likelihood of a cell is at the cell's own index: used once, then back to 0.
      const auto take = [likelihood, cells = p_.data()](int, const double* cell) {
        double& reached = likelihood[cell - cells];
        const double value = reached;
        reached = 0.0;
        return value;
      };
      for (const HeadingSpan& span : spans_) multiply_in(span, take);
    } else {
      // No floor: cells the likelihood does not reach become 0.
      for (int h = 0; h < nh_; ++h) {
        double* out = &p_[static_cast<std::size_t>(h) * plane];
        const double* in = likelihood + static_cast<std::ptrdiff_t>(h) * plane;
        if (all) {
          for (int k = 0; k < plane; ++k) out[k] *= in[k];
        } else {
          for (const int k : active_) out[k] *= in[k];
        }
      }
      for (const HeadingSpan& span : spans_) {
        for (int d = 0, h = span.first_heading; d < span.count; ++d, h = h + 1 == nh_ ? 0 : h + 1)
          likelihood[span.column + static_cast<std::ptrdiff_t>(h) * plane] = 0.0;
      }
    }
  }
  if (floor > 0.0) {
    // The full normalisation (and pruning) runs every few updates.
    total_ += added;
    if (++unnormalised_updates_ < kUpdatesPerNormalisation && std::isfinite(total_)) {
      EstimateFromMoments();
      ++counters_.accepted;
      return UpdateStatus::kAccepted;
    }
  }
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
  // Over the columns that held mass (all after a reset): the others are 0.
  const int plane = nx_ * ny_;
  double sum = 0.0, peak = 0.0;
  if (AllActive()) {
    for (const double v : p_) {
      sum += v;
      peak = std::max(peak, v);
    }
  } else {
    for (int h = 0; h < nh_; ++h) {
      const double* in = &p_[static_cast<std::size_t>(h) * plane];
      for (const int k : active_) {
        sum += in[k];
        peak = std::max(peak, in[k]);
      }
    }
  }
  if (!(sum > 1e-300) || !std::isfinite(sum)) {
    ResetUniform();
    return false;
  }
  // Cells below prune_ratio of the most probable one become exactly 0, so that a localised
  // belief is sparse and later updates visit only the columns that still hold mass.
  const double scale = 1.0 / sum;
  Summarise(scale, kPruneRatio * peak * scale);
  return true;
}

void GridLocaliser::Summarise(double scale, double prune) {
  // In one pass over the cells that may hold mass: scale, prune, and the moments from
  // marginals: the (x, y) marginal, and per heading plane its mass and first moments in x and
  // y; every other sum of the estimate runs over a plane or the headings.
  const int plane = nx_ * ny_;
  const bool all = AllActive();
  const double* centre_x = geometry_->column_centres.col(0).data();
  const double* centre_y = geometry_->column_centres.col(1).data();
  if (all) {
    std::fill(marginal_.begin(), marginal_.end(), 0.0);
  } else {
    for (const int k : active_) marginal_[static_cast<std::size_t>(k)] = 0.0;
  }
  for (int h = 0; h < nh_; ++h) {
    double* cells = &p_[static_cast<std::size_t>(h) * plane];
    double mass = 0.0, first_x = 0.0, first_y = 0.0;
    const auto visit = [&](int k) {
      const double scaled = cells[k] * scale;
      const double v = scaled < prune ? 0.0 : scaled;
      cells[k] = v;
      marginal_[static_cast<std::size_t>(k)] += v;
      mass += v;
      first_x += v * centre_x[k];
      first_y += v * centre_y[k];
    };
    if (all) {
      for (int k = 0; k < plane; ++k) visit(k);
    } else {
      for (const int k : active_) visit(k);
    }
    plane_mass_[h] = mass;
    plane_first_(h, 0) = first_x;
    plane_first_(h, 1) = first_y;
  }
  std::size_t kept = 0;
  for (const int k : active_) {
    if (marginal_[static_cast<std::size_t>(k)] > 0.0) active_[kept++] = k;
  }
  active_.resize(kept);
  total_ = plane_mass_.sum();
  unnormalised_updates_ = 0;
  EstimateFromMoments();
}

void GridLocaliser::EstimateFromMoments() {
  // The sums are of the unnormalised cells (between full normalisations): divide by their total.
  const double scale = 1.0 / total_;
  const double mx = plane_first_.col(0).sum() * scale, my = plane_first_.col(1).sum() * scale;
  double sum_sin = 0.0, sum_cos = 0.0;
  for (int h = 0; h < nh_; ++h) {
    sum_sin += plane_mass_[h] * geometry_->sin[h];
    sum_cos += plane_mass_[h] * geometry_->cos[h];
  }
  const double mphi = std::atan2(sum_sin, sum_cos);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const int k : active_) {
    const double m = marginal_[static_cast<std::size_t>(k)];
    const double ex = geometry_->column_centres(k, 0) - mx,
                 ey = geometry_->column_centres(k, 1) - my;
    cov(0, 0) += m * ex * ex;
    cov(0, 1) += m * ex * ey;
    cov(1, 1) += m * ey * ey;
  }
  for (int h = 0; h < nh_; ++h) {
    const double dphi = AngleDifference(h * bin_, mphi);
    cov(0, 2) += (plane_first_(h, 0) - plane_mass_[h] * mx) * dphi;
    cov(1, 2) += (plane_first_(h, 1) - plane_mass_[h] * my) * dphi;
    cov(2, 2) += plane_mass_[h] * dphi * dphi;
  }
  cov *= scale;
  cov(1, 0) = cov(0, 1);
  cov(2, 0) = cov(0, 2);
  cov(2, 1) = cov(1, 2);
  // The spread within one cell: a belief in a single cell still leaves its extent uncertain.
  const double cell = params_.cell_size_m;
  cov += Vec3(cell * cell / 12.0, cell * cell / 12.0, bin_ * bin_ / 12.0).asDiagonal();
  estimate_ = {Pose2{mx, my, mphi}, cov};
}

void GridLocaliser::ActivateAll() {
  active_.resize(static_cast<std::size_t>(nx_) * ny_);
  for (std::size_t k = 0; k < active_.size(); ++k) active_[k] = static_cast<int>(k);
}

double GridLocaliser::Entropy() const {
  const double scale = 1.0 / total_;
  double entropy = 0.0;
  for (const double cell : p_) {
    const double v = cell * scale;
    if (v > 0.0) entropy -= v * std::log(v);
  }
  return entropy;
}

Pose2 GridLocaliser::MapPose() const {
  const auto best = std::max_element(p_.begin(), p_.end()) - p_.begin();
  const int i = static_cast<int>(best % nx_);
  const int j = static_cast<int>((best / nx_) % ny_);
  const int h = static_cast<int>(best / (static_cast<std::ptrdiff_t>(nx_) * ny_));
  return WithPending(Pose2{geometry_->xs[i], geometry_->ys[j], WrapAngle(h * bin_)});
}

Pose2 GridLocaliser::WithPending(const Pose2& pose) const {
  const Vec2 p = pose.ToParent(Vec2(pending_.x, pending_.y));
  return {p.x(), p.y(), WrapAngle(pose.phi + pending_.phi)};
}

PoseEstimate GridLocaliser::Estimate() const {
  return {WithPending(estimate_.mean), estimate_.covariance};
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
  return p_[Index(i, j, h)] / total_;
}

std::vector<double> GridLocaliser::probabilities() const {
  std::vector<double> cells(p_);
  const double scale = 1.0 / total_;
  for (double& v : cells) v *= scale;
  return cells;
}

}  // namespace headstart::perception
