// The dribble farm kind: job expansion (experts first, learners depending on the expert of their
// seed, scratch on none, sweep axes a job does not read not multiplying it), the expert handed over
// from finished results or an earlier results.h5 (with errors naming the key), and save -> load ->
// next episode equal to an uninterrupted run bit for bit.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "farm/experiment.hpp"
#include "farm/jobs.hpp"
#include "io/config.hpp"
#include "io/h5.hpp"
#include "process_dir.hpp"

namespace headstart::farm {
namespace {

namespace fs = std::filesystem;

std::string WriteIni(const std::string& name, const std::string& text) {
  const fs::path path = ProcessDir() / name;
  std::ofstream(path) << text;
  return path.string();
}

ExperimentSpec Build(const std::string& ini, const std::vector<std::string>& sets = {}) {
  auto config = std::make_shared<const io::Config>(io::LoadConfig(ExperimentSchema(), {ini}, sets));
  return BuildExperiment(config);
}

const std::string kBase =
    "[run]\nseeds = 2\n[dribble]\nenabled = true\nepisode_seconds = 4\nexpert_episodes = 2\n"
    "eval_episodes = 2\nepisodes = 3\nblock = 2\nstarts = easy\n";

TEST(DribbleExpand, ExpertsFirstLearnersDependOnTheirSeedsExpert) {
  const ExperimentSpec spec = Build(WriteIni(
      "expand.ini", kBase + "[sweep]\ndribble.beta = 0.25, 1\ndribble.expert = fsm, rl\n"));
  std::vector<std::string> ids;
  for (const auto& job : spec.jobs) ids.push_back(job.id);
  // 2 experts + scratch (reads no expert) + qinit x 2 experts + imitative x 2 betas x 2 experts
  // = 9 per seed.
  ASSERT_EQ(spec.jobs.size(), 18u);
  EXPECT_EQ(ids[0], "dribble-fsm-s00");
  EXPECT_EQ(ids[3], "dribble-rl-s01");
  const JobSpec* imitative = spec.FindJob("dribble-imitative-beta=1-expert=rl-s01");
  ASSERT_NE(imitative, nullptr);
  EXPECT_EQ(imitative->depends_on, (std::vector<std::string>{"dribble-rl-s01"}));
  // Random streams follow the former id format (results do not depend on how ids are written);
  // an expert drops the swept keys it ignores from both.
  EXPECT_EQ(imitative->stream_key, "dribble-imitative-beta1-expertrl-s01");
  EXPECT_EQ(spec.FindJob("dribble-rl-s01")->stream_key, "dribble-rl-s01");
  const JobSpec* scratch = spec.FindJob("dribble-scratch-s00");
  ASSERT_NE(scratch, nullptr);
  EXPECT_TRUE(scratch->depends_on.empty());
  EXPECT_EQ(scratch->stream_key, "dribble-scratch-s00");
  EXPECT_EQ(spec.FindJob("dribble-scratch-expert=fsm-s00"), nullptr);
  const JobSpec* qinit = spec.FindJob("dribble-qinit-expert=rl-s00");
  ASSERT_NE(qinit, nullptr);
  EXPECT_EQ(qinit->depends_on, (std::vector<std::string>{"dribble-rl-s00"}));
  EXPECT_EQ(spec.FindJob("dribble-qinit-beta=0.25-expert=fsm-s00"), nullptr);
  // Dependencies point backwards.
  for (std::size_t i = 0; i < spec.jobs.size(); ++i) {
    for (const auto& dep : spec.jobs[i].depends_on) {
      bool before = false;
      for (std::size_t j = 0; j < i; ++j) before = before || spec.jobs[j].id == dep;
      EXPECT_TRUE(before) << spec.jobs[i].id;
    }
  }
}

TEST(DribbleExpand, TransferTakesTheOtherRobotsExpert) {
  const ExperimentSpec spec = Build(
      WriteIni("transfer.ini", kBase + "agents = rl, imitative\nexpert = rl\nexpert_robot = other\n"
                                       "[sweep]\ndribble.robot = robosapien, humanoid\n"));
  const JobSpec* learner = spec.FindJob("dribble-imitative-robot=robosapien-s00");
  ASSERT_NE(learner, nullptr);
  EXPECT_EQ(learner->depends_on, (std::vector<std::string>{"dribble-rl-robot=humanoid-s00"}));
  EXPECT_EQ(learner->robot, "robosapien");
}

TEST(DribbleExpand, ScratchAloneNeedsNoExpert) {
  const ExperimentSpec spec = Build(WriteIni("scratch.ini", kBase + "agents = scratch\n"
                                                                    "[sweep]\n"
                                                                    "dribble.expert = fsm, rl\n"
                                                                    "dribble.fsm_values = "
                                                                    "on_policy, off_policy\n"));
  ASSERT_EQ(spec.jobs.size(), 2u);  // one per seed: the expert keys do not multiply it
  EXPECT_EQ(spec.jobs[0].id, "dribble-scratch-s00");
  EXPECT_TRUE(spec.jobs[0].depends_on.empty());
}

TEST(DribbleExpand, BadExpertChoicesNameTheKey) {
  try {
    Build(WriteIni("noexpert.ini", kBase + "agents = scratch, imitative\n"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("dribble.expert"), std::string::npos) << e.what();
  }
  try {
    Build(WriteIni("other.ini", kBase + "expert_robot = other\n"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("dribble.expert_robot"), std::string::npos) << e.what();
  }
}

TEST(DribbleExpertFile, MissingFileOrJobIsAnInputErrorNamingTheKey) {
  const std::string ini = WriteIni("file.ini", kBase + "agents = imitative\nexpert = file\n");
  // Refused when the config is read (or, at the latest, when the job is made).
  try {
    const ExperimentSpec missing_file = Build(
        ini, {"dribble.expert_file=/nonexistent/results.h5", "dribble.expert_job=dribble-fsm-s00"});
    MakeJob(missing_file.jobs.front(), missing_file, {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("dribble.expert_file"), std::string::npos) << e.what();
  }
  // A real results file without that job.
  const fs::path results = ProcessDir() / "empty_results.h5";
  {
    io::H5File file(results.string(), io::H5File::Mode::kCreate);
    file.SetAttribute("/", "format_version", std::int64_t{1});
    file.CreateGroup("/jobs");
    file.Close();
  }
  // Refused when the config is read (or, at the latest, when the job is made).
  try {
    const ExperimentSpec missing_job = Build(
        ini, {"dribble.expert_file=" + results.string(), "dribble.expert_job=dribble-fsm-s07"});
    MakeJob(missing_job.jobs.front(), missing_job, {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("dribble.expert_job"), std::string::npos) << e.what();
  }
}

TEST(DribbleExpertFile, AFileThatIsNoResultsFileIsRefusedNamingTheKey) {
  const std::string ini = WriteIni("file2.ini", kBase + "agents = imitative\nexpert = file\n");
  const fs::path foreign = ProcessDir() / "foreign.h5";
  {
    io::H5File file(foreign.string(), io::H5File::Mode::kCreate);
    file.CreateGroup("/jobs/dribble-fsm-s00/q");
    file.Close();
  }
  // Refused when the config is read (or, at the latest, when the job is made).
  try {
    const ExperimentSpec spec = Build(
        ini, {"dribble.expert_file=" + foreign.string(), "dribble.expert_job=dribble-fsm-s00"});
    MakeJob(spec.jobs.front(), spec, {});
    FAIL();
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("dribble.expert_file"), std::string::npos) << message;
    EXPECT_NE(message.find("not a headstart results file"), std::string::npos) << message;
  }
}

TEST(DribbleEdges, BadEdgesAreReportedInTheKeysUnitWithFileAndLine) {
  const std::string ini = WriteIni("edges.ini", kBase + "ball_bearing_edges = -180, 45, 15, 180\n");
  try {
    const ExperimentSpec spec = Build(ini);
    MakeJob(spec.jobs.front(), spec, {});
    FAIL();
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("edges.ini:11: dribble.ball_bearing_edges"), std::string::npos)
        << message;
    EXPECT_NE(message.find("edge 3 (15) is not above edge 2 (45)"), std::string::npos) << message;
    EXPECT_NE(message.find("(deg)"), std::string::npos) << message;
  }
  const std::string one = WriteIni("edge1.ini", kBase + "ball_distance_edges = 0.5\n");
  try {
    const ExperimentSpec spec = Build(one);
    MakeJob(spec.jobs.front(), spec, {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("edge1.ini:11"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("1 edge: allowed at least two"), std::string::npos)
        << e.what();
  }
}

// A decision or macro rate that is no whole number of physics steps is refused when the config is
// read (it used to be rounded to another rate, 60 Hz at 30 Hz physics to 30 Hz), naming both keys,
// their values and origins and the nearest allowed rates, with the values of a --set or [sweep].
TEST(DribbleRates, ARateThatIsNoWholeNumberOfPhysicsStepsIsRefusedNamingBothOrigins) {
  const auto refused = [](const std::string& ini, const std::vector<std::string>& sets) {
    try {
      Build(ini, sets);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    ADD_FAILURE() << "accepted: " << ini;
    return std::string();
  };
  const std::string ini = WriteIni("rates.ini", kBase);
  std::string m = refused(ini, {"physics.hz=30", "dribble.decision_hz=60"});
  EXPECT_EQ(m.rfind("--set: dribble.decision_hz = 60 (--set) exceeds physics.hz = 30 (--set)", 0),
            0u)
      << m;
  EXPECT_NE(m.find("allowed physics.hz / n for a whole number n >= 1"), std::string::npos) << m;
  EXPECT_NE(m.find("the nearest 30 Hz (1 step)"), std::string::npos) << m;
  m = refused(ini, {"physics.hz=100", "dribble.decision_hz=7"});
  EXPECT_EQ(m.rfind("--set: dribble.decision_hz = 7 (--set) is not a whole number of physics "
                    "steps at physics.hz = 100 (--set) (14.2857 steps per period; it would run at "
                    "7.14285714286 Hz)",
                    0),
            0u)
      << m;
  EXPECT_NE(m.find("the nearest 7.14285714286 Hz (14 steps) and 6.66666666667 Hz (15 steps)"),
            std::string::npos)
      << m;
  // From a file, physics.hz at its default.
  const std::string macro = WriteIni("macro.ini", kBase + "actions = macro\nmacro_hz = 7\n");
  m = refused(macro, {});
  EXPECT_EQ(m.rfind(macro + ":12: dribble.macro_hz = 7 (" + macro +
                        ":12) is not a whole number of physics steps at physics.hz = 240 (default)",
                    0),
            0u)
      << m;
  // A rate left at its default is blamed where physics.hz came from; macro_hz only counts for
  // macro-actions (primitives never read it).
  m = refused(ini, {"physics.hz=100", "dribble.actions=macro"});
  EXPECT_EQ(m.rfind("--set: dribble.macro_hz = 8 (default) is not a whole number of physics steps "
                    "at physics.hz = 100 (--set)",
                    0),
            0u)
      << m;
  EXPECT_NO_THROW(Build(ini, {"physics.hz=100", "dribble.decision_hz=4"}));
  EXPECT_NO_THROW(Build(ini, {"physics.hz=100", "dribble.decision_hz=4", "dribble.actions=macro",
                              "dribble.macro_hz=20"}));
  // 12.5 Hz is a whole 8 steps, but 25-step decisions would end on an update of 1 step.
  m = refused(ini, {"physics.hz=100", "dribble.decision_hz=4", "dribble.actions=macro",
                    "dribble.macro_hz=12.5"});
  EXPECT_EQ(m.rfind("--set: dribble.macro_hz = 12.5 (--set) does not divide the decisions of "
                    "dribble.decision_hz = 4 (--set) at physics.hz = 100 (--set) (25 steps a "
                    "decision, 8 steps a controller update: a decision's last update would be 1 "
                    "step)",
                    0),
            0u)
      << m;
  // Every value of a swept physics.hz is checked.
  const std::string sweep =
      WriteIni("sweep_hz.ini", kBase + "decision_hz = 4\n[sweep]\nphysics.hz = 240, 100, 90\n");
  m = refused(sweep, {});
  EXPECT_EQ(m.rfind(sweep + ":11: dribble.decision_hz = 4 (" + sweep +
                        ":11) is not a whole number of physics steps at physics.hz = 90 (" + sweep +
                        ":13)",
                    0),
            0u)
      << m;
}

// Runs a job to the end and returns its results.
JobResults RunAll(const JobSpec& job, const ExperimentSpec& spec, const FinishedJobs& finished) {
  auto j = MakeJob(job, spec, finished);
  JobResults results;
  for (std::int64_t e = 0; e < job.episodes; ++e) results.episodes.push_back(j->RunEpisode(e));
  j->CollectResults(results);
  return results;
}

const Eigen::MatrixXd& Matrix(const JobResults& r, const std::string& name) {
  for (const auto& [n, m] : r.matrices)
    if (n == name) return m;
  throw std::runtime_error("no matrix " + name);
}

TEST(DribbleJob, SaveLoadThenNextEpisodeEqualsAnUninterruptedRun) {
  const ExperimentSpec spec =
      Build(WriteIni("resume.ini", kBase + "agents = rl\n"), {"run.seeds=1"});
  const JobSpec& job = spec.jobs.front();
  auto whole = MakeJob(job, spec, {});
  std::vector<tasks::EpisodeRecord> uninterrupted;
  for (std::int64_t e = 0; e < job.episodes; ++e) uninterrupted.push_back(whole->RunEpisode(e));

  auto first = MakeJob(job, spec, {});
  first->RunEpisode(0);
  JobState state;
  first->SaveState(state);
  auto resumed = MakeJob(job, spec, {});
  resumed->LoadState(state);
  for (std::int64_t e = 1; e < job.episodes; ++e) {
    const tasks::EpisodeRecord r = resumed->RunEpisode(e);
    EXPECT_EQ(r.decisions, uninterrupted[e].decisions) << e;
    EXPECT_EQ(r.return_value, uninterrupted[e].return_value) << e;
    EXPECT_EQ(r.sim_seconds, uninterrupted[e].sim_seconds) << e;
    EXPECT_EQ(r.measurements, uninterrupted[e].measurements) << e;
  }
  JobResults a, b;
  whole->CollectResults(a);
  resumed->CollectResults(b);
  EXPECT_EQ(Matrix(a, "q/q"), Matrix(b, "q/q"));
  JobState bad;
  bad.matrices.emplace_back("q", Eigen::MatrixXd::Zero(2, 2));
  bad.int_arrays.emplace_back("visits", std::vector<std::int64_t>(2, 0));
  bad.int_arrays.emplace_back("pair_visits", std::vector<std::int64_t>(4, 0));
  EXPECT_THROW(resumed->LoadState(bad), InputError);
}

TEST(DribbleJob, EveryLearnerGetsTheSameExpertAndCannotChangeIt) {
  const ExperimentSpec spec =
      Build(WriteIni("share.ini", kBase + "agents = fsm, qinit, imitative\n"), {"run.seeds=1"});
  ASSERT_EQ(spec.jobs.size(), 3u);
  const JobResults expert = RunAll(spec.jobs[0], spec, {});
  const Eigen::MatrixXd q_before = Matrix(expert, "q/q");
  FinishedJobs finished{{spec.jobs[0].id, &expert}};
  const JobResults qinit = RunAll(spec.jobs[1], spec, finished);
  const JobResults imitative = RunAll(spec.jobs[2], spec, finished);
  EXPECT_EQ(Matrix(expert, "q/q"), q_before);  // the finished expert's results are untouched
  for (const JobResults* r : {&qinit, &imitative}) {
    bool named = false;
    for (const auto& [object, name, value] : r->attributes) {
      if (name == "expert") named = std::get<std::string>(value) == spec.jobs[0].id;
    }
    EXPECT_TRUE(named);
  }
  // The imitative learner's first decision of a new state follows the expert: weight 1.
  const auto& m = imitative.episodes.front().measurements;
  bool found = false;
  for (const auto& [name, value] : m) {
    if (name == "expert_weight_mean") {
      found = true;
      EXPECT_GT(value, 0.0);
      EXPECT_LE(value, 1.0);
    }
  }
  EXPECT_TRUE(found);
}

TEST(DribbleJob, DeterministicAcrossRepeats) {
  const ExperimentSpec spec =
      Build(WriteIni("repeat.ini", kBase + "agents = fsm\n"), {"run.seeds=1"});
  const JobResults a = RunAll(spec.jobs[0], spec, {});
  const JobResults b = RunAll(spec.jobs[0], spec, {});
  EXPECT_EQ(Matrix(a, "q/q"), Matrix(b, "q/q"));
  for (std::size_t e = 0; e < a.episodes.size(); ++e)
    EXPECT_EQ(a.episodes[e].return_value, b.episodes[e].return_value);
}

}  // namespace
}  // namespace headstart::farm
