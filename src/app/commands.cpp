#include "app/commands.hpp"

#include <boost/program_options.hpp>
#include <filesystem>
#include <iostream>

#include "core/error.hpp"
#include "farm/experiment.hpp"
#include "farm/replay.hpp"
#include "farm/replay_recorder.hpp"
#include "farm/runner.hpp"
#include "io/config.hpp"
#include "io/policy_file.hpp"
#include "io/replay.hpp"
#include "io/report.hpp"

namespace headstart::app {

namespace po = boost::program_options;

namespace {

po::variables_map Parse(const std::vector<std::string>& args, const po::options_description& options,
                        const po::positional_options_description& positional) {
  po::variables_map vm;
  po::store(po::command_line_parser(args).options(options).positional(positional).run(), vm);
  po::notify(vm);
  return vm;
}

}  // namespace

int RunCommand(const std::vector<std::string>& args) {
  // First, so that a SIGTERM during start-up also stops cleanly (exit 130) instead of killing.
  farm::InstallStopSignals();
  po::options_description options("headstart run CONFIG.ini... [options]");
  options.add_options()
      ("help,h", "show this help and every config key")
      ("config", po::value<std::vector<std::string>>()->multitoken(), "config files; later ones override earlier ones")
      ("set", po::value<std::vector<std::string>>()->composing(), "override a key: --set section.key=value (repeatable)")
      ("threads", po::value<int>(), "worker threads (0 = all cores); overrides run.threads; results do not depend on it")
      ("out", po::value<std::string>(), "output folder (default runs/<run.name>-<UTC time>)")
      ("resume", "continue an interrupted run in --out from its checkpoints")
      ("dry-run", "print the jobs and what they would run, then stop")
      ("quiet,q", "no progress and no report")
      ("record", po::value<std::vector<std::string>>()->composing(),
       "store replays while running: --record JOB_PATTERN:EPISODES (e.g. 'dribble-fsm-*:0,10-12', '*:last'), "
       "to DIR/replays/ID-eN.h5 (repeatable)");
  po::positional_options_description positional;
  positional.add("config", -1);
  const po::variables_map vm = Parse(args, options, positional);
  if (vm.count("help")) {
    std::cout << options << "\nConfig keys (INI sections; every key has a default):\n\n"
              << farm::ExperimentSchema().HelpText();
    return farm::kExitDone;
  }
  farm::RunOptions run;
  if (vm.count("threads")) {
    run.threads = vm["threads"].as<int>();
    if (run.threads < 0 || run.threads > 1024) {
      throw InputError("--threads " + std::to_string(run.threads) + " is out of range: allowed 0 .. 1024 (0 = all cores)");
    }
  }
  if (vm.count("out")) run.out_dir = vm["out"].as<std::string>();
  run.resume = vm.count("resume") > 0;
  run.dry_run = vm.count("dry-run") > 0;
  run.quiet = vm.count("quiet") > 0;
  if (vm.count("record")) {
    for (const std::string& spec : vm["record"].as<std::vector<std::string>>()) run.record.push_back(farm::ParseRecordSpec(spec));
  }
  if (run.resume && run.out_dir.empty()) throw InputError("--resume needs --out DIR, the run to continue");
  std::vector<std::string> files;
  if (vm.count("config")) files = vm["config"].as<std::vector<std::string>>();
  if (files.empty()) throw InputError("run needs at least one CONFIG.ini (see headstart run --help)");
  std::vector<std::string> sets;
  if (vm.count("set")) sets = vm["set"].as<std::vector<std::string>>();
  auto config = std::make_shared<const io::Config>(io::LoadConfig(farm::ExperimentSchema(), files, sets));
  const farm::ExperimentSpec experiment = farm::BuildExperiment(config);
  run.resume_hint = "headstart run";
  for (const auto& file : files) run.resume_hint += " " + file;
  for (const auto& set : sets) run.resume_hint += " --set " + set;
  return farm::RunExperiment(experiment, run);
}

int ReportCommand(const std::vector<std::string>& args) {
  po::options_description options("headstart report DIR [options]");
  options.add_options()
      ("help,h", "show this help")
      ("dir", po::value<std::string>(), "a run folder (or its results.h5)")
      ("format", po::value<std::string>()->default_value("text"), "text | markdown | csv | json");
  po::positional_options_description positional;
  positional.add("dir", 1);
  const po::variables_map vm = Parse(args, options, positional);
  if (vm.count("help")) {
    std::cout << options;
    return farm::kExitDone;
  }
  if (!vm.count("dir")) throw InputError("report needs a run folder: headstart report DIR");
  std::string path = vm["dir"].as<std::string>();
  if (std::filesystem::is_directory(path)) path = (std::filesystem::path(path) / "results.h5").string();
  std::cout << io::ReportText(path, io::ParseReportFormat(vm["format"].as<std::string>()));
  return farm::kExitDone;
}

int ExportCommand(const std::vector<std::string>& args) {
  po::options_description options("headstart export DIR/results.h5 --job ID --out FILE.policy");
  options.add_options()
      ("help,h", "show this help")
      ("results", po::value<std::string>(), "a results.h5 (or the run folder holding it)")
      ("job", po::value<std::string>(), "the job whose learned values to export (see headstart inspect)")
      ("out", po::value<std::string>(), "the policy file to write (replaced atomically)");
  po::positional_options_description positional;
  positional.add("results", 1);
  const po::variables_map vm = Parse(args, options, positional);
  if (vm.count("help")) {
    std::cout << options
              << "\nWrites one job's Q table (with visit counts) or Fourier weights, its actions and its full state\n"
                 "encoding into a checksummed policy file that include/headstart/policy.hpp reads on a robot.\n";
    return farm::kExitDone;
  }
  if (!vm.count("results")) throw InputError("export needs a results file: headstart export DIR/results.h5 --job ID --out FILE.policy");
  if (!vm.count("job")) throw InputError("export needs --job ID (headstart inspect FILE lists the exportable jobs)");
  if (!vm.count("out")) throw InputError("export needs --out FILE.policy");
  std::string path = vm["results"].as<std::string>();
  if (std::filesystem::is_directory(path)) path = (std::filesystem::path(path) / "results.h5").string();
  if (!std::filesystem::exists(path)) throw InputError(path + ": no such file");
  const std::string out = vm["out"].as<std::string>();
  io::ExportPolicy(path, vm["job"].as<std::string>(), out);
  std::cout << "wrote " << out << "\n" << io::InspectPolicyText(out);
  return farm::kExitDone;
}

int InspectCommand(const std::vector<std::string>& args) {
  po::options_description options("headstart inspect FILE");
  options.add_options()("help,h", "show this help")("file", po::value<std::string>(), "a results.h5 or a .policy file");
  po::positional_options_description positional;
  positional.add("file", 1);
  const po::variables_map vm = Parse(args, options, positional);
  if (vm.count("help")) {
    std::cout << options;
    return farm::kExitDone;
  }
  if (!vm.count("file")) throw InputError("inspect needs a file: headstart inspect FILE");
  std::string path = vm["file"].as<std::string>();
  if (std::filesystem::is_directory(path)) path = (std::filesystem::path(path) / "results.h5").string();
  if (!std::filesystem::exists(path)) throw InputError(path + ": no such file");
  // Chosen by content, not by the file name: a policy starts with its magic, anything else must
  // be a results.h5 (H5File names the file when it is not HDF5).
  if (io::IsPolicyFile(path)) {
    std::cout << io::InspectPolicyText(path);
  } else {
    std::cout << io::InspectResultsText(path) << io::ExportableJobsText(path);
  }
  return farm::kExitDone;
}

int ReplayCommand(const std::vector<std::string>& args) {
  po::options_description options("headstart replay RUN_DIR --job ID --episode N [options]");
  options.add_options()
      ("help,h", "show this help")
      ("run", po::value<std::string>(), "a finished run's folder (config.ini and results.h5), or a stored replay .h5 to turn into a page")
      ("job", po::value<std::string>(), "the job (headstart inspect RUN_DIR/results.h5 lists them)")
      ("episode", po::value<std::int64_t>(), "the episode, 0-based, as in the job's episodes table")
      ("out", po::value<std::string>(), "the replay file (default RUN_DIR/replays/ID-eN.html or .h5)")
      ("format", po::value<std::string>()->default_value("html"), "html (a self-contained page) | h5 (frames as datasets)");
  po::positional_options_description positional;
  positional.add("run", 1);
  const po::variables_map vm = Parse(args, options, positional);
  if (vm.count("help")) {
    std::cout << options
              << "\nRe-simulates episodes 0..N of the job from the run's config.ini and seeds (with the jobs it\n"
                 "depends on rebuilt from results.h5), checks that every row equals the stored one (exit 1,\n"
                 "showing both rows, if not), and writes episode N's replay. Nothing is written on an error.\n";
    return farm::kExitDone;
  }
  if (!vm.count("run")) throw InputError("replay needs a run folder: headstart replay RUN_DIR --job ID --episode N");
  const bool stored_replay = std::filesystem::is_regular_file(vm["run"].as<std::string>());
  if (!stored_replay && !vm.count("job")) throw InputError("replay needs --job ID (headstart inspect RUN_DIR/results.h5 lists the jobs)");
  if (!stored_replay && !vm.count("episode")) throw InputError("replay needs --episode N (0-based)");
  const std::string format = vm["format"].as<std::string>();
  if (format != "html" && format != "h5") throw InputError("--format " + format + ": allowed html or h5");
  const std::int64_t episode = vm.count("episode") ? vm["episode"].as<std::int64_t>() : 0;
  if (episode < 0) throw InputError("--episode " + std::to_string(episode) + ": allowed 0 or more");
  const std::string run_or_file = vm["run"].as<std::string>();
  if (std::filesystem::is_regular_file(run_or_file)) {
    // A stored replay (--format h5, or headstart run --record) turned into a page.
    if (!vm.count("out")) throw InputError("replay FILE.h5 needs --out FILE.html");
    const std::string out = vm["out"].as<std::string>();
    io::WriteReplayHtml(out, io::ReadReplayH5(run_or_file));
    std::cout << "wrote " << out << "\n";
    return farm::kExitDone;
  }
  const std::string job = vm["job"].as<std::string>();
  const farm::RunFolder folder = farm::OpenRunFolder(vm["run"].as<std::string>());
  const std::string out = vm.count("out") ? vm["out"].as<std::string>() : farm::ReplayPath(folder.dir, job, episode, format);
  if (std::filesystem::is_directory(out)) throw InputError("--out " + out + ": is a directory; give a file name");
  farm::ReplayRecorder recorder;
  const farm::Resimulation result = farm::Resimulate(folder, job, episode, &recorder);
  if (result.first_difference >= 0) {
    std::cerr << "headstart: replay of " << job << " episode " << result.first_difference
              << " does not reproduce " << folder.results_path << ":\n" << result.difference << "\n";
    return farm::kExitInternal;
  }
  const tasks::EpisodeRecord& row = result.replayed.back();
  io::Replay replay = recorder.Take();
  farm::DescribeReplay(replay, std::filesystem::path(folder.dir).filename().string(), result.job, row);
  // Only now, with everything checked, anything is written (the default lands in RUN_DIR/replays).
  if (!vm.count("out")) std::filesystem::create_directories(std::filesystem::path(out).parent_path());
  if (format == "html") io::WriteReplayHtml(out, replay);
  else io::WriteReplayH5(out, replay);
  std::cout << "replayed " << job << " episodes 0.." << episode << ": every row equals results.h5 (episode " << episode
            << ": return " << row.return_value << ", decisions " << row.decisions << ", goals " << row.goals
            << ", final reward " << row.final_reward << ")\nwrote " << out << " (" << replay.frames() << " frames)\n";
  return farm::kExitDone;
}

}  // namespace headstart::app
