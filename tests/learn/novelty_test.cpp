#include "learn/novelty.hpp"

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/random.hpp"
#include "learn/fourier_basis.hpp"

namespace headstart::learn {
namespace {

TEST(NoveltyModel, NoveltyFallsForARepeatedIdenticalTransition) {
  const FourierBasis basis(3, 5, 10.0);
  NoveltyModel model(2, 3, basis.size(), 0.1, basis.step_scale());
  const VecX s = Vec3(2.0, 5.0, 7.5);
  const VecX next = Vec3(2.5, 4.0, 9.0);
  const VecX phi = basis.Evaluate(s);
  // Untrained, the model predicts 0: novelty ||s'||^2.
  EXPECT_DOUBLE_EQ(model.Novelty(phi, 0, next), next.squaredNorm());
  double previous = model.Step(phi, 0, next);
  EXPECT_DOUBLE_EQ(previous, next.squaredNorm());
  for (int n = 0; n < 50; ++n) {
    const double novelty = model.Step(phi, 0, next);
    EXPECT_LT(novelty, previous) << "step " << n;
    previous = novelty;
  }
  EXPECT_LT(previous, 1e-3 * next.squaredNorm());
  VecX prediction;
  model.Predict(phi, 0, prediction);
  EXPECT_LT((prediction - next).norm(), 0.05);
  // The other action's model has not learned anything.
  EXPECT_DOUBLE_EQ(model.Novelty(phi, 1, next), next.squaredNorm());
}

TEST(NoveltyModel, NoveltyDoesNotLearnAndHabituateDoes) {
  NoveltyModel model(1, 2, 3, 0.5);
  const VecX phi = Vec3(1.0, 0.0, 0.0);
  const VecX next = Vec2(1.0, 2.0);
  EXPECT_EQ(model.Novelty(phi, 0, next), model.Novelty(phi, 0, next));
  model.Habituate(phi, 0, next);
  // One step of alpha 0.5 on a unit feature halves the error: novelty 1.25 / 4.
  EXPECT_DOUBLE_EQ(model.Novelty(phi, 0, next), 0.25 * 5.0);
}

TEST(NoveltyModel, NovelTransitionsScoreHigherThanHabituatedOnes) {
  const FourierBasis basis(2, 4, 1.0);
  NoveltyModel model(1, 2, basis.size(), 0.2, basis.step_scale());
  RandomStream random(6);
  // Learn the transition s' = s / 2 over the whole space.
  for (int n = 0; n < 5000; ++n) {
    const VecX s = Vec2(random.Uniform(), random.Uniform());
    model.Step(basis.Evaluate(s), 0, s / 2.0);
  }
  const VecX s = Vec2(0.3, 0.8);
  const double familiar = model.Novelty(basis.Evaluate(s), 0, s / 2.0);
  const double surprising = model.Novelty(basis.Evaluate(s), 0, Vec2(0.9, 0.1));
  EXPECT_LT(familiar, 1e-3);
  EXPECT_GT(surprising, 100.0 * familiar);
}

TEST(NoveltyModel, WeightsRoundTripAndShapesAreChecked) {
  NoveltyModel model(3, 2, 4, 0.1);
  EXPECT_EQ(model.weights().rows(), 6);
  EXPECT_EQ(model.weights().cols(), 4);
  model.Step(VecX::Ones(4), 2, Vec2(1.0, -1.0));
  const NoveltyModel restored(model.weights(), 2, 0.1);
  EXPECT_EQ(restored.actions(), 3);
  EXPECT_EQ(restored.weights(), model.weights());
  EXPECT_EQ(restored.Novelty(VecX::Ones(4), 2, Vec2(0.0, 0.0)),
            model.Novelty(VecX::Ones(4), 2, Vec2(0.0, 0.0)));
  // Rows 4 and 5 (action 2) learned, the others did not.
  EXPECT_GT(model.weights().row(4).norm(), 0.0);
  EXPECT_EQ(model.weights().topRows(4).norm(), 0.0);
  EXPECT_THROW(NoveltyModel(MatX::Zero(5, 4), 2, 0.1), InternalError);
  EXPECT_THROW(NoveltyModel(2, 2, 4, 0.0), InputError);
  EXPECT_THROW(NoveltyModel(0, 2, 4, 0.1), InternalError);
  EXPECT_THROW(model.Novelty(VecX::Ones(4), 3, Vec2(0.0, 0.0)), InternalError);
  EXPECT_THROW(model.Novelty(VecX::Ones(3), 0, Vec2(0.0, 0.0)), InternalError);
  EXPECT_THROW(model.Step(VecX::Ones(4), 0, Vec3(0.0, 0.0, 0.0)), InternalError);
  EXPECT_THROW(model.SetWeights(MatX::Zero(6, 3)), InternalError);
}

}  // namespace
}  // namespace headstart::learn
