#include "farm/experiment.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "agents/dribble_agents.hpp"
#include "agents/head_agents.hpp"
#include "core/error.hpp"
#include "farm/job_world.hpp"

namespace headstart::farm {
namespace {

// A config file for one load, removed again however the load ends. ctest runs each test in its
// own process, in parallel: one file per process.
struct TempConfig {
  TempConfig(const std::string& name, const std::string& text)
      : path(std::filesystem::temp_directory_path() /
             ("headstart_experiment_test_" + name + "_" + std::to_string(getpid()) + ".ini")) {
    std::ofstream(path) << text;
  }
  ~TempConfig() {
    std::error_code ignored;
    std::filesystem::remove(path, ignored);
  }
  TempConfig(const TempConfig&) = delete;
  TempConfig& operator=(const TempConfig&) = delete;
  std::filesystem::path path;
};

ExperimentSpec Build(const std::string& text, const std::vector<std::string>& sets = {}) {
  std::vector<std::string> all = sets;
  all.push_back(std::string("run.assets=") + HEADSTART_SOURCE_DIR + "/assets");
  const TempConfig file("build", text);
  auto config = std::make_shared<const io::Config>(
      io::LoadConfig(ExperimentSchema(), {file.path.string()}, all));
  return BuildExperiment(config);
}

TEST(Experiment, ExpandsAgentsTimesSeedsWithReadableIds) {
  const ExperimentSpec spec =
      Build("[run]\nseeds = 2\n[scripted]\nenabled = true\nagents = chase, wander\n");
  ASSERT_EQ(spec.jobs.size(), 4u);
  EXPECT_EQ(spec.jobs[0].id, "scripted-chase-s00");
  EXPECT_EQ(spec.jobs[1].id, "scripted-chase-s01");
  EXPECT_EQ(spec.jobs[3].id, "scripted-wander-s01");
  EXPECT_EQ(spec.total_episodes(), 4 * 4);
}

TEST(Experiment, ExpertFilesAreFoundInTheWorkingDirectoryThenInTheAssets) {
  namespace fs = std::filesystem;
  const fs::path root =
      fs::temp_directory_path() / ("headstart_resolve_" + std::to_string(getpid()));
  fs::remove_all(root);
  fs::create_directories(root / "assets" / "demos");
  fs::create_directories(root / "work" / "demos");
  std::ofstream(root / "assets" / "demos" / "both.h5") << "x";
  std::ofstream(root / "assets" / "demos" / "assets_only.h5") << "x";
  std::ofstream(root / "work" / "demos" / "both.h5") << "x";
  const fs::path before = fs::current_path();
  fs::current_path(root / "work");
  const auto resolved = [&](const std::string& path) {
    const io::Config c =
        io::LoadConfig(ExperimentSchema(), {},
                       {"run.assets=" + (root / "assets").string(), "dribble.expert_file=" + path});
    return ResolveInputFile(c, "dribble.expert_file");
  };
  EXPECT_EQ(resolved("demos/both.h5"), "demos/both.h5");  // the working directory first
  EXPECT_EQ(resolved("demos/assets_only.h5"), (root / "assets" / "demos/assets_only.h5").string());
  EXPECT_EQ(resolved("demos/none.h5"), "demos/none.h5");  // for the reader's message
  EXPECT_EQ(resolved("/abs/none.h5"), "/abs/none.h5");
  EXPECT_EQ(resolved(""), "");
  fs::current_path(before);
  fs::remove_all(root);
}

TEST(Experiment, RunCheckpointAndTaskSwitchKeysAreNoSweepAxes) {
  for (const std::string axis :
       {"sweep.run.seed=1,2", "sweep.run.seeds=1,3", "sweep.run.name=a,b", "sweep.run.threads=1,2",
        "sweep.checkpoint.episodes=1,2", "sweep.scripted.agents=chase",
        "sweep.scripted.enabled=true,false", "sweep.head.agents=rl", "sweep.dribble.enabled=true",
        "sweep.duel.agents=fsm"}) {
    try {
      (void)Build("[scripted]\nenabled = true\n", {axis});
      ADD_FAILURE() << axis << " was accepted";
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find("cannot be swept"), std::string::npos)
          << error.what();
    }
  }
}

// A grid that multiplies to more jobs than kMaxJobs is refused before a point is built (it ran
// out of memory, in the dry run too); one at a time, the same axes are a few hundred points.
TEST(Experiment, AGridBeyondTheJobLimitIsRefusedBeforeItIsBuilt) {
  std::string values;
  for (int v = 1; v <= 100; ++v) {
    if (v > 1) values += ',';
    values += std::to_string(v);
  }
  const std::vector<std::string> axes = {"sweep.scripted.episodes=" + values,
                                         "sweep.scripted.episode_seconds=" + values,
                                         "sweep.physics.solver_iterations=" + values};
  try {
    (void)Build("[scripted]\nenabled = true\n", axes);
    ADD_FAILURE() << "a grid of 1e6 points x 2 agents was accepted";
  } catch (const InputError& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find("scripted makes over 100000 sweep points (physics.solver_iterations (100) "
                        "x scripted.episode_seconds (100) x scripted.episodes (100)) x 2 agents x "
                        "run.seeds = 1 (default)"),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("allowed at most 100000 jobs"), std::string::npos) << what;
  }
  std::vector<std::string> one_at_a_time = axes;
  one_at_a_time.push_back("run.sweep_design=one_at_a_time");
  EXPECT_EQ(Build("[scripted]\nenabled = true\n", one_at_a_time).jobs.size(), 2u * 298u);
}

// The limit is the experiment's: a task's grid counts the jobs of the tasks expanded before it
// (dribble's grid is built on a copy of the experiment without them).
TEST(Experiment, TheJobLimitCountsTheOtherTasksJobs) {
  std::string betas;
  for (int v = 1; v <= 50000; ++v) {
    if (v > 1) betas += ',';
    betas += std::to_string(v) + "e-5";
  }
  try {
    (void)Build(
        "[run]\nseeds = 2\n[scripted]\nenabled = true\nagents = chase\n[dribble]\n"
        "enabled = true\nagents = scratch\n",
        {"sweep.dribble.beta=" + betas});
    ADD_FAILURE() << "100 000 dribble jobs beside 2 scripted ones were accepted";
  } catch (const InputError& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find("dribble makes 50000 sweep points (dribble.beta (50000)) x 1 agents x "
                        "run.seeds = 2 ("),
              std::string::npos)
        << what.substr(0, 400);
    EXPECT_NE(what.find("beside 2 jobs of other tasks"), std::string::npos) << what.substr(0, 400);
  }
}

TEST(Experiment, ASweepOverTheExtraRobotsGivesEachPointItsWorld) {
  const ExperimentSpec spec = Build(
      "[scripted]\nenabled = true\nagents = chase\n[sweep]\nrobots.extra = \"\", "
      "\"robosapien 1 1 0 0\"\n");
  ASSERT_EQ(spec.jobs.size(), 2u);
  EXPECT_TRUE(WorldFor(spec.jobs[0], spec)->extra_robots.empty());
  ASSERT_EQ(WorldFor(spec.jobs[1], spec)->extra_robots.size(), 1u);
}

TEST(Experiment, SetRunSeedsShrinksTheExperiment) {
  const ExperimentSpec spec =
      Build("[run]\nseeds = 20\n[scripted]\nenabled = true\nagents = chase\n", {"run.seeds=3"});
  EXPECT_EQ(spec.jobs.size(), 3u);
}

TEST(Experiment, SweepOverASharedSectionMultipliesJobsAndNamesThePoint) {
  const ExperimentSpec spec = Build(
      "[scripted]\nenabled = true\nagents = chase\n[sweep]\nphysics.solver_iterations = 5, 20\n");
  ASSERT_EQ(spec.jobs.size(), 2u);
  EXPECT_EQ(spec.jobs[0].id, "scripted-chase-solver_iterations=5-s00");
  EXPECT_EQ(spec.jobs[1].id, "scripted-chase-solver_iterations=20-s00");
  EXPECT_EQ(spec.jobs[1].config->GetInt("physics.solver_iterations"), 20);
}

TEST(Experiment, OneAtATimeSweepVariesEachAxisAloneAroundTheFirstValues) {
  const std::string ini =
      "[scripted]\nenabled = true\nagents = chase\n[sweep]\nphysics.solver_iterations = 5, "
      "10, 20\nfield.ball_mass = 0.1, 0.3\n";
  std::vector<std::string> points;
  for (const JobSpec& job : Build(ini, {"run.sweep_design=one_at_a_time"}).jobs) {
    std::string point;
    for (const auto& [key, value] : job.sweep_point) point += key + "=" + value + " ";
    points.push_back(point);
  }
  // The baseline (first values), then every other value of one axis: 1 + 2 + 1, not 3 x 2.
  EXPECT_EQ(points, (std::vector<std::string>{
                        "field.ball_mass=0.1 physics.solver_iterations=5 ",
                        "field.ball_mass=0.1 physics.solver_iterations=10 ",
                        "field.ball_mass=0.1 physics.solver_iterations=20 ",
                        "field.ball_mass=0.3 physics.solver_iterations=5 ",
                    }));
  EXPECT_EQ(Build(ini).jobs.size(), 6u);  // grid, the default
}

TEST(JobIds, SeparateKeyAndValueAndEncodeUnsafeBytes) {
  EXPECT_EQ(JobId("dribble", "fsm", {}, 0), "dribble-fsm-s00");
  EXPECT_EQ(JobId("dribble", "imitative", {{"dribble.beta", "0.5"}, {"dribble.expert", "fsm"}}, 3),
            "dribble-imitative-beta=0.5-expert=fsm-s03");
  EXPECT_EQ(JobId("head", "rl", {{"head.wundt_m0", "-0.5"}, {"head.alpha", "1e+3"}}, 12),
            "head-rl-wundt_m0=-0.5-alpha=1e+3-s12");
  // Nothing that a file name, an HDF5 path, --record's JOB:EPISODES or a shell pattern reads.
  EXPECT_EQ(JobId("dribble", "fsm", {{"dribble.expert_file", "runs/a b=c%:*?[x]"}}, 0),
            "dribble-fsm-expert_file=runs%2Fa%20b%3Dc%25%3A%2A%3F%5Bx%5D-s00");
  // Two swept keys of one name keep their sections.
  EXPECT_EQ(JobId("scripted", "chase", {{"humanoid.latency", "0"}, {"robosapien.latency", "1"}}, 0),
            "scripted-chase-humanoid.latency=0-robosapien.latency=1-s00");
}

TEST(JobIds, DifferentPointsNeverShareAnId) {
  using Point = std::vector<std::pair<std::string, std::string>>;
  // Pairs the former format (keyvalue, '-' as 'm', other bytes dropped) ran together.
  EXPECT_NE(JobId("t", "a", {{"s.x", "a-y=b"}}, 0),
            JobId("t", "a", {{"s.x", "a"}, {"s.y", "b"}}, 0));
  EXPECT_NE(JobId("t", "a", {{"s.x", "a-y"}}, 0), JobId("t", "a", {{"s.x", "a"}, {"s.y", ""}}, 0));
  EXPECT_NE(JobId("t", "a", {{"s.x", "-1"}}, 0), JobId("t", "a", {{"s.x", "m1"}}, 0));
  EXPECT_NE(JobId("t", "a", {{"s.x", "1/2"}}, 0), JobId("t", "a", {{"s.x", "12"}}, 0));
  EXPECT_NE(JobId("t", "a", {{"s.x1", "2"}}, 0), JobId("t", "a", {{"s.x", "12"}}, 0));
  EXPECT_NE(JobId("t", "a", {{"s.x", "1-s01"}}, 0), JobId("t", "a", {{"s.x", "1"}}, 1));
  // Every point of up to two of three keys over values full of separators and escapes: one id
  // each.
  const std::vector<std::string> values = {"",    "a",   "b",   "-",   "=",     "%",    "%3D",
                                           "a-b", "a=b", "y=b", "a-y", "a-y=b", "-y=",  "m1",
                                           "-1",  "1/2", "12",  "a b", "s01",   "1-s01"};
  const std::vector<std::string> keys = {"s.x", "s.y", "s.x_y"};
  std::vector<Point> points = {{}};
  for (const auto& k1 : keys) {
    for (const auto& v1 : values) {
      points.push_back({{k1, v1}});
      for (const auto& k2 : keys) {
        if (k2 == k1) continue;
        for (const auto& v2 : values) points.push_back({{k1, v1}, {k2, v2}});
      }
    }
  }
  std::map<std::string, std::pair<Point, std::int64_t>> seen;
  for (const Point& point : points) {
    for (std::int64_t seed : {0, 1}) {
      const std::string id = JobId("t", "a", point, seed);
      const auto [at, inserted] = seen.emplace(id, std::make_pair(point, seed));
      EXPECT_TRUE(inserted) << id;
      EXPECT_EQ(id.find_first_of("/ :*?[]\\"), std::string::npos) << id;
    }
  }
  EXPECT_EQ(seen.size(), 2 * (1 + 3 * 20 + 3 * 20 * 2 * 20));
}

TEST(JobIds, TasksAgentsAndKeysHoldNoSeparator) {
  // What DifferentPointsNeverShareAnId relies on for the ids BuildExperiment makes.
  for (const io::KeySpec& key : ExperimentSchema().keys())
    EXPECT_EQ(key.name.find_first_of("-="), std::string::npos) << key.name;
  for (const auto* names : {&agents::DribbleAgentNames(), &agents::HeadAgentNames()})
    for (const std::string& agent : *names)
      EXPECT_EQ(agent.find_first_of("-="), std::string::npos) << agent;
  const ExperimentSpec spec = Build(
      "[run]\nseeds = 1\n[scripted]\nenabled = true\n[head]\nenabled = true\n"
      "[dribble]\nenabled = true\n[duel]\nenabled = true\n");
  for (const JobSpec& job : spec.jobs) {
    EXPECT_EQ((job.task + job.agent).find_first_of("-="), std::string::npos) << job.id;
    EXPECT_EQ(job.id, job.task + "-" + job.agent + "-s00");
  }
}

TEST(JobIds, RandomStreamsKeepTheFormerIdFormat) {
  // The stream key is what HashString seeds a job's streams from: changing it changes results.
  EXPECT_EQ(
      StreamKey("dribble", "imitative", {{"dribble.beta", "0.5"}, {"dribble.expert", "fsm"}}, 3),
      "dribble-imitative-beta0.5-expertfsm-s03");
  EXPECT_EQ(StreamKey("head", "uniform", {{"head.wundt_m0", "-1"}, {"head.x", "a/b c"}}, 0),
            "head-uniform-wundt_m0m1-xabc-s00");
  EXPECT_EQ(StreamKey("dribble", "fsm", {}, 7), JobId("dribble", "fsm", {}, 7));
  const ExperimentSpec spec = Build(
      "[run]\nseeds = 2\n[scripted]\nenabled = true\nagents = chase\n"
      "[sweep]\nphysics.solver_iterations = 5, 20\nfield.ball_mass = 0.1\n");
  ASSERT_EQ(spec.jobs.size(), 4u);
  EXPECT_EQ(spec.jobs[3].id, "scripted-chase-ball_mass=0.1-solver_iterations=20-s01");
  EXPECT_EQ(spec.jobs[3].stream_key, "scripted-chase-ball_mass0.1-solver_iterations20-s01");
}

TEST(JobIds, AnIdWithEqualsSignsIsOneConfigValue) {
  // dribble.expert_job names a job of another run: '=' in its id stays part of the value, on the
  // command line and in an INI file.
  const std::string id = "dribble-rl-robot=humanoid-s00";
  const io::Config set = io::LoadConfig(ExperimentSchema(), {}, {"dribble.expert_job=" + id});
  EXPECT_EQ(set.GetString("dribble.expert_job"), id);
  const TempConfig ini("expert_job", "[dribble]\nexpert_job = " + id + "\n");
  const io::Config file = io::LoadConfig(ExperimentSchema(), {ini.path.string()}, {});
  EXPECT_EQ(file.GetString("dribble.expert_job"), id);
}

TEST(Experiment, ASweptWorldKeyGivesEachJobItsOwnWorld) {
  const ExperimentSpec spec = Build(
      "[run]\nseeds = 1\n[scripted]\nenabled = true\nagents = chase\n"
      "[physics]\nsolver_iterations = 7\n[sweep]\nfield.ball_mass = 0.1, 0.3\n");
  ASSERT_EQ(spec.jobs.size(), 2u);
  EXPECT_DOUBLE_EQ(WorldFor(spec.jobs[0], spec)->field.ball_mass_kg, 0.1);
  EXPECT_DOUBLE_EQ(WorldFor(spec.jobs[1], spec)->field.ball_mass_kg, 0.3);
  EXPECT_EQ(WorldFor(spec.jobs[1], spec)->physics.solver_iterations,
            7);  // the rest of the config as set
  // Without a swept world key every job shares the experiment's world, at the configured values.
  const ExperimentSpec plain = Build(
      "[run]\nseeds = 1\n[scripted]\nenabled = true\nagents = chase\n[field]\nball_mass = 0.3\n");
  EXPECT_EQ(WorldFor(plain.jobs[0], plain), plain.world);
  EXPECT_DOUBLE_EQ(plain.world->field.ball_mass_kg, 0.3);
}

TEST(Experiment, AnUnknownAgentIsRefusedNamingTheKey) {
  try {
    Build("[scripted]\nenabled = true\nagents = chase, dance\n");
    FAIL() << "expected InputError";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("scripted.agents"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("dance"), std::string::npos) << error.what();
  }
}

// It made no job and swept nothing, silently: the run looked like a sweep over it and was not.
TEST(Experiment, AnAxisOfATaskTheConfigDoesNotRunIsANoteNamingTheSwitch) {
  const ExperimentSpec spec = Build(
      "[run]\nseeds = 1\n[scripted]\nenabled = true\nagents = chase\n[sweep]\n"
      "duel.robot = robosapien, humanoid\nfield.ball_mass = 0.3, 0.4\n"
      "scripted.decision_hz = 2, 5\n");
  ASSERT_EQ(spec.notes.size(), 1u);
  const std::string& note = spec.notes[0];
  EXPECT_EQ(note.find("[sweep] duel.robot ("), 0u) << note;
  EXPECT_NE(note.find(".ini:7) is ignored"), std::string::npos) << note;
  EXPECT_NE(note.find("is ignored: the duel task does not run (duel.enabled = false, default)"),
            std::string::npos)
      << note;
  // The axes of a shared section and of the task that runs sweep it.
  EXPECT_EQ(spec.jobs.size(), 4u);
}

TEST(Experiment, NoEnabledTaskIsRefused) { EXPECT_THROW(Build("[run]\nseeds = 1\n"), InputError); }

TEST(Experiment, EveryKeyHasAUnitOrIsTextAndAHelp) {
  for (const io::KeySpec& key : ExperimentSchema().keys()) {
    EXPECT_FALSE(key.help.empty()) << key.name;
    if (key.type == io::KeyType::kDouble || key.type == io::KeyType::kInt) {
      EXPECT_FALSE(key.unit.empty()) << key.name;
      EXPECT_TRUE(key.min && key.max) << key.name;
    }
  }
}

}  // namespace
}  // namespace headstart::farm
