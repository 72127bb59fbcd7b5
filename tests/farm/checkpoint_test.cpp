// Job checkpoints round-trip, and any damage to one (a single flipped bit anywhere in its learned
// state, episode rows or metadata) is refused with the file's name instead of resuming into
// different results.

#include "farm/checkpoint.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "core/error.hpp"
#include "core/random.hpp"
#include "farm/experiment.hpp"
#include "io/config.hpp"

namespace headstart::farm {
namespace {

namespace fs = std::filesystem;

JobCheckpoint Sample() {
  JobCheckpoint c;
  c.job_id = "dribble-q-s0";
  c.wall_seconds = 12.5;
  for (int e = 0; e < 40; ++e) {
    tasks::EpisodeRecord r;
    r.episode = e;
    r.decisions = 100 + e;
    r.return_value = 0.25 * e;
    r.goals = e % 3;
    r.Measure("ball_travel_m", 1.5 * e);
    c.episodes.push_back(r);
  }
  Eigen::MatrixXd q(64, 5);
  for (Eigen::Index i = 0; i < q.size(); ++i) q.data()[i] = 0.01 * static_cast<double>(i);
  c.state.matrices.emplace_back("q/q", q);
  c.state.int_arrays.emplace_back("q/visits", std::vector<std::int64_t>(64, 7));
  return c;
}

// The jobs of a small scripted config with --set overrides.
ExperimentSpec Experiment(const std::vector<std::string>& sets) {
  std::vector<std::string> all = {"scripted.enabled=true",
                                  std::string("run.assets=") + HEADSTART_SOURCE_DIR + "/assets"};
  all.insert(all.end(), sets.begin(), sets.end());
  return BuildExperiment(
      std::make_shared<const io::Config>(io::LoadConfig(ExperimentSchema(), {}, all)));
}

TEST(Checkpoint, ACheckpointOfAnotherRunsJobOfTheSameIdIsRefused) {
  const ExperimentSpec mine = Experiment({"run.seed=3"});
  const JobSpec& job = mine.jobs[0];
  const std::string path =
      (fs::temp_directory_path() / ("headstart_fingerprint_" + std::to_string(::getpid()) + ".h5"))
          .string();
  JobCheckpoint c = Sample();
  c.job_id = job.id;
  c.fingerprint = JobFingerprint(job);
  WriteJobCheckpoint(path, c);
  const auto read = ReadJobCheckpoint(path, job.id);
  ASSERT_TRUE(read);
  EXPECT_EQ(read->fingerprint, c.fingerprint);
  EXPECT_NO_THROW(RequireCheckpointOf(*read, job, path));
  EXPECT_NO_THROW(RequireCheckpointOf(*read, Experiment({"run.seed=3", "run.threads=2"}).jobs[0],
                                      path));  // what no result depends on may differ
  for (const std::string other : {"run.seed=4", "scripted.episodes=5", "physics.hz=200"}) {
    const ExperimentSpec theirs = Experiment({"run.seed=3", other});
    ASSERT_EQ(theirs.jobs[0].id, job.id);
    try {
      RequireCheckpointOf(*read, theirs.jobs[0], path);
      ADD_FAILURE() << other << ": another run's checkpoint was accepted";
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find(path + ": checkpoint of another run's " + job.id),
                std::string::npos)
          << error.what();
    }
  }
  // A checkpoint written before fingerprints existed is taken as it is.
  c.fingerprint.clear();
  WriteJobCheckpoint(path, c);
  EXPECT_NO_THROW(RequireCheckpointOf(*ReadJobCheckpoint(path, job.id),
                                      Experiment({"run.seed=4"}).jobs[0], path));
  fs::remove(path);
}

TEST(Checkpoint, EverySingleBitFlipIsRefusedNamingTheFile) {
  const fs::path dir =
      fs::temp_directory_path() / ("headstart_checkpoint_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "job.h5").string();
  WriteJobCheckpoint(path, Sample());
  const auto back = ReadJobCheckpoint(path, "dribble-q-s0");
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->episodes.size(), 40u);
  EXPECT_EQ(*back->state.FindMatrix("q/q"), Sample().state.matrices[0].second);

  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  RandomStream random(3);
  const std::string damaged_path = (dir / "damaged.h5").string();
  for (int trial = 0; trial < 50; ++trial) {
    std::string damaged = bytes;
    const std::size_t at = random.Index(damaged.size());
    damaged[at] = static_cast<char>(damaged[at] ^ (1 << random.Index(8)));
    std::ofstream(damaged_path, std::ios::binary) << damaged;
    try {
      ReadJobCheckpoint(damaged_path, "dribble-q-s0");
      ADD_FAILURE() << "a flipped bit at byte " << at << " was read silently";
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find(damaged_path), std::string::npos) << error.what();
    }
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace headstart::farm
