#include "farm/experiment.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "farm/job_world.hpp"

namespace headstart::farm {
namespace {

std::string WriteConfig(const std::string& name, const std::string& text) {
  // ctest runs each test in its own process, in parallel: one file per process.
  const auto path = std::filesystem::temp_directory_path() /
                    ("headstart_experiment_test_" + name + "_" + std::to_string(getpid()) + ".ini");
  std::ofstream(path) << text;
  return path.string();
}

ExperimentSpec Build(const std::string& text, const std::vector<std::string>& sets = {}) {
  std::vector<std::string> all = sets;
  all.push_back(std::string("run.assets=") + HEADSTART_SOURCE_DIR + "/assets");
  auto config = std::make_shared<const io::Config>(
      io::LoadConfig(ExperimentSchema(), {WriteConfig("build", text)}, all));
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

TEST(Experiment, SetRunSeedsShrinksTheExperiment) {
  const ExperimentSpec spec =
      Build("[run]\nseeds = 20\n[scripted]\nenabled = true\nagents = chase\n", {"run.seeds=3"});
  EXPECT_EQ(spec.jobs.size(), 3u);
}

TEST(Experiment, SweepOverASharedSectionMultipliesJobsAndNamesThePoint) {
  const ExperimentSpec spec = Build(
      "[scripted]\nenabled = true\nagents = chase\n[sweep]\nphysics.solver_iterations = 5, 20\n");
  ASSERT_EQ(spec.jobs.size(), 2u);
  EXPECT_EQ(spec.jobs[0].id, "scripted-chase-solver_iterations5-s00");
  EXPECT_EQ(spec.jobs[1].id, "scripted-chase-solver_iterations20-s00");
  EXPECT_EQ(spec.jobs[1].config->GetInt("physics.solver_iterations"), 20);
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
