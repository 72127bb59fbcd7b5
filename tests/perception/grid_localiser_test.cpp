#include "perception/grid_localiser.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.hpp"
#include "core/random.hpp"

namespace headstart::perception {
namespace {

Detection SeePost(const FieldSpec& field, const Pose2& truth, int post, RandomStream& random,
                  bool side_known = true) {
  const RangeBearing rb = ToRangeBearing(truth, field.PostPosition(post));
  Detection d;
  d.object = static_cast<ObjectId>(post);
  d.range_sigma_m = 0.05 + 0.05 * rb.range;
  d.bearing_sigma_rad = 0.03;
  d.range_m = rb.range + random.Normal(0.0, d.range_sigma_m);
  d.bearing_rad = WrapAngle(rb.bearing + random.Normal(0.0, d.bearing_sigma_rad));
  d.side_known = side_known;
  return d;
}

double PositionError(const Pose2& a, const Pose2& b) { return std::hypot(a.x - b.x, a.y - b.y); }

TEST(GridLocaliser, StartsUniformOverTheCarpetWithCoarseDefaults) {
  const FieldSpec field;
  const GridLocaliser grid(field);
  EXPECT_EQ(grid.cells_x(), 37);  // (6 + 2 x 0.7) / 0.2
  EXPECT_EQ(grid.cells_y(), 27);
  EXPECT_EQ(grid.heading_bins(), 16);
  EXPECT_NEAR(grid.Entropy(), std::log(static_cast<double>(grid.CellCount())), 1e-9);
  const PoseEstimate estimate = grid.Estimate();
  EXPECT_NEAR(estimate.mean.x, 0.0, 1e-9);
  EXPECT_NEAR(estimate.mean.y, 0.0, 1e-9);
  EXPECT_NEAR(estimate.covariance(0, 0), 7.4 * 7.4 / 12.0, 0.01);  // uniform over 7.4 m
}

TEST(GridLocaliser, ConvergesOnPostSightingsAndItsEntropyDrops) {
  const FieldSpec field;
  const Pose2 truth{1.1, -0.7, 2.0};
  for (const bool side_known : {true, false}) {
    GridLocaliser grid(field);
    RandomStream random(31);
    // One sighting may move mass between modes; each of the first full scans of the four posts
    // sharpens the belief, after which it stays on a few cells (noise moves mass between them).
    double entropy = grid.Entropy();
    const double start_entropy = entropy;
    for (int scan = 0; scan < 6; ++scan) {
      for (int post = 0; post < kPostCount; ++post) {
        grid.Update(SeePost(field, truth, post, random, side_known));
      }
      if (scan < 3) {
        EXPECT_LT(grid.Entropy(), entropy) << "scan " << scan << ", side known " << side_known;
      } else {
        EXPECT_LT(grid.Entropy(), 2.0) << "scan " << scan << ", side known " << side_known;
      }
      entropy = grid.Entropy();
    }
    EXPECT_LT(entropy, start_entropy - 5.0);
    EXPECT_LT(PositionError(grid.MapPose(), truth), 0.25) << "side known " << side_known;
    const PoseEstimate estimate = grid.Estimate();
    EXPECT_LT(PositionError(estimate.mean, truth), 0.2);
    EXPECT_LT(std::abs(AngleDifference(estimate.mean.phi, truth.phi)), 0.2);
    EXPECT_LT(estimate.covariance(0, 0), 0.05);
    EXPECT_GT(grid.CellProbability(truth), 0.01);
    EXPECT_EQ(grid.counters().accepted, 24);
  }
}

TEST(GridLocaliser, OdometryShiftsTheBeliefAlongTheHeadingAndTurnsIt) {
  const FieldSpec field;
  GridLocaliser grid(field);
  grid.Reset(Pose2{-1.0, 0.0, kPi / 2}, 0.1, 0.1);
  const double start_entropy = grid.Entropy();
  for (int i = 0; i < 25; ++i) grid.Predict({0.04, 0.0, 0.0});  // 1 m forward, which is +y
  PoseEstimate estimate = grid.Estimate();
  EXPECT_NEAR(estimate.mean.x, -1.0, 0.1);
  EXPECT_NEAR(estimate.mean.y, 1.0, 0.15);
  EXPECT_NEAR(AngleDifference(estimate.mean.phi, kPi / 2), 0.0, 0.1);
  EXPECT_GT(grid.Entropy(), start_entropy);  // motion blurs
  EXPECT_GT(grid.counters().motion_updates, 5);
  for (int i = 0; i < 20; ++i) grid.Predict({0.0, 0.0, -kPi / 40});  // turn right by pi/2
  estimate = grid.Estimate();
  EXPECT_NEAR(AngleDifference(estimate.mean.phi, 0.0), 0.0, 0.15);
  EXPECT_NEAR(estimate.mean.y, 1.0, 0.15);
  EXPECT_LT(PositionError(grid.MapPose(), Pose2{-1.0, 1.0, 0.0}), 0.3);
}

TEST(GridLocaliser, TracksAWalkingRobot) {
  const FieldSpec field;
  GridLocaliser grid(field);
  RandomStream random(12);
  Pose2 truth{-2.0, -1.0, 0.3};
  const Odometry step{0.05, 0.0, 0.02};
  for (int i = 0; i < 80; ++i) {
    const Vec2 p = truth.ToParent(Vec2(step.dx_m, step.dy_m));
    truth = {p.x(), p.y(), WrapAngle(truth.phi + step.dphi_rad)};
    grid.Predict(step);
    if (i % 2 == 0) grid.Update(SeePost(field, truth, (i / 2) % kPostCount, random, i % 3 != 0));
  }
  const PoseEstimate estimate = grid.Estimate();
  EXPECT_LT(PositionError(estimate.mean, truth), 0.3);
  EXPECT_LT(std::abs(AngleDifference(estimate.mean.phi, truth.phi)), 0.25);
}

TEST(GridLocaliser, NanAndNonPostInputsAreCountedAndLeaveTheBeliefAlone) {
  const FieldSpec field;
  GridLocaliser grid(field);
  grid.Reset(Pose2{0.5, 0.5, 0.0}, 0.3, 0.3);
  const double entropy = grid.Entropy();
  Detection d;
  d.object = ObjectId::kPost3;
  d.range_m = NAN;
  EXPECT_EQ(grid.Update(d), UpdateStatus::kRejectedNonFinite);
  d.object = ObjectId::kBall;
  d.range_m = 1.0;
  EXPECT_EQ(grid.Update(d), UpdateStatus::kIgnored);
  grid.Predict({NAN, 0.0, 0.0});
  EXPECT_EQ(grid.counters().rejected_non_finite, 2);
  EXPECT_EQ(grid.counters().ignored_detections, 1);
  EXPECT_DOUBLE_EQ(grid.Entropy(), entropy);
}

TEST(GridLocaliser, AnImpossibleSightingWithoutOutlierFloorResetsToUniform) {
  const FieldSpec field;
  GridLocaliserParams params;
  params.outlier_weight = 0.0;
  GridLocaliser grid(field, params);
  grid.Reset(Pose2{0.0, 0.0, 0.0}, 0.1, 0.1);
  Detection d;
  d.object = ObjectId::kPost1;
  d.range_m = 40.0;  // no cell is 40 m from a post
  d.range_sigma_m = 0.05;
  EXPECT_EQ(grid.Update(d), UpdateStatus::kReset);
  EXPECT_EQ(grid.counters().resets, 1);
  EXPECT_NEAR(grid.Entropy(), std::log(static_cast<double>(grid.CellCount())), 1e-9);
}

TEST(GridLocaliser, UncertaintyFollowsTheEstimate) {
  const FieldSpec field;
  GridLocaliser grid(field);
  grid.Reset(Pose2{1.0, 1.0, 1.0}, 0.3, 0.2);
  const PoseVariances v = grid.Variances();
  const UncertaintyWeights w;
  EXPECT_DOUBLE_EQ(grid.Uncertainty(w), w.c_r * (v.x + v.y) + w.c_phi * v.phi);
  EXPECT_NEAR(std::sqrt(v.x), 0.3, 0.05);
}

TEST(GridLocaliser, InvalidParametersThrowInputError) {
  const FieldSpec field;
  GridLocaliserParams params;
  params.cell_size_m = 0.0;
  EXPECT_THROW(GridLocaliser(field, params), InputError);
  params = {};
  params.heading_bins = 2;
  EXPECT_THROW(GridLocaliser(field, params), InputError);
  params = {};
  params.outlier_weight = 1.0;
  EXPECT_THROW(GridLocaliser(field, params), InputError);
  params = {};
  params.cell_size_m = 0.001;
  EXPECT_THROW(GridLocaliser(field, params), InputError);  // too many cells
}

}  // namespace
}  // namespace headstart::perception

namespace headstart::perception {
namespace {

// The belief as a dense array, read cell by cell through the public interface.
struct DenseGrid {
  int nx, ny, nh;
  double cell, bin, x0, y0;
  std::vector<double> p;
  double& at(int i, int j, int h) { return p[static_cast<std::size_t>((h * ny + j) * nx + i)]; }
};

DenseGrid Read(const GridLocaliser& grid) {
  DenseGrid d{
      grid.cells_x(), grid.cells_y(), grid.heading_bins(), grid.params().cell_size_m, 0, 0, 0, {}};
  d.bin = 2.0 * kPi / d.nh;
  d.x0 = -0.5 * d.nx * d.cell;
  d.y0 = -0.5 * d.ny * d.cell;
  d.p.assign(static_cast<std::size_t>(d.nx) * d.ny * d.nh, 0.0);
  for (int h = 0; h < d.nh; ++h) {
    for (int j = 0; j < d.ny; ++j) {
      for (int i = 0; i < d.nx; ++i) {
        d.at(i, j, h) =
            grid.CellProbability({d.x0 + (i + 0.5) * d.cell, d.y0 + (j + 0.5) * d.cell, h * d.bin});
      }
    }
  }
  return d;
}

TEST(GridLocaliser, EstimateEqualsTheMomentsOfTheCells) {
  const FieldSpec field;
  GridLocaliser grid(field);
  RandomStream random(5);
  const Pose2 truth{-1.3, 0.9, -2.4};
  for (int post = 0; post < kPostCount; ++post)
    grid.Update(SeePost(field, truth, post, random, false));
  DenseGrid d = Read(grid);
  double mx = 0, my = 0, s = 0, c = 0;
  for (int h = 0; h < d.nh; ++h) {
    for (int j = 0; j < d.ny; ++j) {
      for (int i = 0; i < d.nx; ++i) {
        const double v = d.at(i, j, h);
        mx += v * (d.x0 + (i + 0.5) * d.cell);
        my += v * (d.y0 + (j + 0.5) * d.cell);
        s += v * std::sin(h * d.bin);
        c += v * std::cos(h * d.bin);
      }
    }
  }
  const double mphi = std::atan2(s, c);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int h = 0; h < d.nh; ++h) {
    for (int j = 0; j < d.ny; ++j) {
      for (int i = 0; i < d.nx; ++i) {
        const Eigen::Vector3d e(d.x0 + (i + 0.5) * d.cell - mx, d.y0 + (j + 0.5) * d.cell - my,
                                AngleDifference(h * d.bin, mphi));
        cov += d.at(i, j, h) * e * e.transpose();
      }
    }
  }
  cov +=
      Eigen::Vector3d(d.cell * d.cell / 12, d.cell * d.cell / 12, d.bin * d.bin / 12).asDiagonal();
  const PoseEstimate estimate = grid.Estimate();
  EXPECT_NEAR(estimate.mean.x, mx, 1e-12);
  EXPECT_NEAR(estimate.mean.y, my, 1e-12);
  EXPECT_NEAR(estimate.mean.phi, mphi, 1e-12);
  EXPECT_LT((estimate.covariance - cov).cwiseAbs().maxCoeff(), 1e-12);
  // Asked again without a change, the same; after a sighting, the new belief's.
  EXPECT_EQ(grid.Estimate().mean.x, estimate.mean.x);
  grid.Update(SeePost(field, truth, 0, random, true));
  EXPECT_NE(grid.Estimate().covariance(0, 0), estimate.covariance(0, 0));
}

// The largest difference of two beliefs' cells, relative to the expected one's most probable cell.
double WorstCellErrorOverPeak(const DenseGrid& actual, const DenseGrid& expected) {
  double worst = 0.0, peak = 0.0;
  for (std::size_t k = 0; k < actual.p.size(); ++k) {
    worst = std::max(worst, std::abs(actual.p[k] - expected.p[k]));
    peak = std::max(peak, expected.p[k]);
  }
  return worst / peak;
}

// Odometry noise in translation only (none at all by default): the motion tests' parameters.
GridLocaliserParams TranslationNoiseOnly(double per_m = 0.0) {
  GridLocaliserParams params;
  params.translation_noise_per_m = per_m;
  params.rotation_noise_per_rad = 0.0;
  params.rotation_noise_per_m = 0.0;
  return params;
}

class GridMotion : public ::testing::TestWithParam<double> {};

TEST_P(GridMotion, IsTheBilinearShiftOfEveryHeadingPlane) {
  // Without noise the motion update is a pure shift: compare it with the direct scatter of each
  // cell onto its four neighbours and two heading planes, walls keeping the mass. A wide belief
  // moves every cell; a localised one only the box of rows and columns that hold mass.
  const FieldSpec field;
  GridLocaliser grid(field, TranslationNoiseOnly());
  grid.Reset({2.9, -1.1, 0.7}, GetParam(), 0.8);  // near a wall, so the clamping is exercised
  DenseGrid before = Read(grid);
  const Odometry step{0.27, -0.08, 0.31};
  grid.Predict(step);
  ASSERT_EQ(grid.counters().motion_updates, 1);
  DenseGrid expected = before;
  std::fill(expected.p.begin(), expected.p.end(), 0.0);
  const double turn = step.dphi_rad / before.bin;
  const int shift_h = static_cast<int>(std::floor(turn));
  const double fh = turn - shift_h;
  for (int h = 0; h < before.nh; ++h) {
    const double sx =
        (std::cos(h * before.bin) * step.dx_m - std::sin(h * before.bin) * step.dy_m) / before.cell;
    const double sy =
        (std::sin(h * before.bin) * step.dx_m + std::cos(h * before.bin) * step.dy_m) / before.cell;
    const int ix = static_cast<int>(std::floor(sx)), iy = static_cast<int>(std::floor(sy));
    const double fx = sx - ix, fy = sy - iy;
    for (int j = 0; j < before.ny; ++j) {
      for (int i = 0; i < before.nx; ++i) {
        for (int b = 0; b < 2; ++b) {
          for (int a = 0; a < 2; ++a) {
            for (int k = 0; k < 2; ++k) {
              const int ti = std::clamp(i + ix + a, 0, before.nx - 1),
                        tj = std::clamp(j + iy + b, 0, before.ny - 1);
              const int th = ((h + shift_h + k) % before.nh + before.nh) % before.nh;
              expected.at(ti, tj, th) +=
                  before.at(i, j, h) * (a ? fx : 1 - fx) * (b ? fy : 1 - fy) * (k ? fh : 1 - fh);
            }
          }
        }
      }
    }
  }
  // Equal up to rounding and the pruning of cells below 1e-12 of the most probable one.
  EXPECT_LT(WorstCellErrorOverPeak(Read(grid), expected), 1e-11);
}

INSTANTIATE_TEST_SUITE_P(Beliefs, GridMotion, ::testing::Values(0.6, 0.1),
                         [](const auto& test) { return test.param > 0.3 ? "Wide" : "Localised"; });

TEST(GridLocaliser, MotionNoiseAddsItsVarianceToEachPlane) {
  // With translation noise and no turn, each heading plane keeps its mass, its mean moves by the
  // odometry rotated into that heading, and its variance along x and y grows by the bilinear
  // split's f (1 - f) cells^2 plus the configured (translation_noise_per_m * distance)^2.
  const FieldSpec field;
  const GridLocaliserParams params = TranslationNoiseOnly(0.5);
  GridLocaliser grid(field, params);
  grid.Reset({-0.4, 0.3, 1.0}, 0.3, 3.0);  // mid-field, far from the walls; all headings
  const DenseGrid before = Read(grid);
  const Odometry step{0.23, 0.07, 0.0};
  grid.Predict(step);
  ASSERT_EQ(grid.counters().motion_updates, 1);
  const DenseGrid after = Read(grid);
  struct Moments {
    double mass = 0, mx = 0, my = 0, vx = 0, vy = 0;
  };
  const auto plane_moments = [](const DenseGrid& d, int h) {
    Moments m;
    for (int j = 0; j < d.ny; ++j) {
      for (int i = 0; i < d.nx; ++i) {
        const double v = d.p[static_cast<std::size_t>((h * d.ny + j) * d.nx + i)];
        m.mass += v;
        m.mx += v * i;
        m.my += v * j;
      }
    }
    m.mx /= m.mass;
    m.my /= m.mass;
    for (int j = 0; j < d.ny; ++j) {
      for (int i = 0; i < d.nx; ++i) {
        const double v = d.p[static_cast<std::size_t>((h * d.ny + j) * d.nx + i)];
        m.vx += v * (i - m.mx) * (i - m.mx);
        m.vy += v * (j - m.my) * (j - m.my);
      }
    }
    m.vx /= m.mass;
    m.vy /= m.mass;
    return m;
  };
  const double distance = std::hypot(step.dx_m, step.dy_m);
  const double blur = std::pow(params.translation_noise_per_m * distance / before.cell, 2);
  for (int h = 0; h < before.nh; ++h) {
    SCOPED_TRACE(h);
    const Moments a = plane_moments(before, h), b = plane_moments(after, h);
    const double sx =
        (std::cos(h * before.bin) * step.dx_m - std::sin(h * before.bin) * step.dy_m) / before.cell;
    const double sy =
        (std::sin(h * before.bin) * step.dx_m + std::cos(h * before.bin) * step.dy_m) / before.cell;
    const double fx = sx - std::floor(sx), fy = sy - std::floor(sy);
    EXPECT_NEAR(b.mass, a.mass, 1e-12);
    EXPECT_NEAR(b.mx - a.mx, sx, 1e-9);
    EXPECT_NEAR(b.my - a.my, sy, 1e-9);
    EXPECT_NEAR(b.vx - a.vx, fx * (1 - fx) + blur, 1e-9);
    EXPECT_NEAR(b.vy - a.vy, fy * (1 - fy) + blur, 1e-9);
  }
}

// The direct formula's exponent for one cell and one candidate post: -er^2 / 2 var_r - e^2 /
// 2 var_b, both variances widened by the cell's extent (and var_b by the heading bin).
double LogLikelihoodTerm(const FieldSpec& field, const Detection& d, const Eigen::Matrix2d& noise,
                         const DenseGrid& grid, const Pose2& pose, int post) {
  const double cell_var = grid.cell * grid.cell / 6.0;
  const RangeBearing expected = ToRangeBearing(pose, field.PostPosition(post));
  const double range_var = noise(0, 0) + cell_var;
  const double bearing_var = noise(1, 1) + grid.bin * grid.bin / 12.0 +
                             cell_var / std::max(expected.range * expected.range, 0.01);
  const double er = d.range_m - expected.range;
  const double eb = AngleDifference(d.bearing_rad, expected.bearing);
  return -0.5 * er * er / range_var - 0.5 * eb * eb / bearing_var;
}

TEST(GridLocaliser, SightingsMultiplyInTheDirectLikelihood) {
  // The update walks each column's headings with a recurrence and touches only the cells the
  // likelihood reaches, normalising in full every few sightings. It must give the belief of the
  // direct formula: each cell times floor + (1 - floor) * (mixture over the candidate posts of
  // exp(-er^2 / 2 var_r - e^2 / 2 var_b)), normalised, over a run of sightings with the side
  // known and unknown.
  const FieldSpec field;
  const GridLocaliserParams params;
  GridLocaliser grid(field, params);
  DenseGrid reference = Read(grid);
  RandomStream random(23);
  const Pose2 truth{0.8, 1.1, -2.2};
  for (int n = 0; n < 14; ++n) {
    SCOPED_TRACE(n);
    const Detection d = SeePost(field, truth, n % kPostCount, random, n % 3 != 0);
    ASSERT_EQ(grid.Update(d), UpdateStatus::kAccepted);
    const std::vector<int> candidates = PostCandidates(d);
    const Eigen::Matrix2d noise = RangeBearingNoise(d, params.noise_floor);
    double sum = 0.0;
    for (int h = 0; h < reference.nh; ++h) {
      for (int j = 0; j < reference.ny; ++j) {
        for (int i = 0; i < reference.nx; ++i) {
          const Pose2 pose{reference.x0 + (i + 0.5) * reference.cell,
                           reference.y0 + (j + 0.5) * reference.cell, h * reference.bin};
          double likelihood = 0.0;
          for (const int post : candidates) {
            likelihood += std::exp(LogLikelihoodTerm(field, d, noise, reference, pose, post)) /
                          static_cast<double>(candidates.size());
          }
          double& v = reference.at(i, j, h);
          v *= params.outlier_weight + (1.0 - params.outlier_weight) * likelihood;
          sum += v;
        }
      }
    }
    for (double& v : reference.p) v /= sum;
    // Equal up to the skipped terms and the pruning. A skipped term would have changed its cell
    // by less than one part in a million, so after n + 1 sightings a cell is off by less than
    // n + 1 parts in a million of itself, and the normalisation by as much again; cells below
    // 1e-12 of the most probable one are set to 0.
    const DenseGrid actual = Read(grid);
    const double peak = *std::max_element(reference.p.begin(), reference.p.end());
    double worst = 0.0;  // the largest error as a fraction of what is allowed
    for (std::size_t k = 0; k < actual.p.size(); ++k) {
      const double allowed = 2e-6 * (n + 1) * reference.p[k] + 1e-11 * peak;
      worst = std::max(worst, std::abs(actual.p[k] - reference.p[k]) / allowed);
    }
    EXPECT_LT(worst, 1.0);
  }
  EXPECT_LT(PositionError(grid.Estimate().mean, truth), 0.3);
}

// From a uniform belief one sighting changes exactly the cells where some candidate post's
// likelihood term passes the cut: gain L >= 1e-6 with the outlier floor (gain = (1 - floor) /
// floor), L >= exp(-40) without one (there the others become 0). The update finds them on a ring
// of columns around each post, so this is checked at ranges that put the ring's inner edge below
// zero, on the carpet, past its far corner, and at a range of 0.
TEST(GridLocaliser, ASightingReachesEveryCellItsLikelihoodPassesTheCutAndNoOther) {
  const FieldSpec field;
  for (const double floor : {0.02, 0.0}) {
    GridLocaliserParams params;
    params.outlier_weight = floor;
    const double gain = floor > 0.0 ? (1.0 - floor) / floor : 1.0;
    const double log_cut = floor > 0.0 ? std::log(1e-6 / gain) : -40.0;
    for (const double range : {0.0, 0.4, 2.5, 6.0, 9.5, 30.0}) {
      for (const bool side_known : {true, false}) {
        SCOPED_TRACE(::testing::Message()
                     << "floor " << floor << " range " << range << " side " << side_known);
        GridLocaliser grid(field, params);
        Detection d;
        d.object = ObjectId::kPost1;
        d.side_known = side_known;
        d.range_m = range;
        d.bearing_rad = 0.4;
        d.range_sigma_m = 0.05 + 0.1 * range;
        d.bearing_sigma_rad = 0.05;
        grid.Update(d);
        DenseGrid after = Read(grid);
        const double unreached =
            floor > 0.0 ? *std::min_element(after.p.begin(), after.p.end()) : 0.0;
        const Eigen::Matrix2d noise = RangeBearingNoise(d, params.noise_floor);
        // Per cell: the log of its best-matching candidate's term, and of the mixture of terms.
        std::vector<double> log_terms, log_mixtures;
        for (int h = 0; h < after.nh; ++h) {
          for (int j = 0; j < after.ny; ++j) {
            for (int i = 0; i < after.nx; ++i) {
              const Pose2 pose{after.x0 + (i + 0.5) * after.cell, after.y0 + (j + 0.5) * after.cell,
                               h * after.bin};
              double log_term = -1e300, mixture = 0.0;
              const std::vector<int> candidates = PostCandidates(d);
              for (const int post : candidates) {
                const double term = LogLikelihoodTerm(field, d, noise, after, pose, post);
                log_term = std::max(log_term, term);
                mixture += std::exp(term) / static_cast<double>(candidates.size());
              }
              log_terms.push_back(log_term);
              log_mixtures.push_back(std::log(mixture));
            }
          }
        }
        // Without a floor the sighting also normalises, which sets cells below 1e-12 of the
        // most probable one to 0.
        const double best = *std::max_element(log_mixtures.begin(), log_mixtures.end());
        const double log_prune = floor > 0.0 ? -1e300 : best + std::log(1e-12);
        int reached = 0, wrong = 0;
        for (std::size_t k = 0; k < log_terms.size(); ++k) {
          const bool changed =
              floor > 0.0 ? after.p[k] > unreached * (1.0 + 1e-9) : after.p[k] > 0.0;
          reached += changed ? 1 : 0;
          // Clear of the cut (and of the pruning) by a margin, the cell must be on its side.
          const double margin = 0.05;
          const bool in = log_terms[k] > log_cut + margin && log_mixtures[k] > log_prune + margin;
          const bool out = log_terms[k] < log_cut - margin || log_mixtures[k] < log_prune - margin;
          if ((in && !changed) || (out && changed)) ++wrong;
        }
        EXPECT_EQ(wrong, 0) << reached << " cells reached";
        if (range < 8.0) {
          EXPECT_GT(reached, 0);
        }
      }
    }
  }
}

}  // namespace
}  // namespace headstart::perception
