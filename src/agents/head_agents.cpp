#include "agents/head_agents.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace headstart::agents {

const std::vector<std::string>& HeadAgentNames() {
  static const std::vector<std::string> names = {"uniform",  "rl",    "motivated",
                                                 "combined", "rules", "infogain"};
  return names;
}

HeadAgentKind ParseHeadAgentKind(const std::string& name) {
  if (name == "uniform") return HeadAgentKind::kUniform;
  if (name == "rl") return HeadAgentKind::kRl;
  if (name == "motivated") return HeadAgentKind::kMotivated;
  if (name == "combined") return HeadAgentKind::kCombined;
  if (name == "rules") return HeadAgentKind::kRules;
  if (name == "infogain") return HeadAgentKind::kInfogain;
  throw InputError("head agent '" + name +
                   "' is unknown: allowed uniform, rl, motivated, combined, rules, infogain");
}

std::string HeadAgentName(HeadAgentKind kind) {
  return HeadAgentNames()[static_cast<std::size_t>(kind)];
}

void ValidateHeadAgentParams(const HeadAgentParams& p) {
  const auto need = [](bool ok, const std::string& key, const std::string& allowed) {
    if (!ok) throw InputError("head." + key + " " + allowed);
  };
  need(p.state_dims >= 1 && p.actions >= 1, "state", "needs at least one dimension and one action");
  need(std::isfinite(p.tau) && p.tau > 0, "tau", "must be finite and > 0");
  need(p.order >= 1 && p.order <= 1000, "order", "must be in [1, 1000]");
  need(std::isfinite(p.alpha) && p.alpha > 0 && p.alpha <= 1, "alpha", "must be in (0, 1]");
  need(std::isfinite(p.gamma) && p.gamma >= 0 && p.gamma < 1, "gamma", "must be in [0, 1)");
  need(std::isfinite(p.novelty_alpha) && p.novelty_alpha > 0 && p.novelty_alpha <= 1,
       "novelty_alpha", "must be in (0, 1]");
  need(std::isfinite(p.combined_bias), "combined_bias", "must be finite");
  need(p.calibration_decisions >= 4, "calibration_decisions",
       "must be >= 4 (half of them are kept)");
  need(!p.calibrate || p.calibration.low_quantile < p.calibration.high_quantile,
       "calibration_low_quantile", "must be below head.calibration_high_quantile (N1 below N2)");
  p.rl_training.parameter.Validate();
  const learn::WundtParams& w = p.wundt;
  for (const double v : {w.n1, w.n2, w.m0, w.m1, w.m2, w.rho1, w.rho2}) {
    need(std::isfinite(v), "wundt", "parameters must be finite");
  }
  need(w.rho1 > 0 && w.rho2 > 0, "wundt_rho1/wundt_rho2", "must be > 0");
  ValidateRulesParams(p.rules);
  ValidateInfogainParams(p.infogain);
}

HeadAgent::HeadAgent(const HeadAgentParams& params)
    : params_(params),
      basis_(params.state_dims, params.order, params.tau, params.basis),
      wundt_(params.wundt) {
  ValidateHeadAgentParams(params_);
  if (learns()) q_.emplace(params_.actions, basis_.size(), basis_.step_scale());
  if (motivated()) {
    novelty_.emplace(params_.actions, params_.state_dims, basis_.size(), params_.novelty_alpha,
                     basis_.step_scale());
  }
  phi_.resize(basis_.size());
  next_phi_.resize(basis_.size());
}

bool HeadAgent::warming_up() const { return motivated() && params_.calibrate && !calibrated_; }

int HeadAgent::Choose(const VecX& state, const tasks::HeadBelief& belief,
                      const learn::ActionMask& allowed, bool training, RandomStream& random) {
  if (params_.kind == HeadAgentKind::kRules)
    return ChooseByRules(params_.rules, belief, allowed, random);
  if (params_.kind == HeadAgentKind::kInfogain)
    return ChooseByInfogain(params_.infogain, belief, allowed, random);
  return Choose(state, allowed, training, random);
}

int HeadAgent::Choose(const VecX& state, const learn::ActionMask& allowed, bool training,
                      RandomStream& random) {
  HEADSTART_DEMAND(!reads_filters(), "the " + HeadAgentName(params_.kind) +
                                         " head agent decides from the filters' belief");
  learn::CheckMask(allowed, params_.actions);
  if (!learns() || warming_up()) return learn::SelectUniform(allowed, random);
  basis_.Evaluate(state, phi_);
  q_->Values(phi_, values_);
  if (training && params_.kind == HeadAgentKind::kRl) {
    return params_.rl_training.Select(values_, allowed, decisions_, random);
  }
  // Greedy, ties broken uniformly: an untrained agent is random, a trained one deterministic.
  const double best = learn::MaxAllowed(values_, allowed);
  learn::ActionMask ties(allowed.size(), false);
  for (std::size_t a = 0; a < allowed.size(); ++a)
    ties[a] = allowed[a] && values_[static_cast<Eigen::Index>(a)] == best;
  return learn::CountAllowed(ties) == 1 ? learn::SelectGreedy(values_, allowed)
                                        : learn::SelectUniform(ties, random);
}

void HeadAgent::Calibrate() {
  // The first half of the warm-up habituates T' from its zero start; those errors measure the
  // model's ignorance, not the novelty seen in play, so only the second half is kept.
  const std::vector<double> kept(sample_.begin() + static_cast<std::ptrdiff_t>(sample_.size() / 2),
                                 sample_.end());
  wundt_ = learn::CalibrateWundt(kept, params_.calibration, params_.wundt);
  calibrated_ = true;
}

HeadLearnStep HeadAgent::Learn(const VecX& state, int action, double localisation_reward,
                               const VecX& next_state, const learn::ActionMask& next_allowed) {
  HeadLearnStep step;
  step.reward = localisation_reward;
  if (!learns()) return step;
  basis_.Evaluate(state, phi_);
  if (motivated()) {
    step.novelty = novelty_->Step(phi_, action, next_state);
    if (warming_up()) {
      sample_.push_back(step.novelty);
      if (static_cast<int>(sample_.size()) >= params_.calibration_decisions) Calibrate();
      ++decisions_;
      return step;  // Q does not learn until M is defined
    }
    step.motivation = learn::Wundt(wundt_, step.novelty);
    step.reward = params_.kind == HeadAgentKind::kMotivated
                      ? step.motivation
                      : localisation_reward + step.motivation + params_.combined_bias;
  }
  basis_.Evaluate(next_state, next_phi_);
  q_->Update(phi_, action, step.reward, next_phi_, next_allowed, false, params_.alpha,
             params_.gamma);
  ++decisions_;
  return step;
}

MatX HeadAgent::q_weights() const { return q_ ? q_->weights() : MatX(); }
MatX HeadAgent::novelty_weights() const { return novelty_ ? novelty_->weights() : MatX(); }

void HeadAgent::Save(std::vector<std::pair<std::string, MatX>>& matrices) const {
  if (q_) matrices.emplace_back("q_weights", q_->weights());
  if (novelty_) matrices.emplace_back("novelty_weights", novelty_->weights());
  MatX counters(3, 1);
  counters << static_cast<double>(decisions_), calibrated_ ? 1.0 : 0.0, 0.0;
  matrices.emplace_back("agent_counters", counters);
  const learn::WundtParams& w = wundt_;
  MatX wundt(7, 1);
  wundt << w.n1, w.n2, w.m0, w.m1, w.m2, w.rho1, w.rho2;
  matrices.emplace_back("wundt", wundt);
  matrices.emplace_back(
      "calibration_sample",
      Eigen::Map<const MatX>(sample_.data(), static_cast<Eigen::Index>(sample_.size()), 1));
}

void HeadAgent::Load(const std::vector<std::pair<std::string, MatX>>& matrices) {
  const auto find = [&](const std::string& name) -> const MatX* {
    for (const auto& [n, m] : matrices)
      if (n == name) return &m;
    return nullptr;
  };
  const auto require = [&](const std::string& name, Eigen::Index rows,
                           Eigen::Index cols) -> const MatX& {
    const MatX* m = find(name);
    if (!m || (rows >= 0 && m->rows() != rows) || (cols >= 0 && m->cols() != cols)) {
      throw InputError("head agent state: matrix '" + name +
                       "' is missing or has the wrong shape for agent " +
                       HeadAgentName(params_.kind));
    }
    return *m;
  };
  if (q_) q_->SetWeights(require("q_weights", params_.actions, basis_.size()));
  if (novelty_) {
    novelty_->SetWeights(
        require("novelty_weights", params_.actions * params_.state_dims, basis_.size()));
  }
  const MatX& counters = require("agent_counters", 3, 1);
  decisions_ = static_cast<std::int64_t>(counters(0, 0));
  calibrated_ = counters(1, 0) != 0.0;
  const MatX& w = require("wundt", 7, 1);
  wundt_ = {w(0, 0), w(1, 0), w(2, 0), w(3, 0), w(4, 0), w(5, 0), w(6, 0)};
  const MatX& sample = require("calibration_sample", -1, 1);
  sample_.assign(sample.data(), sample.data() + sample.rows());
}

void HeadAgent::BeginEpisode(const tasks::EpisodeKey& /*key*/) {
  novelty_sum_ = motivation_sum_ = 0.0;
  novelty_count_ = motivation_count_ = 0;
  episode_novelties_.clear();
  last_ = HeadLearnStep{};
}

tasks::Action HeadAgent::Act(const tasks::Observation& observation, RandomStream& random) {
  tasks::Action action;
  action.index = belief_source_ ? Choose(observation.state, belief_source_(), observation.allowed,
                                         training_, random)
                                : Choose(observation.state, observation.allowed, training_, random);
  last_state_ = observation.state;
  return action;
}

void HeadAgent::Learn(const tasks::Transition& t) {
  last_ = Learn(t.before.state, t.action.index, t.reward, t.after.state, t.after.allowed);
  if (!std::isnan(last_.novelty)) {
    novelty_sum_ += last_.novelty;
    ++novelty_count_;
    episode_novelties_.push_back(last_.novelty);
  }
  if (!std::isnan(last_.motivation)) {
    motivation_sum_ += last_.motivation;
    ++motivation_count_;
  }
}

void HeadAgent::EndEpisode(tasks::Columns& columns) {
  columns.emplace_back("mean_novelty",
                       novelty_count_ ? novelty_sum_ / novelty_count_ : std::nan(""));
  columns.emplace_back("mean_motivation",
                       motivation_count_ ? motivation_sum_ / motivation_count_ : std::nan(""));
  // Where the episode's novelty sits on the Wundt curve: below N1 the motivation is near its
  // floor M0, so an agent there is hardly motivated (NaN for agents without a novelty model).
  const bool any = !episode_novelties_.empty();
  columns.emplace_back("novelty_p05",
                       any ? learn::Quantile(episode_novelties_, 0.05) : std::nan(""));
  columns.emplace_back("novelty_p50",
                       any ? learn::Quantile(episode_novelties_, 0.5) : std::nan(""));
  columns.emplace_back("novelty_p95",
                       any ? learn::Quantile(episode_novelties_, 0.95) : std::nan(""));
  double below = 0.0;
  for (const double n : episode_novelties_) below += n < wundt_.n1 ? 1.0 : 0.0;
  columns.emplace_back("novelty_below_n1_fraction",
                       any ? below / static_cast<double>(episode_novelties_.size()) : std::nan(""));
}

void HeadAgent::Describe(tasks::AgentExtras& extras) const {
  extras.novelty = last_.novelty;
  extras.motivation = last_.motivation;
  if (q_ && last_state_.size() == params_.state_dims) {
    VecX phi(basis_.size());
    basis_.Evaluate(last_state_, phi);
    const VecX q = q_->Values(phi);
    extras.q_values.assign(q.data(), q.data() + q.size());
  }
}

}  // namespace headstart::agents
