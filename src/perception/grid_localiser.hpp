#pragma once
// Grid (Markov) localiser over (x, y, theta), as the RoboSapien of the imitative paper uses: a
// histogram over the carpet, shifted and blurred by odometry, multiplied by the likelihood of post
// sightings (a mixture over both posts of a goal when the side is unknown), and normalised. A
// sighting changes only the cells its likelihood reaches, so the cells stay unnormalised between
// full normalisations (every few sightings) and the sums the estimate needs move with them.

#include <memory>
#include <vector>

#include "core/field.hpp"
#include "core/observation.hpp"
#include "perception/estimate.hpp"
#include "perception/landmarks.hpp"
#include "perception/localisation_reward.hpp"
#include "perception/ukf.hpp"

namespace headstart::perception {

/// Grid and noise. The coarse defaults (0.2 m, 16 headings: 37 x 27 x 16 cells on the default
/// carpet) keep one update well under a millisecond; the odometry noise matches PoseFilterParams.
struct GridLocaliserParams {
  double cell_size_m = 0.2;
  int heading_bins = 16;
  double translation_noise_per_m = 0.10;  // m of error per m walked
  double rotation_noise_per_rad = 0.10;   // rad per rad turned
  double rotation_noise_per_m = 0.05;     // rad per m walked
  // Odometry accumulates until it reaches this fraction of a cell (or of a heading bin), so that
  // small steps are not lost to rounding; sightings meanwhile use the not-yet-shifted grid.
  double motion_apply_fraction = 0.5;
  // Likelihood floor relative to a perfect match: robustness against false positives.
  double outlier_weight = 0.02;
  DetectionNoiseFloor noise_floor;
};

/// Throws InputError naming the parameter when a value is out of range.
void ValidateGridLocaliserParams(const GridLocaliserParams& params);

struct GridLocaliserCounters {
  int motion_updates = 0;       // odometry applied to the grid
  int accepted = 0;             // sightings multiplied in
  int ignored_detections = 0;   // ball and robots
  int rejected_non_finite = 0;  // NaN/inf sightings or odometry
  int resets = 0;               // the mass vanished or became non-finite: back to uniform
};

class GridLocaliser {
 public:
  /// A uniform belief over the carpet (field plus border). Throws InputError on bad params.
  explicit GridLocaliser(const FieldSpec& field, GridLocaliserParams params = {});

  /// Accumulates odometry and shifts + blurs the grid once it is large enough.
  void Predict(const Odometry& odometry);
  /// Multiplies in the likelihood of a post sighting; other objects are ignored.
  UpdateStatus Update(const Detection& detection);
  void Update(const CameraFrame& frame);

  /// Unknown pose (kidnapped): uniform belief.
  void ResetUniform();
  /// Known pose up to a Gaussian of the given sigmas (clamped to the cell size and bin width).
  void Reset(const Pose2& pose, double sigma_xy_m, double sigma_phi_rad);

  /// Shannon entropy of the cell probabilities, nats; log(CellCount()) when uniform.
  double Entropy() const;
  /// The centre of the most probable cell, moved by the odometry not yet applied to the grid.
  Pose2 MapPose() const;
  /// Mean (circular in theta, moved by pending odometry) and covariance, including the spread
  /// within one cell.
  PoseEstimate Estimate() const;
  PoseVariances Variances() const;
  /// c_r(s_x^2 + s_y^2) + c_phi s_phi^2 of Estimate().
  double Uncertainty(const UncertaintyWeights& weights) const;
  /// Probability mass of the cell that contains pose (0 outside the grid).
  double CellProbability(const Pose2& pose) const;

  int cells_x() const { return nx_; }
  int cells_y() const { return ny_; }
  int heading_bins() const { return nh_; }
  /// Lower corner of cell (0, 0), field frame.
  double x0_m() const { return x0_; }
  double y0_m() const { return y0_; }
  int CellCount() const { return nx_ * ny_ * nh_; }
  /// The belief, normalised, indexed (heading * cells_y + y) * cells_x + x (odometry not yet
  /// applied aside). A copy: the cells themselves are kept unnormalised between normalisations.
  std::vector<double> probabilities() const;
  const GridLocaliserCounters& counters() const { return counters_; }
  void ClearCounters() { counters_ = {}; }
  const GridLocaliserParams& params() const { return params_; }

 private:
  int Index(int ix, int iy, int ih) const { return (ih * ny_ + iy) * nx_ + ix; }
  bool AllActive() const { return static_cast<int>(active_.size()) == nx_ * ny_; }
  void ApplyMotion();
  bool Normalise();
  // Scales the cells and sets those below prune to 0; then the marginal, per-heading moments,
  // the estimate and the columns that still hold mass.
  void Summarise(double scale, double prune);
  void EstimateFromMoments();
  Pose2 WithPending(const Pose2& pose) const;
  void ActivateAll();

  GridLocaliserParams params_;
  int nx_ = 0, ny_ = 0, nh_ = 0;
  double x0_ = 0.0, y0_ = 0.0;  // lower corner of the grid
  double bin_ = 0.0;            // heading bin width, rad
  // The cells, unnormalised between full normalisations: their sum is total_. scratch_ (the
  // motion update's output) is 0 between motion updates; shifted_ is a plane of working space.
  std::vector<double> p_, scratch_, shifted_;
  double total_ = 1.0;
  int unnormalised_updates_ = 0;
  std::vector<double> line_;  // one plane of working space
  // Per post and (x, y) cell, index post * nx * ny + j * nx + i: what a sighting of that post
  // needs from the cell, so that an update computes no hypot or atan2 (the posts never move).
  struct PostCell {
    double range_m;
    double bearing_rad;       // atan2 of the post in the field frame, from the cell centre
    double cell_bearing_var;  // the cell's extent seen as bearing variance at that range
  };
  // What depends only on the carpet's posts, the cell size and the bin count: shared by every
  // grid of that shape in the process (SharedGeometry), never changed.
  struct Geometry {
    std::vector<Vec2> posts;
    std::vector<double> xs, ys, cos, sin;  // cell centres, m; cos and sin of each heading bin
    Eigen::MatrixXd column_centres;        // per (x, y) column j * nx + i: its centre's x and y, m
    std::vector<PostCell> post_cells;
  };
  static std::shared_ptr<const Geometry> SharedGeometry(const FieldSpec& field, double cell_m,
                                                        int nx, int ny, int nh);
  std::shared_ptr<const Geometry> geometry_;
  std::vector<int> active_;  // columns (j * nx + i) with mass in some heading
  // Sighting update, per (candidate post, column): exponents (then their exp) of the likelihood
  // at the best-matching heading and of the ratios between neighbouring headings.
  std::vector<double> exponents_;
  std::vector<int> sight_columns_, sight_headings_, sight_up_steps_;
  std::vector<double> likelihood_;  // 0 except during a sighting update
  struct HeadingSpan {
    int column, first_heading, count;  // headings first, first + 1, ... (mod heading_bins)
  };
  std::vector<HeadingSpan> spans_;  // the cells it reached
  std::vector<double> run_;         // one span's likelihood, centred on its best heading
  // Summarise(): the (x, y) marginal and per heading plane its mass and first moments.
  std::vector<double> marginal_;
  Eigen::VectorXd plane_mass_;
  Eigen::MatrixXd plane_first_;  // heading x {sum p x, sum p y}
  PoseEstimate estimate_;        // of the grid, before pending odometry
  Pose2 pending_;                // odometry not yet applied, body frame at its start
  GridLocaliserCounters counters_;
};

}  // namespace headstart::perception
