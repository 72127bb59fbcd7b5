// The head-actuation task as a farm task kind (docs/methods.md, method 1): keys, job expansion, the
// job (training schedule then the kidnapped-robot test), and the summaries Table 2 and Fig. 2.

#include <algorithm>
#include <array>
#include <cmath>
#include <map>

#include "agents/head_agents.hpp"
#include "core/error.hpp"
#include "core/random.hpp"
#include "farm/head_baselines_config.hpp"
#include "farm/job_world.hpp"
#include "farm/statistics.hpp"
#include "farm/task_kinds.hpp"
#include "io/results_layout.hpp"
#include "learn/encoding_text.hpp"
#include "tasks/episode_loop.hpp"
#include "tasks/filter_tuning.hpp"
#include "tasks/head_actuation.hpp"

namespace headstart::farm {

namespace {

using tasks::HeadSchedule;

HeadSchedule ReadSchedule(const io::Config& c) {
  HeadSchedule s;
  s.soccer_episodes = c.GetInt("head.soccer_episodes");
  s.soccer_decisions = c.GetInt("head.soccer_decisions");
  s.fixed_episodes = c.GetInt("head.fixed_episodes");
  s.fixed_decisions = c.GetInt("head.fixed_decisions");
  s.fixed_start_lost = c.GetString("head.fixed_start") == "lost";
  s.test_positions = c.GetInt("head.test_positions");
  s.test_decisions = c.GetInt("head.test_decisions");
  return s;
}

tasks::HeadTaskParams ReadTaskParams(const io::Config& c) {
  tasks::HeadTaskParams p;
  p.tau = c.GetDouble("head.tau");
  p.goal_distance_a = c.GetDouble("head.goal_distance_a");
  p.goal_distance_b = c.GetDouble("head.goal_distance_b");
  p.robot_uncertainty_a = c.GetDouble("head.robot_uncertainty_a");
  p.ball_distance_a = c.GetDouble("head.ball_distance_a");
  p.ball_uncertainty_a = c.GetDouble("head.ball_uncertainty_a");
  p.priority_cp = c.GetDouble("head.priority_cp");
  p.scan_seconds = c.GetDouble("head.scan_seconds");
  p.scan_speed_radps = c.GetDouble("head.scan_speed");
  p.scan_sigmas = c.GetDouble("head.scan_sigmas");
  p.lost_bearing_sigma_rad = c.GetDouble("head.lost_bearing_sigma");
  p.pan_limit_rad = DegToRad(c.GetDouble("head.pan_limit"));
  p.tilt_limit_rad = DegToRad(c.GetDouble("head.tilt_limit"));
  p.decision_pause_seconds = c.GetDouble("head.decision_pause");
  p.opponent_present = c.GetBool("head.opponent");
  p.weights = UncertaintyWeightsFrom(c);
  return p;
}

// Filters tuned to the humanoid's odometry and the world's ball (tasks/filter_tuning.hpp).
tasks::HeadTaskParams TunedTaskParams(const io::Config& c, const sim::WorldSpec& world) {
  tasks::HeadTaskParams p = ReadTaskParams(c);
  p.pose_filter = tasks::PoseFilterParamsFor(world.humanoid);
  p.ball_filter = tasks::BallFilterParamsFor(world);
  return p;
}

agents::HeadAgentParams ReadAgentParams(const io::Config& c, const std::string& agent) {
  agents::HeadAgentParams p;
  p.kind = agents::ParseHeadAgentKind(agent);
  p.state_dims = tasks::kHeadStateDims;
  p.actions = tasks::kHeadActions;
  p.tau = c.GetDouble("head.tau");
  p.order = static_cast<int>(c.GetInt("head.order"));
  p.alpha = c.GetDouble("head.alpha");
  p.gamma = c.GetDouble("head.gamma");
  p.novelty_alpha = c.GetDouble("head.novelty_alpha");
  const std::string exploration = c.GetString("head.rl_exploration");
  if (exploration == "softmax") {
    // Annealed over the training decisions: Q starts at zero for every action, so a low early
    // temperature would lock onto the first action that earned a positive reward.
    const HeadSchedule s = ReadSchedule(c);
    const std::int64_t training = std::max<std::int64_t>(1, s.training_decisions());
    p.rl_training = {
        learn::SelectionRule::Kind::kSoftmax,
        learn::Schedule::Linear(c.GetDouble("head.softmax_temperature"),
                                c.GetDouble("head.softmax_temperature_final"), training)};
  } else {
    p.rl_training = {learn::SelectionRule::Kind::kEpsilonGreedy,
                     learn::Schedule::Constant(c.GetDouble("head.epsilon"))};
  }
  p.wundt = {c.GetDouble("head.wundt_n1"),  c.GetDouble("head.wundt_n2"),
             c.GetDouble("head.wundt_m0"),  c.GetDouble("head.wundt_m1"),
             c.GetDouble("head.wundt_m2"),  c.GetDouble("head.wundt_rho1"),
             c.GetDouble("head.wundt_rho2")};
  if (p.wundt.n2 <= p.wundt.n1) {
    throw InputError(c.PlaceOf({"head.wundt_n2", "head.wundt_n1"}) +
                     ": head.wundt_n2 = " + c.GetText("head.wundt_n2") +
                     " must exceed head.wundt_n1 = " + c.GetText("head.wundt_n1"));
  }
  p.combined_bias = c.GetDouble("head.combined_bias");
  p.calibrate = c.GetBool("head.wundt_calibrate");
  p.calibration_decisions = static_cast<int>(c.GetInt("head.calibration_decisions"));
  p.calibration.low_quantile = c.GetDouble("head.calibration_low_quantile");
  p.calibration.high_quantile = c.GetDouble("head.calibration_high_quantile");
  p.calibration.sharpness = c.GetDouble("head.calibration_sharpness");
  if (p.calibration.high_quantile <= p.calibration.low_quantile) {
    throw InputError(
        c.PlaceOf({"head.calibration_high_quantile", "head.calibration_low_quantile"}) +
        ": head.calibration_high_quantile must exceed "
        "head.calibration_low_quantile");
  }
  ReadHeadBaselineParams(c, p);
  return p;
}

class HeadJob final : public Job {
 public:
  HeadJob(const JobSpec& job, const ExperimentSpec& experiment)
      : world_(WorldFor(job, experiment)),
        run_seed_(experiment.seed),
        seed_index_(job.seed_index),
        job_hash_(HashString(job.stream_key)),
        schedule_(ReadSchedule(*job.config)),
        task_(TunedTaskParams(*job.config, *world_)),
        env_(world_, task_, schedule_),
        agent_(ReadAgentParams(*job.config, job.agent)) {
    curves_ = MatX::Constant(schedule_.test_positions, schedule_.test_decisions, std::nan(""));
    if (agent_.reads_filters()) agent_.SetBeliefSource([this] { return env_.belief(); });
  }

  tasks::EpisodeRecord RunEpisode(std::int64_t episode) override {
    // The agent's own draws from the job; the world's from (run seed, seed index, episode).
    tasks::AgentSlot slot{&agent_, RandomStream(DeriveSeed(run_seed_, "head-agent", job_hash_,
                                                           static_cast<std::uint64_t>(episode)))};
    agent_.SetTraining(schedule_.training(episode));
    tasks::EpisodeRecord record =
        tasks::RunEpisode(env_, {run_seed_, seed_index_, episode}, {&slot, 1}, true);
    if (env_.test_index() >= 0) {
      const std::vector<double>& rewards = env_.decision_rewards();
      for (std::size_t d = 0; d < rewards.size(); ++d)
        curves_(env_.test_index(), static_cast<Eigen::Index>(d)) = rewards[d];
    }
    return record;
  }

  void SetObserver(tasks::EpisodeObserver* observer) override { env_.SetObserver(observer); }

  void CollectResults(JobResults& out) const override {
    namespace layout = io::layout;
    out.matrices.emplace_back(layout::kCurvesReward, curves_);
    out.attributes.emplace_back(layout::kCurvesReward, "dims", std::string("position,decision"));
    out.attributes.emplace_back(layout::kCurvesReward, "unit",
                                std::string("1 (eq. 2 reward after each decision)"));
    if (agent_.reads_filters()) {
      // Read by headstart export to refuse the job with the reason.
      out.attributes.emplace_back(
          "", "not_exportable",
          std::string("a farm-side baseline: it decides from the pose and ball UKFs, which the "
                      "robot-side policy header cannot run"));
    }
    if (agent_.learns()) {
      out.matrices.emplace_back(layout::kFourierWeights, agent_.q_weights());
      out.matrices.emplace_back(layout::kFourierCoefficients, agent_.basis().coefficients());
      std::string actions;
      for (const auto& name : tasks::HeadActionNames())
        actions += (actions.empty() ? "" : ",") + name;
      out.attributes.emplace_back(layout::kFourierGroup, "tau", agent_.basis().tau());
      out.attributes.emplace_back(layout::kFourierGroup, "order",
                                  static_cast<std::int64_t>(agent_.basis().order()));
      out.attributes.emplace_back(
          layout::kFourierGroup, "basis",
          std::string(agent_.params().basis == learn::FourierSet::kDecoupled ? "decoupled"
                                                                             : "full"));
      out.attributes.emplace_back(layout::kFourierGroup, layout::kActionsAttribute, actions);
      out.attributes.emplace_back(
          layout::kFourierGroup, layout::kStateEncodingAttribute,
          learn::EncodingText(tasks::HeadStateEncoding(task_), tasks::HeadStateNames()));
    }
    if (agent_.motivated()) {
      out.matrices.emplace_back(layout::kNoveltyWeights, agent_.novelty_weights());
      const learn::WundtParams& w = agent_.wundt();
      const std::vector<std::pair<std::string, double>> values = {
          {"wundt_n1", w.n1}, {"wundt_n2", w.n2},     {"wundt_m0", w.m0},    {"wundt_m1", w.m1},
          {"wundt_m2", w.m2}, {"wundt_rho1", w.rho1}, {"wundt_rho2", w.rho2}};
      for (const auto& [name, value] : values)
        out.attributes.emplace_back(layout::kNoveltyGroup, name, value);
      out.attributes.emplace_back(layout::kNoveltyGroup, "wundt_calibrated",
                                  static_cast<std::int64_t>(agent_.calibrated()));
      if (agent_.params().calibrate) {
        const auto& c = agent_.params().calibration;
        out.attributes.emplace_back(layout::kNoveltyGroup, "calibration_low_quantile",
                                    c.low_quantile);
        out.attributes.emplace_back(layout::kNoveltyGroup, "calibration_high_quantile",
                                    c.high_quantile);
        out.attributes.emplace_back(layout::kNoveltyGroup, "calibration_sharpness", c.sharpness);
        out.attributes.emplace_back(layout::kNoveltyGroup, "calibration_sample_size",
                                    static_cast<std::int64_t>(agent_.calibration_sample().size()));
        const auto& sample = agent_.calibration_sample();
        out.matrices.emplace_back(
            layout::kNoveltyCalibrationSample,
            Eigen::Map<const MatX>(sample.data(), static_cast<Eigen::Index>(sample.size()), 1));
      }
    }
  }

  void SaveState(JobState& state) const override {
    agent_.Save(state.matrices);
    state.matrices.emplace_back("curves", curves_);
  }

  void LoadState(const JobState& state) override {
    agent_.Load(state.matrices);
    const MatX* curves = state.FindMatrix("curves");
    if (!curves || curves->rows() != curves_.rows() || curves->cols() != curves_.cols()) {
      throw InputError(
          "head job state: the 'curves' matrix is missing or does not match head.test_positions x "
          "head.test_decisions");
    }
    curves_ = *curves;
  }

 private:
  std::shared_ptr<const sim::WorldSpec> world_;
  std::uint64_t run_seed_;
  std::int64_t seed_index_;
  std::uint64_t job_hash_;
  HeadSchedule schedule_;
  tasks::HeadTaskParams task_;
  tasks::HeadEnv env_;
  agents::HeadAgent agent_;
  MatX curves_;  // [test position, decision]
};

void AddHeadKeys(io::ConfigSchema& s) {
  const tasks::HeadTaskParams t;
  const agents::HeadAgentParams a;
  AddTaskSwitchKeys(s, "head",
                    "Run head-actuation jobs (method 1: which object the humanoid looks at).",
                    "uniform,rl,motivated,combined",
                    "Comma-separated agents, one job each per seed: uniform, rl, motivated, "
                    "combined, and the farm-side baselines rules, infogain.");
  s.Add(io::IntKey("head.soccer_episodes", 5, "1",
                   "Training episodes of soccer play (the robot walks after the ball).", 0,
                   100000));
  s.Add(io::IntKey("head.soccer_decisions", 50, "1", "Head decisions per soccer-play episode.", 1,
                   100000));
  s.Add(io::IntKey("head.fixed_episodes", 25, "1",
                   "Fixed-position training episodes (robot carried to a position, ball placed).",
                   0, 100000));
  s.Add(io::IntKey("head.fixed_decisions", 10, "1", "Head decisions per fixed-position episode.", 1,
                   100000));
  s.Add(io::StringKey("head.fixed_start", "lost",
                      "Fixed-position starts: lost (carried there without being told: pose "
                      "filter reset wide, as the paper's manual repositioning leaves a robot) or "
                      "localised (told where it stands: pose prior around the truth, ball seen).",
                      {"lost", "localised"}));
  s.Add(io::IntKey("head.test_positions", 15, "1",
                   "Kidnapped-robot test positions (the same for every agent of a seed).", 1,
                   10000));
  s.Add(io::IntKey("head.test_decisions", 20, "1",
                   "Decisions at each test position (on-policy, still learning).", 1, 10000));
  s.Add(io::DoubleKey("head.tau", t.tau, "1", "State domain [0, tau] of every squashed entry.",
                      0.01, 1000));
  s.Add(io::DoubleKey("head.goal_distance_a", t.goal_distance_a, "1/m",
                      "Sigmoid slope of the goal distances.", 1e-3, 100));
  s.Add(io::DoubleKey("head.goal_distance_b", t.goal_distance_b, "m",
                      "Sigmoid centre of the goal distances.", -100, 100));
  s.Add(io::DoubleKey("head.robot_uncertainty_a", t.robot_uncertainty_a, "1",
                      "Growth rate of the robot pose uncertainty c_r(s_x^2+s_y^2)+c_phi s_phi^2.",
                      1e-4, 100));
  s.Add(io::DoubleKey("head.ball_distance_a", t.ball_distance_a, "1/m",
                      "Growth rate of the distance to the ball.", 1e-4, 100));
  s.Add(io::DoubleKey("head.ball_uncertainty_a", t.ball_uncertainty_a, "1",
                      "Growth rate of the ball uncertainty c_b(s_bx^2+s_by^2).", 1e-4, 100));
  s.Add(io::DoubleKey(
      "head.priority_cp", t.priority_cp, "rad/s",
      "c_p of the priority tau(1 - exp(-c_p t / c)), t = time unseen, c = head turn.", 1e-4, 100));
  s.Add(io::DoubleKey("head.scan_seconds", t.scan_seconds, "s",
                      "Longest scan of an action after the head reached the region; it ends early "
                      "when the object is seen.",
                      0.05, 60));
  s.Add(io::DoubleKey("head.scan_speed", t.scan_speed_radps, "rad/s",
                      "Sweep speed of a scan (the camera blurs above 2 rad/s).", 0.05, 10));
  s.Add(io::DoubleKey("head.scan_sigmas", t.scan_sigmas, "1",
                      "Scan half-width in sigmas of the predicted bearing.", 0.1, 10));
  s.Add(io::DoubleKey(
      "head.lost_bearing_sigma", t.lost_bearing_sigma_rad, "rad",
      "Predicted bearing sigma above which an action scans the whole reachable view.", 0.01, 10));
  s.Add(io::DoubleKey("head.pan_limit", RadToDeg(t.pan_limit_rad), "deg",
                      "Head pan limit defining Lambda(s) (KidSize rule: 135).", 1, 180));
  s.Add(io::DoubleKey("head.tilt_limit", RadToDeg(t.tilt_limit_rad), "deg",
                      "Head tilt limit (KidSize rule: 90).", 1, 90));
  s.Add(io::DoubleKey("head.decision_pause", t.decision_pause_seconds, "s",
                      "Extra simulated time between decisions.", 0, 60));
  s.Add(io::BoolKey("head.opponent", t.opponent_present,
                    "Also build the RoboSapien (it walks at the ball and can occlude); off: a "
                    "humanoid-only world."));
  s.Add(io::IntKey("head.order", a.order, "1",
                   "Fourier order k of the decoupled basis (m k + 1 features).", 1, 1000));
  s.Add(io::DoubleKey("head.alpha", a.alpha, "1",
                      "Q-learning step size (scaled per feature by 1/||c||).", 1e-6, 1));
  s.Add(io::DoubleKey("head.gamma", a.gamma, "1", "Discount factor.", 0, 0.999));
  s.Add(io::DoubleKey("head.novelty_alpha", a.novelty_alpha, "1",
                      "Step size of the transition model T'.", 1e-6, 1));
  s.Add(io::StringKey("head.rl_exploration", "softmax",
                      "Off-policy exploration of the RL agent while training.",
                      {"softmax", "epsilon"}));
  s.Add(io::DoubleKey("head.softmax_temperature", 1.0, "1",
                      "Softmax temperature of the RL agent at the start of training (Q units).",
                      1e-6, 1e3));
  s.Add(io::DoubleKey("head.softmax_temperature_final", 0.05, "1",
                      "Softmax temperature at the end of training (linear in training decisions).",
                      1e-6, 1e3));
  s.Add(io::DoubleKey("head.epsilon", 0.2, "1",
                      "Epsilon of the RL agent's training when head.rl_exploration = epsilon.", 0,
                      1));
  s.Add(io::DoubleKey("head.wundt_n1", a.wundt.n1, "1",
                      "Wundt N1 (novelty where reward rises; paper 50).", 0, 1e9));
  s.Add(io::DoubleKey("head.wundt_n2", a.wundt.n2, "1",
                      "Wundt N2 (novelty where punishment rises; paper 200).", 0, 1e9));
  s.Add(io::DoubleKey("head.wundt_m0", a.wundt.m0, "1", "Wundt M0 (paper -1).", -1e3, 1e3));
  s.Add(io::DoubleKey("head.wundt_m1", a.wundt.m1, "1", "Wundt M1 (paper 1.5).", -1e3, 1e3));
  s.Add(io::DoubleKey("head.wundt_m2", a.wundt.m2, "1", "Wundt M2 (paper 0.5).", -1e3, 1e3));
  s.Add(io::DoubleKey("head.wundt_rho1", a.wundt.rho1, "1", "Wundt rho1 (paper 0.1).", 1e-9, 1e6));
  s.Add(io::DoubleKey("head.wundt_rho2", a.wundt.rho2, "1", "Wundt rho2 (paper 0.1).", 1e-9, 1e6));
  s.Add(io::DoubleKey("head.combined_bias", a.combined_bias, "1",
                      "Bias of the Combined reward R + M + bias (paper -0.5).", -100, 100));
  s.Add(io::BoolKey("head.wundt_calibrate", false,
                    "Set N1, N2 and rho from quantiles of the novelty of a warm-up (uniform "
                    "actions) instead of head.wundt_n1/n2/rho."));
  s.Add(io::IntKey("head.calibration_decisions", a.calibration_decisions, "1",
                   "Warm-up decisions of a calibrating agent (the second half's novelty is used).",
                   4, 100000));
  s.Add(io::DoubleKey("head.calibration_low_quantile", a.calibration.low_quantile, "1",
                      "Novelty quantile that sets N1.", 0.001, 0.999));
  s.Add(io::DoubleKey("head.calibration_high_quantile", a.calibration.high_quantile, "1",
                      "Novelty quantile that sets N2.", 0.001, 0.999));
  s.Add(io::DoubleKey("head.calibration_sharpness", a.calibration.sharpness, "1",
                      "rho (N2 - N1) of the calibrated curve (15 reproduces the paper's shape).",
                      0.1, 1000));
  AddHeadBaselineKeys(s);
}

void ExpandHead(ExperimentSpec& spec) {
  const io::Config& c = *spec.config;
  if (!c.GetBool("head.enabled")) return;
  ExpandTask(spec, "head", ListValue(c, "head.agents", agents::HeadAgentNames()), [](JobSpec& job) {
    const HeadSchedule s = ReadSchedule(*job.config);
    job.robot = job.config->GetBool("head.opponent") ? "both" : "humanoid";
    job.episodes = s.total();
    job.cost_estimate = static_cast<double>(s.soccer_episodes * s.soccer_decisions +
                                            s.fixed_episodes * s.fixed_decisions +
                                            s.test_positions * s.test_decisions);
  });
}

// Table 2's per-seed figures from one job's curves [position, decision].
struct SeedFigures {
  double cases_within4 = 0.0;    // positions with R > 0.8 after any of actions 1-4
  double cases_at4 = 0.0;        // positions with R > 0.8 after action 4 itself
  double actions_to_mean = 0.0;  // first action whose mean R over positions exceeds the threshold
  bool reached = false;
  VecX mean_curve;
};

constexpr double kLocalisedReward = 0.8;
constexpr int kWithinActions = 4;

SeedFigures Figures(const MatX& curves) {
  SeedFigures f;
  const Eigen::Index decisions = curves.cols();
  for (Eigen::Index p = 0; p < curves.rows(); ++p) {
    bool hit = false;
    for (Eigen::Index d = 0; d < std::min<Eigen::Index>(kWithinActions, decisions); ++d)
      hit = hit || curves(p, d) > kLocalisedReward;
    f.cases_within4 += hit ? 1.0 : 0.0;
    if (decisions >= kWithinActions)
      f.cases_at4 += curves(p, kWithinActions - 1) > kLocalisedReward ? 1.0 : 0.0;
  }
  f.mean_curve = curves.colwise().mean().transpose();
  f.actions_to_mean = static_cast<double>(decisions + 1);  // never: counts as one past the end
  for (Eigen::Index d = 0; d < decisions; ++d) {
    if (f.mean_curve[d] > kLocalisedReward) {
      f.actions_to_mean = static_cast<double>(d + 1);
      f.reached = true;
      break;
    }
  }
  return f;
}

const MatX* FindCurves(const JobResults& r) {
  for (const auto& [name, m] : r.matrices)
    if (name == io::layout::kCurvesReward) return &m;
  return nullptr;
}

// Paper's Table 2 (docs/methods.md), for comparison only.
struct PaperRow {
  const char* cases;
  const char* actions;
  const char* improvement;
};
PaperRow PaperValues(const std::string& agent) {
  if (agent == "uniform") return {"10", "18", "-"};
  if (agent == "motivated") return {"10", ">20", "-11%"};
  if (agent == "rl") return {"13", "3", "+12%"};
  if (agent == "combined") return {"13", "3", "+11%"};
  return {"-", "-", "-"};
}

// Where the agents' novelty falls on their Wundt curve, in training and in the kidnapped test:
// per job the mean over the phase's episodes of each episode's novelty quantiles, the share of
// its decisions below N1 and its mean motivation; then mean and 95% CI over seeds. Agents without
// a novelty model (uniform, rl, the baselines) have no rows.
SummaryTable HeadNoveltySummary(const ExperimentSpec& experiment, const JobResultsView& results) {
  static constexpr std::array<const char*, 5> kFigures = {
      "novelty_p05", "novelty_p50", "novelty_p95", "novelty_below_n1_fraction", "mean_motivation"};
  SummaryTable summary;
  summary.name = "head_novelty";
  summary.title =
      "head: novelty per decision (quantiles within an episode, mean over the phase's episodes), "
      "share of decisions below Wundt N1 and mean motivation M, mean ± 95% CI over seeds";
  auto [labels, members] = GroupJobsWithEpisodes(experiment, results, "head");
  std::vector<std::string> group, phase;
  std::vector<std::int64_t> seeds;
  std::vector<std::vector<double>> means(kFigures.size()), cis(kFigures.size());
  for (const std::string& label : labels) {
    for (const char* wanted : {"train", "test"}) {
      std::vector<std::vector<double>> per_job(kFigures.size());
      for (const std::size_t i : members[label]) {
        std::vector<double> sum(kFigures.size(), 0.0);
        std::vector<int> count(kFigures.size(), 0);
        for (const tasks::EpisodeRecord& e : results[i].episodes) {
          if (e.phase != wanted) continue;
          for (const auto& [name, value] : e.measurements) {
            for (std::size_t f = 0; f < kFigures.size(); ++f) {
              if (name == kFigures[f] && std::isfinite(value)) {
                sum[f] += value;
                ++count[f];
              }
            }
          }
        }
        for (std::size_t f = 0; f < kFigures.size(); ++f)
          if (count[f] > 0) per_job[f].push_back(sum[f] / count[f]);
      }
      if (per_job[1].empty()) continue;  // no novelty model
      group.push_back(label);
      phase.push_back(wanted);
      seeds.push_back(static_cast<std::int64_t>(per_job[1].size()));
      for (std::size_t f = 0; f < kFigures.size(); ++f) {
        const MeanCi stat = MeanWithCi(per_job[f]);
        means[f].push_back(stat.count ? stat.mean : std::nan(""));
        cis[f].push_back(stat.count ? stat.half_width : std::nan(""));
      }
    }
  }
  summary.table.columns = {{"group", group}, {"phase", phase}, {"seeds", seeds}};
  for (std::size_t f = 0; f < kFigures.size(); ++f) {
    summary.table.columns.push_back({std::string(kFigures[f]) + "_mean", means[f]});
    summary.table.columns.push_back({std::string(kFigures[f]) + "_ci95", cis[f]});
  }
  return summary;
}

void AddHeadSummaries(const ExperimentSpec& experiment, const JobResultsView& results,
                      std::vector<SummaryTable>& tables) {
  std::vector<std::string> labels;
  std::map<std::string, std::vector<std::size_t>> members;
  std::map<std::string, std::string> agent_of;
  for (std::size_t i = 0; i < experiment.jobs.size(); ++i) {
    const JobSpec& job = experiment.jobs[i];
    if (job.task != "head" || !FindCurves(results[i])) continue;
    const std::string label = GroupLabel(job);
    if (!members.count(label)) labels.push_back(label);
    members[label].push_back(i);
    agent_of[label] = job.agent;
  }
  if (labels.empty()) return;
  // The Uniform job of the same seed and sweep point, for the paired improvement.
  const auto uniform_of = [&](const JobSpec& job) -> const MatX* {
    for (std::size_t i = 0; i < experiment.jobs.size(); ++i) {
      const JobSpec& other = experiment.jobs[i];
      if (other.task == "head" && other.agent == "uniform" && other.seed_index == job.seed_index &&
          other.sweep_point == job.sweep_point) {
        return FindCurves(results[i]);
      }
    }
    return nullptr;
  };

  std::vector<std::string> group, paper_cases, paper_actions, paper_improvement;
  std::vector<std::int64_t> seeds, reached;
  std::vector<double> cases_at4_mean, cases_at4_ci;
  std::vector<double> cases_mean, cases_ci, actions_mean, actions_ci, improvement_mean,
      improvement_ci;
  std::vector<std::string> curve_group;
  std::vector<std::int64_t> curve_action, curve_seeds;
  std::vector<double> curve_mean, curve_lo, curve_hi;
  for (const std::string& label : labels) {
    std::vector<double> cases, cases_at4, actions, improvements;
    std::vector<VecX> curves;
    std::int64_t reached_count = 0;
    for (const std::size_t i : members[label]) {
      const JobSpec& job = experiment.jobs[i];
      const SeedFigures f = Figures(*FindCurves(results[i]));
      cases.push_back(f.cases_within4);
      cases_at4.push_back(f.cases_at4);
      actions.push_back(f.actions_to_mean);
      reached_count += f.reached ? 1 : 0;
      curves.push_back(f.mean_curve);
      const MatX* uniform = uniform_of(job);
      if (job.agent != "uniform" && uniform && uniform->cols() == f.mean_curve.size()) {
        // Ratio of the mean R over all test decisions: a per-action ratio would divide by the
        // near-zero reward of a robot that has just been kidnapped.
        const double base = uniform->mean();
        improvements.push_back(base > 0 ? 100.0 * (f.mean_curve.mean() - base) / base
                                        : std::nan(""));
      } else {
        improvements.push_back(std::nan(""));
      }
    }
    const MeanCi c4 = MeanWithCi(cases_at4);
    cases_at4_mean.push_back(c4.mean);
    cases_at4_ci.push_back(c4.half_width);
    const MeanCi c = MeanWithCi(cases), a = MeanWithCi(actions), m = MeanWithCi(improvements);
    group.push_back(label);
    seeds.push_back(static_cast<std::int64_t>(members[label].size()));
    reached.push_back(reached_count);
    cases_mean.push_back(c.mean);
    cases_ci.push_back(c.half_width);
    actions_mean.push_back(a.mean);
    actions_ci.push_back(a.half_width);
    improvement_mean.push_back(m.count ? m.mean : std::nan(""));
    improvement_ci.push_back(m.count ? m.half_width : std::nan(""));
    const PaperRow paper = PaperValues(agent_of[label]);
    paper_cases.push_back(paper.cases);
    paper_actions.push_back(paper.actions);
    paper_improvement.push_back(paper.improvement);

    const Eigen::Index decisions = curves.front().size();
    for (Eigen::Index d = 0; d < decisions; ++d) {
      std::vector<double> values;
      for (const VecX& curve : curves)
        if (curve.size() == decisions) values.push_back(curve[d]);
      // R lies in [0, 1]: a percentile bootstrap interval stays inside it (a Student-t one need
      // not).
      const Interval r =
          Bootstrap(values, SeedStatistic::kMean,
                    DeriveSeed(HashString(label), "head_curve", static_cast<std::uint64_t>(d)));
      curve_group.push_back(label);
      curve_action.push_back(d + 1);
      curve_seeds.push_back(r.count);
      curve_mean.push_back(r.value);
      curve_lo.push_back(r.lo);
      curve_hi.push_back(r.hi);
    }
  }
  SummaryTable table2;
  table2.name = "head_table2";
  table2.title =
      "head: Table 2, kidnapped-robot test, mean ± 95% CI over seeds (cases: positions with R > "
      "0.8 after any of actions 1-4, cases_r08_at4: after action 4 itself; actions: first action "
      "whose mean R over positions exceeds 0.8, a seed that never "
      "does counts as "
      "test_decisions + 1, seeds_reached says how many did; improvement: mean R over all test "
      "decisions vs the same "
      "seed's Uniform job, %); paper_* are the paper's values";
  table2.table.columns = {{"group", group},
                          {"seeds", seeds},
                          {"cases_r08_within4_mean", cases_mean},
                          {"cases_r08_within4_ci95", cases_ci},
                          {"cases_r08_at4_mean", cases_at4_mean},
                          {"cases_r08_at4_ci95", cases_at4_ci},
                          {"paper_cases", paper_cases},
                          {"actions_to_mean_r08_mean", actions_mean},
                          {"actions_to_mean_r08_ci95", actions_ci},
                          {"seeds_reached", reached},
                          {"paper_actions", paper_actions},
                          {"improvement_over_uniform_pct_mean", improvement_mean},
                          {"improvement_over_uniform_pct_ci95", improvement_ci},
                          {"paper_improvement", paper_improvement}};
  tables.push_back(std::move(table2));

  SummaryTable curve;
  curve.name = "head_curve";
  curve.title =
      "head: Fig. 2, mean R over the test positions after each action, mean over seeds with a "
      "percentile bootstrap "
      "95% interval";
  curve.table.columns = {{"group", curve_group},       {"action", curve_action},
                         {"seeds", curve_seeds},       {"reward_mean", curve_mean},
                         {"reward_mean_lo", curve_lo}, {"reward_mean_hi", curve_hi}};
  tables.push_back(std::move(curve));
  SummaryTable novelty = HeadNoveltySummary(experiment, results);
  if (novelty.table.rows() > 0) tables.push_back(std::move(novelty));
}

}  // namespace

TaskKind HeadTaskKind() {
  TaskKind kind;
  kind.name = "head";
  kind.add_keys = AddHeadKeys;
  kind.expand = ExpandHead;
  kind.make_job = [](const JobSpec& job, const ExperimentSpec& experiment, const FinishedJobs&) {
    return std::unique_ptr<Job>(std::make_unique<HeadJob>(job, experiment));
  };
  kind.make_env = [](const JobSpec& job, const ExperimentSpec& experiment) {
    // As HeadJob builds its env_.
    std::shared_ptr<const sim::WorldSpec> world = WorldFor(job, experiment);
    const tasks::HeadTaskParams task = TunedTaskParams(*job.config, *world);
    return std::unique_ptr<tasks::Env>(
        std::make_unique<tasks::HeadEnv>(world, task, ReadSchedule(*job.config)));
  };
  kind.add_summaries = AddHeadSummaries;
  kind.summary_matrices = {io::layout::kCurvesReward};
  kind.progress_signal = {
      "mean R", [](const JobSpec&, const tasks::EpisodeRecord& e) { return e.mean_reward; }};
  return kind;
}

}  // namespace headstart::farm
