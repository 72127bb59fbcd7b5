#include "farm/head_baselines_config.hpp"

namespace headstart::farm {

void AddHeadBaselineKeys(io::ConfigSchema& s) {
  const agents::RulesParams r;
  const agents::InfogainParams i;
  s.Add(io::DoubleKey(
      "head.rules_pose_uncertainty_max", r.pose_uncertainty_max, "1",
      "Rules agent: robot uncertainty c_r(s_x^2+s_y^2)+c_phi s_phi^2 above which "
      "it looks at posts first (0.22 = -ln 0.8: beyond it that term of eq. 2 is below 0.8).",
      1e-4, 100));
  s.Add(io::DoubleKey("head.rules_ball_uncertainty_max", r.ball_uncertainty_max, "1",
                      "Rules agent: ball uncertainty c_b(s_bx^2+s_by^2) above which a localised "
                      "robot looks for the ball.",
                      1e-4, 100));
  s.Add(io::DoubleKey("head.rules_post_interval", r.post_interval_s, "s",
                      "Rules agent: while tracking the ball, glance at a post once the allowed "
                      "post seen least recently has been unseen this long.",
                      0.01, 600));
  s.Add(io::DoubleKey("head.rules_unseen_tolerance", r.unseen_tolerance_s, "s",
                      "Rules agent: posts unseen within this of the longest count as unseen "
                      "equally long (then the nearest head turn wins).",
                      0, 600));
  s.Add(io::DoubleKey("head.infogain_decision_seconds", i.decision_seconds, "s",
                      "Infogain agent: typical simulated length of one decision; head travel time "
                      "/ this = decisions lost.",
                      0.01, 60));
}

void ReadHeadBaselineParams(const io::Config& c, agents::HeadAgentParams& p) {
  p.rules.pose_uncertainty_max = c.GetDouble("head.rules_pose_uncertainty_max");
  p.rules.ball_uncertainty_max = c.GetDouble("head.rules_ball_uncertainty_max");
  p.rules.post_interval_s = c.GetDouble("head.rules_post_interval");
  p.rules.unseen_tolerance_s = c.GetDouble("head.rules_unseen_tolerance");
  p.infogain.decision_seconds = c.GetDouble("head.infogain_decision_seconds");
}

}  // namespace headstart::farm
