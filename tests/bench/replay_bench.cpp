// Writing replays: a synthetic 20 s episode at physics-frame resolution (240 Hz: 4801 frames, two
// robots, camera frames and filter samples at 30 Hz, a grid belief at 30 Hz, 40 decisions) as the
// HTML page and as HDF5; the page's size is reported as a counter. Recording real episodes: a
// 20 s dribble episode re-simulated with and without the recorder, and re-simulated, recorded and
// written as a page.

#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>

#include "farm/experiment.hpp"
#include "farm/job_world.hpp"
#include "farm/jobs.hpp"
#include "farm/replay_recorder.hpp"
#include "io/config.hpp"
#include "io/replay.hpp"

namespace headstart {
namespace {

io::Replay SyntheticEpisode() {
  io::Replay r;
  r.title = "synthetic 20 s episode";
  const int frames = 20 * 240 + 1;
  for (int i = 0; i < frames; ++i) {
    const double t = i / 240.0;
    r.time_s.push_back(t);
    r.ball.emplace_back(0.1 * t, 0.5 * std::sin(0.3 * t));
  }
  for (int k = 0; k < 2; ++k) {
    io::ReplayRobot robot;
    robot.name = k == 0 ? "humanoid" : "robosapien";
    robot.kind = robot.name;
    robot.camera = io::ReplayCamera{1.05, 0.79, 6.0, 0.42, 0.03, k == 0 ? 0.0 : 0.6};
    io::ReplayFilter pose{"pose filter", "pose", {}}, ball{"ball filter", "ball", {}};
    io::ReplayGrid grid;
    grid.nx = 37;
    grid.ny = 27;
    grid.x0_m = -3.7;
    grid.y0_m = -2.7;
    for (int i = 0; i < frames; ++i) {
      const double t = i / 240.0;
      robot.poses.push_back({-1.0 + 0.05 * t + k, 0.3 * std::cos(0.2 * t), 0.1 * t});
      if (k == 0) {
        robot.pan_rad.push_back(std::sin(t));
        robot.tilt_rad.push_back(0.3);
      }
      if (i % 8 == 0) {
        io::ReplayCameraFrame frame{
            i, {{4, 1.0 + 0.01 * t, 0.2, true, false}, {2, 3.1, -0.4, i % 16 == 0, false}}, {}};
        robot.camera_frames.push_back(frame);
        pose.samples.push_back({i, -1.0 + 0.05 * t, 0.3, 0.1 * t, 0.01, 0.002, 0.02, 0.01, true});
        ball.samples.push_back({i, 0.1 * t, 0.5, 0.0, 0.04, -0.01, 0.05, 0.0, true});
        if (k == 1) {
          std::vector<float> belief(37 * 27);
          for (std::size_t c = 0; c < belief.size(); ++c)
            belief[c] = static_cast<float>(std::exp(-0.01 * ((c + i) % 97)));
          grid.frames.push_back(i);
          grid.belief.push_back(belief);
        }
      }
    }
    robot.filters = {pose, ball};
    if (k == 1) robot.grid = grid;
    r.robots.push_back(robot);
  }
  io::ReplayDecisions d;
  d.actions = {"walk_slow", "walk_fast", "turn_left", "turn_right", "stop"};
  for (int k = 0; k < 40; ++k) {
    d.frames.push_back(k * 120);
    d.action.push_back(k % 5);
    d.allowed.push_back({true, true, true, true, k % 2 == 0});
    d.reward.push_back(0.01 * k);
    d.q.push_back({0.1, 0.2 * k, -0.3, 0.4, 0.5});
  }
  d.extras = {{"1-lambda", std::vector<double>(40, 0.5)}};
  r.decisions = {d};
  return r;
}

void BM_ReplayHtml(benchmark::State& state) {
  const io::Replay replay = SyntheticEpisode();
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string page = io::ReplayHtml(replay);
    bytes = page.size();
    benchmark::DoNotOptimize(page.data());
  }
  state.counters["page_MB"] = static_cast<double>(bytes) / 1e6;
}
BENCHMARK(BM_ReplayHtml)->Unit(benchmark::kMillisecond);

void BM_WriteReplayH5(benchmark::State& state) {
  const io::Replay replay = SyntheticEpisode();
  const std::string path =
      (std::filesystem::temp_directory_path() / "headstart_replay_bench.h5").string();
  for (auto _ : state) io::WriteReplayH5(path, replay);
  state.counters["file_MB"] = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
  std::filesystem::remove(path);
}
BENCHMARK(BM_WriteReplayH5)->Unit(benchmark::kMillisecond);

// A dribble job whose episodes run their whole 20 s: a start far from goal B, the humanoid with
// the FSM expert (its grid and pose filter update every camera frame).
const farm::ExperimentSpec& DribbleExperiment() {
  static const farm::ExperimentSpec spec = [] {
    const std::string ini =
        (std::filesystem::temp_directory_path() / "headstart_replay_bench.ini").string();
    std::ofstream(ini)
        << "[run]\nseed = 7\nseeds = 1\n[dribble]\nenabled = true\nagents = fsm\nstarts = field\n"
           "expert_episodes = 1\neval_episodes = 1\nepisodes = 1\nblock = 1\nepisode_seconds = "
           "20\n";
    return farm::BuildExperiment(
        std::make_shared<const io::Config>(io::LoadConfig(farm::ExperimentSchema(), {ini}, {})));
  }();
  return spec;
}

// range(0): 0 plain, 1 with a recorder, 2 recorded and written as a page.
void BM_DribbleEpisode(benchmark::State& state) {
  const farm::ExperimentSpec& experiment = DribbleExperiment();
  const farm::JobSpec& job = *experiment.FindJob("dribble-fsm-s00");
  const std::string page =
      (std::filesystem::temp_directory_path() / "headstart_replay_bench.html").string();
  double sim_seconds = 0.0, frames = 0.0;
  for (auto _ : state) {
    const std::unique_ptr<farm::Job> made = farm::MakeJob(job, experiment, {});
    std::optional<farm::ReplayRecorder> recorder;
    if (state.range(0) > 0) {
      recorder.emplace(farm::WorldFor(job, experiment));
      made->SetObserver(&*recorder);
    }
    sim_seconds = made->RunEpisode(0).sim_seconds;
    if (recorder) {
      io::Replay replay = recorder->Take();
      frames = static_cast<double>(replay.frames());
      if (state.range(0) == 2) io::WriteReplayHtml(page, replay);
    }
  }
  state.counters["sim_s"] = sim_seconds;
  state.counters["frames"] = frames;
  if (state.range(0) == 2) {
    state.counters["page_MB"] = static_cast<double>(std::filesystem::file_size(page)) / 1e6;
    std::filesystem::remove(page);
  }
}
BENCHMARK(BM_DribbleEpisode)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace headstart

BENCHMARK_MAIN();
