#pragma once
// The names of what a job hands on (to the results file, to the jobs that read it, to checkpoints
// and to policy export), declared once for producer and consumer alike. Paths are relative to the
// job's group /jobs/ID (see README, "Results: results.h5").

namespace headstart::io::layout {

// The episodes table: these fixed columns first, in this order, then the task's measurements.
inline constexpr const char* kEpisodes = "episodes";
inline constexpr const char* kEpisodeColumn = "episode";
inline constexpr const char* kPhaseColumn = "phase";
inline constexpr const char* kDecisionsColumn = "decisions";
inline constexpr const char* kReturnColumn = "return";
inline constexpr const char* kMeanRewardColumn = "mean_reward";
inline constexpr const char* kFinalRewardColumn = "final_reward";
inline constexpr const char* kGoalsColumn = "goals";
inline constexpr const char* kSimSecondsColumn = "sim_seconds";
inline constexpr int kFixedEpisodeColumns = 8;

// Tabular Q of a dribble job (an expert's table is what its learners read).
inline constexpr const char* kQGroup = "q";
inline constexpr const char* kQValues = "q/q";                // [state, action]
inline constexpr const char* kQVisits = "q/visits";           // [state]
inline constexpr const char* kQPairVisits = "q/pair_visits";  // [state * actions + action]
inline constexpr const char* kQValuesName = "q";              // the same, inside kQGroup
inline constexpr const char* kQVisitsName = "visits";

// Fourier linear Q and the novelty model of a head job.
inline constexpr const char* kFourierGroup = "fourier";
inline constexpr const char* kFourierWeights = "fourier/weights";            // [action, feature]
inline constexpr const char* kFourierCoefficients = "fourier/coefficients";  // [feature, dim]
inline constexpr const char* kFourierWeightsName = "weights";
inline constexpr const char* kFourierCoefficientsName = "coefficients";
inline constexpr const char* kNoveltyGroup = "novelty";
inline constexpr const char* kNoveltyWeights = "novelty/weights";
inline constexpr const char* kNoveltyCalibrationSample = "novelty/calibration_sample";

// The head task's test curves: eq. 2 reward after each decision [test position, decision].
inline constexpr const char* kCurvesReward = "curves/reward";

// Attributes of the value groups (kQGroup, kFourierGroup).
inline constexpr const char* kStateEncodingAttribute = "state_encoding";  // learn::EncodingText
inline constexpr const char* kActionsAttribute = "actions";               // comma-separated names
inline constexpr const char* kRobotAttribute = "robot";

}  // namespace headstart::io::layout
