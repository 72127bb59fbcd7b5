// RunJob without files or threads: checkpoint cadence by episodes and by time, a stop honoured at
// the next episode boundary, and a job resumed from a half-way checkpoint ending where an
// uninterrupted one does.

#include "farm/run_job.hpp"

#include <gtest/gtest.h>

#include <atomic>

namespace headstart::farm {
namespace {

// A job whose results depend on its learned state: each episode's return is the running count of
// episodes it has seen, which only a correct SaveState/LoadState carries across sessions.
class CountingJob : public Job {
 public:
  CountingJob(double* clock, std::atomic<bool>* stop_during, std::int64_t stop_at)
      : clock_(clock), stop_during_(stop_during), stop_at_(stop_at) {}
  tasks::EpisodeRecord RunEpisode(std::int64_t episode) override {
    if (clock_) *clock_ += 1.0;  // every episode takes one second
    if (stop_during_ && episode == stop_at_) stop_during_->store(true);
    ++seen_;
    tasks::EpisodeRecord record;
    record.episode = episode;
    record.return_value = static_cast<double>(seen_ * seen_);
    record.Measure("seen_count", static_cast<double>(seen_));
    return record;
  }
  void CollectResults(JobResults& results) const override {
    results.int_arrays.push_back({"seen", {seen_}});
  }
  void SaveState(JobState& state) const override { state.int_arrays.push_back({"seen", {seen_}}); }
  void LoadState(const JobState& state) override { seen_ = state.FindInts("seen")->at(0); }
  void SetObserver(tasks::EpisodeObserver*) override {}

 private:
  double* clock_;
  std::atomic<bool>* stop_during_;
  std::int64_t stop_at_;
  std::int64_t seen_ = 0;
};

JobSpec Spec(std::int64_t episodes) {
  JobSpec spec;
  spec.id = "test-count-s00";
  spec.episodes = episodes;
  return spec;
}

struct Recorder {
  std::vector<JobCheckpoint> saves;
  std::function<void(const JobCheckpoint&)> hook() {
    return [this](const JobCheckpoint& c) { saves.push_back(c); };
  }
};

JobCheckpoint Fresh(const JobSpec& spec) {
  JobCheckpoint c;
  c.job_id = spec.id;
  return c;
}

TEST(RunJob, CheckpointsEveryNEpisodesAndOnceFinished) {
  const JobSpec spec = Spec(10);
  Recorder recorder;
  RunJobHooks hooks;
  hooks.cadence = {3, 1e9};
  hooks.save = recorder.hook();
  int episodes_done = 0;
  hooks.episode_done = [&](const tasks::EpisodeRecord&) { ++episodes_done; };
  JobCheckpoint checkpoint = Fresh(spec);
  const JobOutcome outcome = RunJob(
      spec, [] { return std::make_unique<CountingJob>(nullptr, nullptr, -1); }, checkpoint, hooks);
  EXPECT_EQ(outcome, JobOutcome::kFinished);
  EXPECT_EQ(episodes_done, 10);
  // After 3, 6 and 9 episodes, then the finished checkpoint (none in between after the 10th).
  ASSERT_EQ(recorder.saves.size(), 4u);
  const std::vector<std::size_t> sizes = {3, 6, 9, 10};
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    EXPECT_EQ(recorder.saves[i].episodes.size(), sizes[i]);
    EXPECT_EQ(recorder.saves[i].finished, i == 3);
    EXPECT_EQ(recorder.saves[i].state.FindInts("seen")->at(0), static_cast<std::int64_t>(sizes[i]));
  }
  EXPECT_TRUE(checkpoint.finished);
  const JobResults results = ResultsOf(std::move(checkpoint));
  EXPECT_EQ(results.episodes.size(), 10u);
  ASSERT_EQ(results.int_arrays.size(), 1u);
  EXPECT_EQ(results.int_arrays[0].second.at(0), 10);
}

TEST(RunJob, CheckpointsAfterTheConfiguredSeconds) {
  const JobSpec spec = Spec(8);
  Recorder recorder;
  double clock = 0.0;
  RunJobHooks hooks;
  hooks.cadence = {1000, 2.5};  // episodes never trigger; each episode takes 1 s
  hooks.save = recorder.hook();
  hooks.clock_seconds = [&] { return clock; };
  JobCheckpoint checkpoint = Fresh(spec);
  RunJob(
      spec, [&] { return std::make_unique<CountingJob>(&clock, nullptr, -1); }, checkpoint, hooks);
  // 3 s after the start, then 3 s after that checkpoint, then the finished one.
  ASSERT_EQ(recorder.saves.size(), 3u);
  EXPECT_EQ(recorder.saves[0].episodes.size(), 3u);
  EXPECT_EQ(recorder.saves[1].episodes.size(), 6u);
  EXPECT_EQ(recorder.saves[2].episodes.size(), 8u);
  // The wall time adds up over the sessions' checkpoints.
  EXPECT_DOUBLE_EQ(recorder.saves[2].wall_seconds, 8.0);
}

TEST(RunJob, StopsAtTheNextEpisodeBoundaryWithACheckpoint) {
  const JobSpec spec = Spec(10);
  Recorder recorder;
  std::atomic<bool> stop{false};
  RunJobHooks hooks;
  hooks.cadence = {3, 1e9};
  hooks.save = recorder.hook();
  hooks.stop = &stop;
  JobCheckpoint checkpoint = Fresh(spec);
  // The stop arrives during episode 4: that episode completes, then the job checkpoints and
  // returns.
  const JobOutcome outcome = RunJob(
      spec, [&] { return std::make_unique<CountingJob>(nullptr, &stop, 4); }, checkpoint, hooks);
  EXPECT_EQ(outcome, JobOutcome::kStopped);
  ASSERT_EQ(recorder.saves.size(), 2u);
  EXPECT_EQ(recorder.saves[0].episodes.size(), 3u);
  EXPECT_EQ(recorder.saves[1].episodes.size(), 5u);
  EXPECT_FALSE(recorder.saves[1].finished);
  EXPECT_EQ(recorder.saves[1].episodes.back().episode, 4);

  // A stop right after a checkpoint writes nothing more.
  Recorder again;
  stop.store(false);
  hooks.save = again.hook();
  JobCheckpoint second = Fresh(spec);
  RunJob(
      spec, [&] { return std::make_unique<CountingJob>(nullptr, &stop, 2); }, second, hooks);
  ASSERT_EQ(again.saves.size(), 1u);
  EXPECT_EQ(again.saves[0].episodes.size(), 3u);
}

TEST(RunJob, AnAbandonedJobWritesNothing) {
  const JobSpec spec = Spec(5);
  Recorder recorder;
  std::atomic<bool> failed{false};
  RunJobHooks hooks;
  hooks.cadence = {100, 1e9};
  hooks.save = recorder.hook();
  hooks.abandon = &failed;
  JobCheckpoint checkpoint = Fresh(spec);
  // Another job fails during episode 1: this one returns after it without a checkpoint.
  const JobOutcome outcome = RunJob(
      spec, [&] { return std::make_unique<CountingJob>(nullptr, &failed, 1); }, checkpoint, hooks);
  EXPECT_EQ(outcome, JobOutcome::kAbandoned);
  EXPECT_TRUE(recorder.saves.empty());
  EXPECT_EQ(checkpoint.episodes.size(), 2u);
}

TEST(RunJob, AResumedHalfDoneJobEndsLikeAnUninterruptedOne) {
  const JobSpec spec = Spec(9);
  const auto make = [] { return std::make_unique<CountingJob>(nullptr, nullptr, -1); };
  Recorder whole;
  RunJobHooks hooks;
  hooks.cadence = {2, 1e9};
  hooks.save = whole.hook();
  JobCheckpoint reference = Fresh(spec);
  RunJob(spec, make, reference, hooks);

  // First session: stopped after 5 episodes.
  std::atomic<bool> stop{false};
  Recorder first;
  hooks.save = first.hook();
  hooks.stop = &stop;
  JobCheckpoint interrupted = Fresh(spec);
  ASSERT_EQ(RunJob(
                spec, [&] { return std::make_unique<CountingJob>(nullptr, &stop, 4); }, interrupted,
                hooks),
            JobOutcome::kStopped);
  JobCheckpoint saved = first.saves.back();
  ASSERT_EQ(saved.episodes.size(), 5u);

  // Second session from what was saved: a new job object, its state loaded from the checkpoint.
  stop.store(false);
  Recorder second;
  hooks.save = second.hook();
  ASSERT_EQ(RunJob(spec, make, saved, hooks), JobOutcome::kFinished);
  ASSERT_EQ(saved.episodes.size(), reference.episodes.size());
  for (std::size_t e = 0; e < saved.episodes.size(); ++e) {
    EXPECT_EQ(saved.episodes[e].episode, reference.episodes[e].episode);
    EXPECT_EQ(saved.episodes[e].return_value, reference.episodes[e].return_value)
        << "episode " << e;
    EXPECT_EQ(saved.episodes[e].measurements, reference.episodes[e].measurements);
  }
  EXPECT_EQ(saved.results.int_arrays, reference.results.int_arrays);

  // A finished checkpoint runs nothing and makes no job.
  bool made = false;
  ASSERT_EQ(RunJob(
                spec,
                [&] {
                  made = true;
                  return make();
                },
                saved, hooks),
            JobOutcome::kFinished);
  EXPECT_FALSE(made);
}

}  // namespace
}  // namespace headstart::farm
