#include "perception/ukf.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>

#include "core/error.hpp"
#include "core/random.hpp"

namespace headstart::perception {
namespace {

// A 2-D constant-velocity target driven by a known acceleration input, seen through a linear sensor
// that mixes position and velocity: the UKF must reproduce the exact Kalman filter here.
struct LinearModel {
  double dt = 0.1;
  MatX transition = MatX::Identity(4, 4);
  MatX input = MatX::Zero(4, 2);
  MatX sensor = MatX::Zero(3, 4);
  MatX process_noise = MatX::Zero(4, 4);
  MatX sensor_noise = MatX::Zero(3, 3);

  LinearModel() {
    transition(0, 2) = transition(1, 3) = dt;
    input(0, 0) = input(1, 1) = 0.5 * dt * dt;
    input(2, 0) = input(3, 1) = dt;
    sensor << 1, 0, 0, 0, 0, 1, 0, 0, 0.3, -0.2, 1.0, 0.5;
    const double q = 0.4;
    process_noise(0, 0) = process_noise(1, 1) = q * dt * dt * dt / 3;
    process_noise(2, 2) = process_noise(3, 3) = q * dt;
    process_noise(0, 2) = process_noise(2, 0) = process_noise(1, 3) = process_noise(3, 1) =
        q * dt * dt / 2;
    sensor_noise.diagonal() << 0.04, 0.09, 0.01;
    sensor_noise(0, 1) = sensor_noise(1, 0) = 0.01;
  }
  ProcessFunction Process() const {
    return [this](const VecX& x, const InputVector& u, double, VecX& next) {
      next = transition * x + input * u;
    };
  }
  MeasurementModel Measurement() const {
    return {3, {}, [this](const VecX& x, VecX& z) { z = sensor * x; }};
  }
};

MatX Diagonal(std::initializer_list<double> values) {
  VecX d(static_cast<Eigen::Index>(values.size()));
  int i = 0;
  for (const double v : values) d[i++] = v;
  return d.asDiagonal();
}

VecX Draw(RandomStream& random, int n, double sigma) {
  VecX v(n);
  for (int i = 0; i < n; ++i) v[i] = random.Normal(0.0, sigma);
  return v;
}

class UkfLinear : public ::testing::TestWithParam<SigmaPointParams> {};

TEST_P(UkfLinear, EqualsTheExactKalmanFilterOnALinearGaussianModel) {
  const LinearModel model;
  VecX x = VecX::Zero(4);
  x << 0.5, -1.0, 0.2, 0.1;
  MatX p = Diagonal({0.3, 0.2, 0.5, 0.4});
  p(0, 2) = p(2, 0) = 0.05;
  UnscentedKalmanFilter ukf(x, p, {}, GetParam());
  const ProcessFunction f = model.Process();
  const MeasurementModel h = model.Measurement();

  RandomStream random(11);
  double worst_mean = 0.0, worst_cov = 0.0;
  for (int step = 0; step < 300; ++step) {
    const VecX u = Draw(random, 2, 1.0);
    ukf.Predict(f, u, model.dt, model.process_noise);
    x = model.transition * x + model.input * u;
    p = model.transition * p * model.transition.transpose() + model.process_noise;
    worst_mean = std::max(worst_mean, (ukf.mean() - x).cwiseAbs().maxCoeff());
    worst_cov = std::max(worst_cov, (ukf.covariance() - p).cwiseAbs().maxCoeff());

    if (step % 3 != 2) {  // not every step, so the filters also predict twice in a row
      const VecX z = model.sensor * x + Draw(random, 3, 0.2);
      ASSERT_EQ(ukf.Update(h, z, model.sensor_noise), UpdateStatus::kAccepted);
      const MatX s = model.sensor * p * model.sensor.transpose() + model.sensor_noise;
      const MatX k = p * model.sensor.transpose() * s.inverse();
      x = x + k * (z - model.sensor * x);
      p = (MatX::Identity(4, 4) - k * model.sensor) * p;
      worst_mean = std::max(worst_mean, (ukf.mean() - x).cwiseAbs().maxCoeff());
      worst_cov = std::max(worst_cov, (ukf.covariance() - p).cwiseAbs().maxCoeff());
    }
  }
  EXPECT_LT(worst_mean, 1e-9);
  EXPECT_LT(worst_cov, 1e-9);
  EXPECT_EQ(ukf.counters().resets, 0);
  EXPECT_EQ(ukf.counters().predictions, 300);
  EXPECT_EQ(ukf.counters().accepted, 200);
}

INSTANTIATE_TEST_SUITE_P(SigmaPointChoices, UkfLinear,
                         ::testing::Values(SigmaPointParams{}, SigmaPointParams{0.5, 2.0, 1.0},
                                           SigmaPointParams{0.8, 0.0, -1.0}));

TEST(Ukf, NanMeasurementIsRejectedWithoutTouchingTheState) {
  const LinearModel model;
  UnscentedKalmanFilter ukf(VecX::Zero(4), MatX::Identity(4, 4), {});
  const VecX mean = ukf.mean();
  const MatX cov = ukf.covariance();
  EXPECT_EQ(ukf.Update(model.Measurement(), Eigen::Vector3d(0.1, NAN, 0.0), model.sensor_noise),
            UpdateStatus::kRejectedNonFinite);
  MatX bad_noise = model.sensor_noise;
  bad_noise(1, 1) = INFINITY;
  EXPECT_EQ(ukf.Update(model.Measurement(), Eigen::Vector3d(0.1, 0.2, 0.0), bad_noise),
            UpdateStatus::kRejectedNonFinite);
  EXPECT_EQ(ukf.counters().rejected_non_finite, 2);
  EXPECT_EQ(ukf.counters().resets, 0);
  EXPECT_EQ(ukf.mean(), mean);
  EXPECT_EQ(ukf.covariance(), cov);
}

TEST(Ukf, NonFiniteModelOutputOrInputResetsToThePrior) {
  const VecX prior_mean = Eigen::Vector2d(1.0, 2.0);
  const MatX prior_cov = Diagonal({0.5, 0.5});
  UnscentedKalmanFilter ukf(prior_mean, prior_cov, {});
  const ProcessFunction drift = [](const VecX& x, const InputVector& u, double dt, VecX& next) {
    next = x + u * dt;
  };
  ukf.Predict(drift, Eigen::Vector2d(1.0, 0.0), 1.0, Diagonal({0.1, 0.1}));
  EXPECT_NEAR(ukf.mean()[0], 2.0, 1e-12);

  const ProcessFunction blow_up = [](const VecX& x, const InputVector&, double, VecX& next) {
    next = x.array() / (x.array() - x.array());  // 0/0 at every sigma point
  };
  ukf.Predict(blow_up, Eigen::Vector2d::Zero(), 1.0, Diagonal({0.1, 0.1}));
  EXPECT_EQ(ukf.counters().resets, 1);
  EXPECT_EQ(ukf.mean(), prior_mean);
  EXPECT_EQ(ukf.covariance(), prior_cov);

  ukf.Predict(drift, Eigen::Vector2d(NAN, 0.0), 1.0, Diagonal({0.1, 0.1}));
  EXPECT_EQ(ukf.counters().resets, 2);
  EXPECT_TRUE(ukf.mean().allFinite());
}

TEST(Ukf, IndefiniteCovarianceIsDetectedAndResets) {
  UnscentedKalmanFilter ukf(Eigen::Vector2d(0.0, 0.0), Diagonal({1.0, 1.0}), {});
  const ProcessFunction identity = [](const VecX& x, const InputVector&, double, VecX& next) {
    next = x;
  };
  ukf.SetState(Eigen::Vector2d(3.0, 3.0), Diagonal({0.2, 0.2}));
  ukf.Predict(identity, VecX(), 0.1, Diagonal({-1.0, 0.1}));  // a broken noise model
  EXPECT_EQ(ukf.counters().resets, 1);
  EXPECT_EQ(ukf.mean(), Eigen::Vector2d(0.0, 0.0));
  EXPECT_TRUE(IsSymmetricPositiveDefinite(ukf.covariance()));
}

TEST(Ukf, MahalanobisGateRejectsOutliersAndCountsThem) {
  const MeasurementModel direct{1, {}, [](const VecX& x, VecX& z) { z = x.head(1); }};
  UnscentedKalmanFilter ukf(Eigen::Vector2d(0.0, 0.0), Diagonal({1.0, 1.0}), {});
  const MatX r = Diagonal({0.01});
  // S = 1.01: z = 10 is ~10 sigma away, z = 1 is ~1 sigma away.
  const std::optional<Innovation> outlier = ukf.Innovate(direct, VecX::Constant(1, 10.0), r);
  ASSERT_TRUE(outlier.has_value());
  EXPECT_NEAR(outlier->mahalanobis_sq, 100.0 / 1.01, 1e-9);
  EXPECT_EQ(ukf.Update(direct, VecX::Constant(1, 10.0), r, kChiSquare2Dof99),
            UpdateStatus::kRejectedGate);
  EXPECT_EQ(ukf.mean(), Eigen::Vector2d(0.0, 0.0));
  EXPECT_EQ(ukf.Update(direct, VecX::Constant(1, 1.0), r, kChiSquare2Dof99),
            UpdateStatus::kAccepted);
  EXPECT_NEAR(ukf.mean()[0], 1.0 / 1.01, 1e-12);
  EXPECT_EQ(ukf.counters().rejected_gate, 1);
  EXPECT_EQ(ukf.counters().accepted, 1);
}

TEST(Ukf, AngleMeansAndResidualsWrapAtPi) {
  // Heading just below +pi with sigma points on both sides of the wrap.
  const double heading = kPi - 0.05;
  UnscentedKalmanFilter ukf(Eigen::Vector2d(0.0, heading), Diagonal({0.01, 0.04}), {1});
  const ProcessFunction identity = [](const VecX& x, const InputVector&, double, VecX& next) {
    next = x;
  };
  const MatX q = Diagonal({1e-4, 1e-4});
  ukf.Predict(identity, VecX(), 0.1, q);
  EXPECT_NEAR(AngleDifference(ukf.mean()[1], heading), 0.0, 1e-9);
  EXPECT_NEAR(ukf.covariance()(1, 1), 0.04 + 1e-4, 1e-9);

  // A measured heading just past the wrap pulls the estimate the short way round.
  const MeasurementModel compass{1, {0}, [](const VecX& x, VecX& z) { z = x.tail(1); }};
  const double measured = -kPi + 0.05;
  ASSERT_EQ(ukf.Update(compass, VecX::Constant(1, measured), Diagonal({0.04}), kChiSquare2Dof99),
            UpdateStatus::kAccepted);
  // Residual wrap(measured - heading) = +0.1, gain P / (P + R).
  const double expected = WrapAngle(heading + 0.1 * 0.0401 / (0.0401 + 0.04));
  EXPECT_NEAR(AngleDifference(ukf.mean()[1], expected), 0.0, 1e-9);
  EXPECT_GE(ukf.mean()[1], -kPi);
  EXPECT_LT(ukf.mean()[1], kPi);
}

TEST(Ukf, CovarianceStaysSymmetricPositiveDefiniteThroughALongNonlinearRun) {
  // A unicycle seen through range and bearing to a beacon at the origin.
  const auto move = [](const VecX& x, const InputVector& u, double dt) -> VecX {
    return Eigen::Vector3d(x[0] + u[0] * dt * std::cos(x[2]), x[1] + u[0] * dt * std::sin(x[2]),
                           x[2] + u[1] * dt);
  };
  const ProcessFunction unicycle = [&move](const VecX& x, const InputVector& u, double dt,
                                           VecX& next) { next = move(x, u, dt); };
  const auto sense = [](const VecX& x) -> VecX {
    return Eigen::Vector2d(std::hypot(x[0], x[1]), std::atan2(-x[1], -x[0]) - x[2]);
  };
  const MeasurementModel beacon{2, {1}, [&sense](const VecX& x, VecX& z) { z = sense(x); }};
  UnscentedKalmanFilter ukf(Eigen::Vector3d(2.0, 0.0, 1.5), Diagonal({0.1, 0.1, 0.1}), {2});
  RandomStream random(3);
  Eigen::Vector3d truth(2.0, 0.0, 1.5);
  const MatX q = Diagonal({1e-4, 1e-4, 1e-4});
  const MatX r = Diagonal({0.01, 0.001});
  for (int step = 0; step < 5000; ++step) {
    const Eigen::Vector2d u(1.0, 0.5);
    truth = move(truth, u, 0.1);
    ukf.Predict(unicycle, u, 0.1, q);
    ASSERT_TRUE(IsSymmetricPositiveDefinite(ukf.covariance())) << "after predict " << step;
    const VecX z = sense(truth) + Eigen::Vector2d(random.Normal(0, 0.1), random.Normal(0, 0.03));
    ukf.Update(beacon, z, r, kChiSquare2Dof999);
    ASSERT_TRUE(IsSymmetricPositiveDefinite(ukf.covariance())) << "after update " << step;
    ASSERT_TRUE(ukf.mean().allFinite());
  }
  EXPECT_EQ(ukf.counters().resets, 0);
  // Still tracking: the final error is within 4 sigma of the filter's own covariance.
  const Eigen::Vector3d error(ukf.mean()[0] - truth[0], ukf.mean()[1] - truth[1],
                              AngleDifference(ukf.mean()[2], truth[2]));
  EXPECT_LT(error.dot(ukf.covariance().ldlt().solve(error)), 16.0);
}

TEST(Ukf, InvalidConstructionThrowsInputError) {
  EXPECT_THROW(UnscentedKalmanFilter(Eigen::Vector2d::Zero(), Diagonal({1.0, -1.0}), {}),
               InputError);
  EXPECT_THROW(UnscentedKalmanFilter(Eigen::Vector2d::Zero(), Diagonal({1.0, 1.0, 1.0}), {}),
               InputError);
  EXPECT_THROW(UnscentedKalmanFilter(Eigen::Vector2d::Zero(), Diagonal({1.0, 1.0}), {2}),
               InputError);
  EXPECT_THROW(UnscentedKalmanFilter(Eigen::Vector2d::Zero(), Diagonal({1.0, 1.0}), {},
                                     SigmaPointParams{0.0, 2.0, 0.0}),
               InputError);
  EXPECT_THROW(UnscentedKalmanFilter(Eigen::Vector2d::Zero(), Diagonal({1.0, 1.0}), {},
                                     SigmaPointParams{1.0, 2.0, -2.0}),
               InputError);
  UnscentedKalmanFilter ukf(Eigen::Vector2d::Zero(), Diagonal({1.0, 1.0}), {});
  EXPECT_THROW(ukf.SetState(Eigen::Vector2d(NAN, 0.0), Diagonal({1.0, 1.0})), InputError);
}

}  // namespace
}  // namespace headstart::perception
