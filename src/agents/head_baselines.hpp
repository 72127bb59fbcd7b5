#pragma once
// The farm-side head-control baselines: no learning, a decision from the robot's filters alone.
//
// - Rules: the hand-coded head control of the RoboCup KidSize teams of the papers' era (track the
//   ball, glance at the landmarks every few seconds, localise first when lost), line by line in
//   head_baselines.cpp.
// - Infogain: active localisation by expected uncertainty reduction (Burgard, Fox and Thrun 1997,
//   "Active mobile robot localization"; on RoboCup humanoids Seekircher, Laue and Roefer 2010,
//   "Entropy-based active vision for a humanoid soccer robot"). For each allowed object it predicts
//   the eq. 2 reward after looking at it with the filters' own UKF update at the predicted
//   measurement, weights the gain by the camera's detection probability and subtracts the head's
//   travel time in decisions lost.
//
// Both read a tasks::HeadBelief (the filters through their public interface, the camera model, the
// head's turn and travel time per object): no world, no ground truth. They need a UKF on the robot,
// which the robot-side policy header does not have, so they cannot be exported.

#include <array>

#include "core/random.hpp"
#include "learn/action_selection.hpp"
#include "tasks/head_actuation.hpp"

namespace headstart::agents {

/// Thresholds of the rules agent. Defaults and why are in head_baselines.cpp.
struct RulesParams {
  // c_r(s_x^2+s_y^2)+c_phi s_phi^2 above which the robot localises first
  double pose_uncertainty_max = 0.22;
  double ball_uncertainty_max = 0.22;  // c_b(s_bx^2+s_by^2) above which the ball is looked for
  double post_interval_s = 2.0;        // longest a post may go unseen while the ball is tracked, s
  // unseen times this close to the longest count as equally long, s
  double unseen_tolerance_s = 0.1;
};

/// Parameters of the information-gain agent.
struct InfogainParams {
  // typical simulated length of one decision, s: travel_s / this = decisions lost
  double decision_seconds = 0.5;
};

/// Throw InputError naming the parameter (as head.<name>) when a value is out of range.
void ValidateRulesParams(const RulesParams& params);
void ValidateInfogainParams(const InfogainParams& params);

/// The rules agent's choice among the allowed actions (ties uniformly at random).
int ChooseByRules(const RulesParams& params, const tasks::HeadBelief& belief,
                  const learn::ActionMask& allowed, RandomStream& random);

/// What the information-gain agent predicts for one object.
struct LookPrediction {
  double detection_probability = 0.0;  // camera model at the predicted range (0 out of reach)
  double reward_if_seen = 0.0;         // eq. 2 after the UKF update with the predicted measurement
  double expected_gain = 0.0;          // detection_probability x (reward_if_seen - reward now)
  double decisions_lost = 0.0;         // head travel time / decision_seconds
  double score = 0.0;                  // expected_gain - decisions_lost x the best expected gain
};

/// The predictions for every action; entries of actions that are not allowed stay zero.
std::array<LookPrediction, tasks::kHeadActions> PredictLooks(const InfogainParams& params,
                                                             const tasks::HeadBelief& belief,
                                                             const learn::ActionMask& allowed);

/// The information-gain agent's choice: the allowed action of the highest score, ties uniformly.
int ChooseByInfogain(const InfogainParams& params, const tasks::HeadBelief& belief,
                     const learn::ActionMask& allowed, RandomStream& random);

}  // namespace headstart::agents
