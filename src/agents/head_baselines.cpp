#include "agents/head_baselines.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "perception/localisation_reward.hpp"
#include "sim/camera.hpp"

namespace headstart::agents {

// Defaults of RulesParams and why:
// - pose_uncertainty_max = ball_uncertainty_max = 0.22 = -ln 0.8: the term's share of eq. 2 is
//   exp(-uncertainty), so below it that term is above 0.8, the test's "localised" threshold.
// - post_interval_s = 2 s: ball-tracking head controls of the era glanced at a landmark every
//   few seconds; 2 s is about four decisions here. Chosen, not fitted.
// - unseen_tolerance_s = 0.1 s: three camera frames; posts never seen tie exactly.
// InfogainParams: decision_seconds = 0.5 s, the middle of the 0.3-0.7 s a decision takes in the
// head task (70-160 physics steps at 240 Hz, README Performance).

void ValidateRulesParams(const RulesParams& p) {
  const auto need = [](bool ok, const std::string& key, const std::string& allowed) {
    if (!ok) throw InputError("head." + key + " " + allowed);
  };
  need(std::isfinite(p.pose_uncertainty_max) && p.pose_uncertainty_max > 0,
       "rules_pose_uncertainty_max", "must be finite and > 0");
  need(std::isfinite(p.ball_uncertainty_max) && p.ball_uncertainty_max > 0,
       "rules_ball_uncertainty_max", "must be finite and > 0");
  need(std::isfinite(p.post_interval_s) && p.post_interval_s > 0, "rules_post_interval",
       "must be finite and > 0");
  need(std::isfinite(p.unseen_tolerance_s) && p.unseen_tolerance_s >= 0, "rules_unseen_tolerance",
       "must be finite and >= 0");
}

void ValidateInfogainParams(const InfogainParams& p) {
  if (!(std::isfinite(p.decision_seconds) && p.decision_seconds > 0)) {
    throw InputError("head.infogain_decision_seconds must be finite and > 0");
  }
}

namespace {

constexpr int kBall = kPostCount;  // action index of the ball; posts are 0..3

void CheckBelief(const tasks::HeadBelief& b) {
  HEADSTART_DEMAND(b.field && b.pose_filter && b.ball_filter && b.camera,
                   "head belief without filters");
}

// The arg-max of score over the allowed actions, exact ties broken uniformly (as HeadAgent does).
int BestAllowed(const std::array<double, tasks::kHeadActions>& score,
                const learn::ActionMask& allowed, RandomStream& random) {
  double best = -std::numeric_limits<double>::infinity();
  for (int a = 0; a < tasks::kHeadActions; ++a) {
    if (allowed[static_cast<std::size_t>(a)])
      best = std::max(best, score[static_cast<std::size_t>(a)]);
  }
  learn::ActionMask ties(allowed.size(), false);
  int first = -1;
  for (int a = 0; a < tasks::kHeadActions; ++a) {
    const auto i = static_cast<std::size_t>(a);
    ties[i] = allowed[i] && score[i] == best;
    if (ties[i] && first < 0) first = a;
  }
  return learn::CountAllowed(ties) == 1 ? first : learn::SelectUniform(ties, random);
}

// The post a rules agent looks at: among the allowed posts, those unseen for longest (within the
// tolerance), and of those the one nearest in pan/tilt distance from where the head is now.
int LongestUnseenPost(const RulesParams& params, const tasks::HeadBelief& b,
                      const learn::ActionMask& allowed, RandomStream& random) {
  double longest = -1.0;
  for (int o = 0; o < kPostCount; ++o) {
    if (allowed[static_cast<std::size_t>(o)])
      longest = std::max(longest, b.unseen_s[static_cast<std::size_t>(o)]);
  }
  std::array<double, tasks::kHeadActions> score{};
  learn::ActionMask candidates(allowed.size(), false);
  for (int o = 0; o < kPostCount; ++o) {
    const auto i = static_cast<std::size_t>(o);
    candidates[i] = allowed[i] && b.unseen_s[i] >= longest - params.unseen_tolerance_s;
    score[i] = -b.head_turn_rad[i];  // nearest turn first
  }
  return BestAllowed(score, candidates, random);
}

}  // namespace

int ChooseByRules(const RulesParams& params, const tasks::HeadBelief& b,
                  const learn::ActionMask& allowed, RandomStream& random) {
  learn::CheckMask(allowed, tasks::kHeadActions);
  CheckBelief(b);
  const bool ball_allowed = allowed[kBall];
  bool post_allowed = false;
  double longest_post_unseen_s = 0.0;
  for (int o = 0; o < kPostCount; ++o) {
    if (!allowed[static_cast<std::size_t>(o)]) continue;
    post_allowed = true;
    longest_post_unseen_s =
        std::max(longest_post_unseen_s, b.unseen_s[static_cast<std::size_t>(o)]);
  }
  // 0. Lambda(s) leaves only one kind of object: look at it.
  if (!post_allowed) return kBall;
  if (!ball_allowed) return LongestUnseenPost(params, b, allowed, random);
  // 1. Lost, or localised worse than the threshold: localise first (a post). The ball's field
  //    position is only as good as the pose its sightings are mapped through.
  const perception::PoseFilter& pose = *b.pose_filter;
  if (pose.lost() || pose.Uncertainty(b.weights) > params.pose_uncertainty_max) {
    return LongestUnseenPost(params, b, allowed, random);
  }
  // 2. Localised but the ball is unknown or uncertain: look for the ball. (Looking at a post
  //    here, as "track the ball while certain, else look at a post" would, never finds the ball.)
  const perception::BallFilter& ball = *b.ball_filter;
  if (!ball.initialised() || ball.Uncertainty(b.weights) > params.ball_uncertainty_max)
    return kBall;
  // 3. Both certain: track the ball, glancing at a post whenever the allowed post seen least
  //    recently has been unseen for longer than the interval.
  if (longest_post_unseen_s > params.post_interval_s)
    return LongestUnseenPost(params, b, allowed, random);
  return kBall;
}

std::array<LookPrediction, tasks::kHeadActions> PredictLooks(const InfogainParams& params,
                                                             const tasks::HeadBelief& b,
                                                             const learn::ActionMask& allowed) {
  learn::CheckMask(allowed, tasks::kHeadActions);
  CheckBelief(b);
  const perception::PoseFilter& pose_filter = *b.pose_filter;
  const perception::BallFilter& ball_filter = *b.ball_filter;
  const sim::CameraModel& camera = *b.camera;
  const perception::PoseEstimate pose = pose_filter.Estimate();
  const perception::PoseVariances pose_now = perception::VariancesOf(pose);
  const perception::BallVariances ball_now = ball_filter.Variances();
  const double reward_now = perception::LocalisationReward(b.weights, pose_now, ball_now);
  const double reach_rad = b.pan_limit_rad + 0.5 * camera.horizontal_fov_rad;

  std::array<LookPrediction, tasks::kHeadActions> looks{};
  // Doing nothing gains nothing: the cost of a lost decision is never negative.
  double best_gain = 0.0;
  for (int o = 0; o < tasks::kHeadActions; ++o) {
    const auto i = static_cast<std::size_t>(o);
    if (!allowed[i]) continue;
    LookPrediction& look = looks[i];
    const Vec2 at = o < kPostCount ? b.field->PostPosition(o) : ball_filter.position();
    const RangeBearing z = ToRangeBearing(pose.mean, at);
    // Out of reach means beyond the camera's range or the pan limit plus half the view; a lost
    // robot (or an unknown ball) scans the whole view, so only the detection model applies.
    const bool prediction_usable =
        !pose_filter.lost() && (o < kPostCount || ball_filter.initialised());
    const bool reachable =
        !prediction_usable || (z.range <= camera.max_range_m && std::abs(z.bearing) <= reach_rad);
    look.detection_probability = reachable ? sim::DetectionProbability(camera, z.range) : 0.0;
    const double range_sigma = sim::RangeSigma(camera, z.range),
                 bearing_sigma = sim::BearingSigma(camera, z.range);
    if (o < kPostCount) {
      const Eigen::Matrix3d after =
          pose_filter.CovarianceAfterSighting(o, range_sigma, bearing_sigma);
      look.reward_if_seen = perception::LocalisationReward(
          b.weights, {after(0, 0), after(1, 1), after(2, 2)}, ball_now);
    } else {
      const Eigen::Matrix4d after =
          ball_filter.CovarianceAfterSighting(pose, range_sigma, bearing_sigma);
      look.reward_if_seen =
          perception::LocalisationReward(b.weights, pose_now, {after(0, 0), after(1, 1)});
    }
    look.expected_gain = look.detection_probability * (look.reward_if_seen - reward_now);
    look.decisions_lost = b.travel_s[i] / params.decision_seconds;
    best_gain = std::max(best_gain, look.expected_gain);
  }
  // Travel time is time not spent looking: each decision lost costs what the best look would gain.
  for (int o = 0; o < tasks::kHeadActions; ++o) {
    LookPrediction& look = looks[static_cast<std::size_t>(o)];
    if (allowed[static_cast<std::size_t>(o)])
      look.score = look.expected_gain - look.decisions_lost * best_gain;
  }
  return looks;
}

int ChooseByInfogain(const InfogainParams& params, const tasks::HeadBelief& belief,
                     const learn::ActionMask& allowed, RandomStream& random) {
  const std::array<LookPrediction, tasks::kHeadActions> looks =
      PredictLooks(params, belief, allowed);
  std::array<double, tasks::kHeadActions> score{};
  for (std::size_t i = 0; i < looks.size(); ++i) score[i] = looks[i].score;
  return BestAllowed(score, allowed, random);
}

}  // namespace headstart::agents
