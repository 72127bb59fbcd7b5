#include "app/commands.hpp"

#include <algorithm>
#include <boost/algorithm/string/trim.hpp>
#include <boost/program_options.hpp>
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <set>
#include <sstream>

#include "app/unchecked_read.hpp"
#include "core/error.hpp"
#include "farm/experiment.hpp"
#include "farm/provenance.hpp"
#include "farm/replay.hpp"
#include "farm/runner.hpp"
#include "farm/shard.hpp"
#include "io/config.hpp"
#include "io/file_system.hpp"
#include "io/h5.hpp"
#include "io/policy_file.hpp"
#include "io/replay.hpp"
#include "io/report.hpp"
#include "teleop/session.hpp"

namespace headstart::app {

namespace po = boost::program_options;

po::variables_map ParseArguments(const std::vector<std::string>& args,
                                 const po::options_description& options,
                                 const po::positional_options_description& positional) {
  po::variables_map vm;
  try {
    po::store(po::command_line_parser(args).options(options).positional(positional).run(), vm);
  } catch (const po::invalid_option_value& error) {
    // Boost names the option but not what it takes: the option's own help line says that.
    const std::string name = error.get_option_name();
    const po::option_description* described =
        options.find_nothrow(name.substr(name.find_first_not_of('-')), false);
    throw InputError(std::string(error.what()) +
                     (described != nullptr ? ": " + name + " takes " + described->description()
                                           : std::string(" (see --help)")));
  }
  po::notify(vm);
  std::set<std::string> positional_names;
  for (unsigned i = 0; i < positional.max_total_count() && i < 16; ++i)
    positional_names.insert(positional.name_for_position(i));
  for (const auto& [name, value] : vm) {
    // Switches (--quiet) hold an empty string too: only options that take a value count.
    const po::option_description* described = options.find_nothrow(name, false);
    const bool takes_value = described == nullptr || described->semantic()->max_tokens() > 0;
    const auto* text = boost::any_cast<std::string>(&value.value());
    const auto* texts = boost::any_cast<std::vector<std::string>>(&value.value());
    const bool empty = (text != nullptr && text->empty()) ||
                       (texts != nullptr &&
                        std::find(texts->begin(), texts->end(), std::string()) != texts->end());
    if (takes_value && empty) {
      throw InputError((positional_names.count(name) ? "the " + name + " argument" : "--" + name) +
                       " is empty: give a value (see --help)");
    }
  }
  return vm;
}

namespace {

po::variables_map Parse(const std::vector<std::string>& args,
                        const po::options_description& options,
                        const po::positional_options_description& positional) {
  return ParseArguments(args, options, positional);
}

// --threads has run.threads' range.
int MaxThreads() { return static_cast<int>(*farm::ExperimentSchema().Find("run.threads")->max); }

po::options_description RunOptionsDescription() {
  po::options_description options("headstart run CONFIG.ini... [options]");
  options.add_options()("help,h", "show this help and every config key")(
      "config", po::value<std::vector<std::string>>()->multitoken(),
      "config files; later ones override earlier ones")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "override a key: --set section.key=value (repeatable)")(
      "seed", po::value<std::string>(), "the run's base seed: an alias of --set run.seed=N")(
      "threads", po::value<int>(),
      ("worker threads, 0 .. " + std::to_string(MaxThreads()) +
       " (0 = all cores); overrides run.threads; results do not depend on it")
          .c_str())(
      "out", po::value<std::string>(),
      "output folder (default runs/<run.name>-<UTC time>, -2, -3, ... for runs started "
      "in the same second)")("resume", "continue an interrupted run in --out from its checkpoints")(
      "resume-if-present",
      "resume when --out holds this run, else start it (for requeued cluster jobs)")(
      "shard", po::value<std::string>(),
      "run shard K of N (K/N) into DIR/shard-K-of-N; headstart merge DIR joins them")(
      "dry-run", "print the jobs and what they would run, then stop")(
      "force",
      "resume even when the run was started by a different build of headstart (never when its "
      "URDF or expert files changed)")(
      "quiet,q", "no progress and no report (the results' path is still printed)")(
      "record", po::value<std::vector<std::string>>()->composing(),
      "store replays while running: --record JOB_PATTERN:EPISODES (e.g. 'dribble-fsm-*:0,10-12', "
      "'*:last'), "
      "to DIR/replays/ID-eN.h5 (repeatable)");
  return options;
}

po::options_description ReportOptionsDescription() {
  po::options_description options("headstart report DIR [options]");
  options.add_options()("help,h", "show this help")("dir", po::value<std::string>(),
                                                    "a run folder (or its results.h5)")(
      "format", po::value<std::string>()->default_value("text"), "text | markdown | csv | json")(
      "table", po::value<std::vector<std::string>>()->composing(),
      "show only this /summary table (repeatable; headstart inspect lists them)")(
      "columns", po::value<std::string>(),
      "comma-separated columns to show besides the group's (agent, swept keys) and the row's "
      "keys (block, episode_end, action)")(
      "width", po::value<int>(),
      "text: longest line in characters, 20 .. 10000 (default: the terminal's width, else 100)")(
      "csv-dir", po::value<std::string>(),
      "write one CSV file per table, DIR/NAME.csv, and print their paths");
  return options;
}

po::options_description ExportOptionsDescription() {
  po::options_description options("headstart export DIR/results.h5 --job ID --out FILE.policy");
  options.add_options()("help,h", "show this help")("results", po::value<std::string>(),
                                                    "a results.h5 (or the run folder holding it)")(
      "job", po::value<std::string>(),
      "the job whose learned values to export (see headstart inspect)")(
      "out", po::value<std::string>(), "the policy file to write (replaced atomically)");
  return options;
}

po::options_description ReplayOptionsDescription() {
  po::options_description options("headstart replay RUN_DIR --job ID --episode N [options]");
  options.add_options()("help,h", "show this help")(
      "run", po::value<std::string>(),
      "a finished run's folder (config.ini and results.h5), a stored replay .h5 to turn into a "
      "page, or a demos.h5 (its episode N re-simulated and checked)")(
      "job", po::value<std::string>(), "the job (headstart inspect RUN_DIR/results.h5 lists them)")(
      "episode", po::value<std::int64_t>(), "the episode, 0-based, as in the job's episodes table")(
      "out", po::value<std::string>(),
      "the replay file (default RUN_DIR/replays/ID-eN.html or .h5)")(
      "format", po::value<std::string>()->default_value("html"),
      "html (a self-contained page) | h5 (frames as datasets); without it, an --out ending in "
      ".h5 or .hdf5 means h5");
  return options;
}

po::options_description MergeOptionsDescription() {
  po::options_description options("headstart merge DIR [--out DIR]");
  options.add_options()("help,h", "show this help")(
      "dir", po::value<std::string>(), "the --out folder of the shards (holding shard-K-of-N/)")(
      "out", po::value<std::string>(), "folder for results.h5 (default DIR)")("quiet,q",
                                                                              "no report");
  return options;
}

po::options_description InspectOptionsDescription() {
  po::options_description options("headstart inspect FILE");
  options.add_options()("help,h", "show this help")("file", po::value<std::string>(),
                                                    "a results.h5 or a .policy file");
  return options;
}

// Text for a roff no-fill block: backslashes escaped, lines that would read as requests guarded.
std::string Roff(const std::string& text) {
  std::string out;
  bool line_start = true;
  for (const char c : text) {
    if (line_start && (c == '.' || c == '\'')) out += "\\&";
    if (c == '\\')
      out += "\\e";
    else if (c == '-')
      out += "\\-";
    else
      out += c;
    line_start = c == '\n';
  }
  return out;
}

std::string ToText(const po::options_description& options) {
  std::ostringstream text;
  text << options;
  return text.str();
}

}  // namespace

std::string ManPage(const std::string& usage, const std::string& version) {
  std::ostringstream man;
  man << ".TH HEADSTART 1 \"\" \"headstart " << version << "\" \"User Commands\"\n"
      << ".SH NAME\nheadstart \\- a training farm for robot-soccer reinforcement learning\n"
      << ".SH SYNOPSIS\n.nf\n"
      << Roff(usage) << ".fi\n"
      << ".SH DESCRIPTION\nSteps Bullet worlds of a RoboCup KidSize field with a humanoid and a "
         "RoboSapien, trains and "
         "evaluates agents for motivated RL of head actuation and imitative RL of dribbling, "
         "writes results.h5 "
         "and prints its summary tables.\n";
  const std::pair<const char*, po::options_description> commands[] = {
      {"run", RunOptionsDescription()},         {"merge", MergeOptionsDescription()},
      {"report", ReportOptionsDescription()},   {"export", ExportOptionsDescription()},
      {"inspect", InspectOptionsDescription()}, {"replay", ReplayOptionsDescription()}};
  man << ".SH COMMANDS\n";
  for (const auto& [name, options] : commands)
    man << ".SS " << name << "\n.nf\n" << Roff(ToText(options)) << ".fi\n";
  man << ".SS teleop\n.nf\n" << Roff(ToText(TeleopOptionsDescription())) << ".fi\n";
  man << ".SS demos\n.nf\n" << Roff(DemosHelpText()) << ".fi\n";
  man << ".SH CONFIG KEYS\nINI sections; every key has a default, later files override earlier "
         "ones, --set overrides "
         "files.\n.nf\n"
      << Roff(farm::ExperimentSchema().HelpText()) << ".fi\n"
      << ".SH EXIT STATUS\n.TP\n0\ndone\n.TP\n1\ninternal error\n.TP\n2\nbad input (usage, config, "
         "asset, file, full "
         "disk); existing results are left as they were\n.TP\n130\ninterrupted after a checkpoint; "
         "the message prints "
         "the command that resumes\n"
      << ".SH ENVIRONMENT\n.TP\nHEADSTART_ASSETS\nassets folder when run.assets is empty: the "
         "robots' robots/*.urdf, and relative dribble.expert_file and duel.expert_file not found "
         "in the working directory (default: share/headstart/assets beside the installed "
         "executable, else the source tree's assets/)\n.TP\nCOLUMNS\nwidth of report "
         "tables when stdout "
         "is not a terminal (default 100)\n"
      << ".SH FILES\n.TP\nruns/NAME\\-TIME/\nconfig.ini, provenance.txt, results.h5 and, while "
         "running, jobs/ with one "
         "checkpoint per job\n.TP\nshare/headstart/configs/\nthe example configs (smoke.ini, "
         "reproduce.ini, ...)\n";
  return man.str();
}

int RunCommand(const std::vector<std::string>& args) {
  // First, so that a SIGTERM during start-up also stops cleanly (exit 130) instead of killing.
  farm::InstallStopSignals();
  const po::options_description options = RunOptionsDescription();
  po::positional_options_description positional;
  positional.add("config", -1);
  const po::variables_map vm = Parse(args, options, positional);
  if (vm.count("help")) {
    std::cout << options
              << "\nExit codes: 0 done, 2 bad input, 1 internal error, 130 interrupted (resume "
                 "with --resume).\n"
              << "\nConfig keys (INI sections; every key has a default):\n\n"
              << farm::ExperimentSchema().HelpText();
    return farm::kExitDone;
  }
  farm::RunOptions run;
  if (vm.count("threads")) {
    run.threads = vm["threads"].as<int>();
    if (run.threads < 0 || run.threads > MaxThreads()) {
      throw InputError("--threads " + std::to_string(run.threads) +
                       " is out of range: allowed 0 .. " + std::to_string(MaxThreads()) +
                       " (0 = all cores)");
    }
  }
  if (vm.count("out")) run.out_dir = vm["out"].as<std::string>();
  run.resume = vm.count("resume") > 0;
  run.resume_if_present = vm.count("resume-if-present") > 0;
  if (run.resume && run.resume_if_present)
    throw InputError("give one of --resume and --resume-if-present");
  if (vm.count("shard")) run.shard = farm::ParseShard(vm["shard"].as<std::string>(), "--shard");
  run.dry_run = vm.count("dry-run") > 0;
  if (run.dry_run)
    farm::InstallImmediateStopSignals("\nheadstart: dry run interrupted (it writes nothing)\n");
  run.quiet = vm.count("quiet") > 0;
  if (vm.count("record")) {
    for (const std::string& spec : vm["record"].as<std::vector<std::string>>())
      run.record.push_back(farm::ParseRecordSpec(spec));
  }
  run.force = vm.count("force") > 0;
  if (run.force && !run.resume && !run.resume_if_present)
    throw InputError(
        "--force applies to a resume only: give it with --resume or --resume-if-present");
  if ((run.resume || run.resume_if_present) && run.out_dir.empty()) {
    throw InputError(std::string(run.resume ? "--resume" : "--resume-if-present") +
                     " needs --out DIR, the run to continue");
  }
  std::vector<std::string> files;
  if (vm.count("config")) files = vm["config"].as<std::vector<std::string>>();
  if (files.empty())
    throw InputError("run needs at least one CONFIG.ini (see headstart run --help)");
  for (const auto& file : files) {
    if (file.find('=') != std::string::npos && !std::filesystem::exists(file)) {
      throw InputError(file + ": no such config file; did you mean --set " + file + "?");
    }
  }
  std::vector<std::string> sets;
  if (vm.count("set")) sets = vm["set"].as<std::vector<std::string>>();
  if (vm.count("seed")) sets.push_back("run.seed=" + vm["seed"].as<std::string>());
  auto config =
      std::make_shared<const io::Config>(io::LoadConfig(farm::ExperimentSchema(), files, sets));
  farm::ExperimentSpec experiment = farm::BuildExperiment(config);
  farm::CheckRecordSpecs(run.record, experiment);
  for (const std::string& note : experiment.notes) std::cerr << "headstart: note: " << note << "\n";
  // The dry run of a run into an existing folder checks the builds a resume and the merge would.
  if (!run.dry_run || !run.out_dir.empty())
    experiment.provenance = farm::RunProvenance(experiment, files);
  // The command a user copies to resume, from any folder (a Slurm script, another shell): run
  // from this folder, since config files, run.assets and expert files may be relative to it;
  // every argument quoted for the shell where it needs it, and the options that shape the run
  // kept (without --record a resume records no replays).
  std::error_code no_cwd;
  const std::filesystem::path cwd = std::filesystem::current_path(no_cwd);
  run.resume_hint = no_cwd ? std::string() : "cd " + farm::ShellWord(cwd.string()) + " && ";
  // The robots' URDFs may come from $HEADSTART_ASSETS, which another shell may not have set.
  if (const char* assets = std::getenv("HEADSTART_ASSETS"); assets && *assets)
    run.resume_hint += "env HEADSTART_ASSETS=" + farm::ShellWord(assets) + " ";  // csh too
  // This executable by its absolute path: a build tree's (tools/run) is not on PATH, and another
  // headstart there would be refused as a different build.
  std::error_code no_exe;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", no_exe);
  run.resume_hint += (no_exe ? std::string("headstart") : farm::ShellWord(exe.string())) + " run";
  for (const auto& file : files) run.resume_hint += " " + farm::ShellWord(file);
  for (const auto& set : sets) run.resume_hint += " --set " + farm::ShellWord(set);
  if (vm.count("record")) {
    for (const std::string& spec : vm["record"].as<std::vector<std::string>>())
      run.resume_hint += " --record " + farm::ShellWord(spec);
  }
  if (vm.count("threads")) run.resume_hint += " --threads " + std::to_string(run.threads);
  if (run.quiet) run.resume_hint += " --quiet";
  // A forced resume's checkpoints of unfinished jobs are still the other build's.
  if (run.force) run.resume_hint += " --force";
  return farm::RunExperiment(experiment, run);
}

int MergeCommand(const std::vector<std::string>& args) {
  const po::options_description options = MergeOptionsDescription();
  po::positional_options_description positional;
  positional.add("dir", 1);
  const po::variables_map vm = Parse(args, options, positional);
  if (vm.count("help")) {
    std::cout
        << options
        << "\nChecks that every shard of one run (same config, same headstart version, same N) is "
           "there and\n"
           "finished, then writes results.h5 with the summaries, equal to a one-process run's.\n"
           "Exit codes: 0 merged, 2 bad input (missing, unfinished or mismatched shards; nothing "
           "written), 1 internal error, 130 interrupted (the shards as they were; merge again).\n";
    return farm::kExitDone;
  }
  if (!vm.count("dir")) throw InputError("merge needs the shards' folder: headstart merge DIR");
  // results.h5 appears only complete (written to a temporary, then renamed), and the shards are
  // only read: an interrupted merge loses nothing. True at any moment, also once it is written.
  farm::InstallImmediateStopSignals(
      "\nheadstart: merge interrupted; the shards are as they were, and a results.h5 in the "
      "output folder is complete (it is written whole, then renamed); without one, run the merge "
      "again\n");
  const std::string out = vm.count("out") ? vm["out"].as<std::string>() : std::string();
  const std::filesystem::path results = farm::MergeShards(vm["dir"].as<std::string>(), out);
  if (!vm.count("quiet")) std::cout << io::ReportText(results.string(), io::ReportFormat::kText);
  std::cerr << "results: " << results.string() << "\n";
  return farm::kExitDone;
}

namespace {

// A run folder without results.h5: says what to do, for a run, one shard of a sharded run (in
// DIR/shard-K-of-N) or the shards' folder. Returns when the folder is none of these.
void ExplainNoResults(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  // Judged by the folder's real name ("." inside a shard folder, "DIR/"), named as given.
  std::error_code error;
  fs::path folder = fs::absolute(dir, error).lexically_normal();
  if (folder.filename().empty()) folder = folder.parent_path();
  const std::optional<farm::ShardId> shard = farm::ShardOfFolderName(folder.filename().string());
  if (shard && fs::exists(dir / "config.ini")) {
    fs::path up = (dir / "..").lexically_normal();  // "shm/" for shm/shard-1-of-2: drop the '/'
    if (up.filename().empty() && up != up.root_path()) up = up.parent_path();
    const std::string parent = up.empty() ? "." : up.string();
    throw InputError(
        dir.string() + ": shard " + std::to_string(shard->index) + " of " +
        std::to_string(shard->count) + " of a sharded run, which has no results of its own: " +
        (fs::exists(dir / farm::kShardManifest)
             ? std::string("it has finished; ")
             : "resume it with headstart run CONFIG... --shard " + shard->text() +
                   " --resume --out " + parent + ", then ") +
        "headstart merge " + parent + " once every shard has finished, and report " + parent);
  }
  if (fs::exists(dir / "config.ini")) {
    throw InputError(dir.string() +
                     ": no results.h5: the run has not finished (resume it with headstart run "
                     "CONFIG... --resume --out " +
                     dir.string() + ")");
  }
  for (const auto& entry : fs::directory_iterator(dir, error)) {
    if (entry.is_directory(error) && farm::ShardOfFolderName(entry.path().filename().string())) {
      throw InputError(dir.string() +
                       ": no results.h5: a sharded run not merged yet (headstart merge " +
                       dir.string() + " once every shard has finished)");
    }
  }
}

}  // namespace

int ReportCommand(const std::vector<std::string>& args) {
  const po::options_description options = ReportOptionsDescription();
  po::positional_options_description positional;
  positional.add("dir", 1);
  const po::variables_map vm = Parse(args, options, positional);
  if (vm.count("help")) {
    std::cout << options;
    return farm::kExitDone;
  }
  if (!vm.count("dir")) throw InputError("report needs a run folder: headstart report DIR");
  std::string path = vm["dir"].as<std::string>();
  if (std::filesystem::is_directory(path)) {
    const std::filesystem::path dir = path;
    path = (dir / "results.h5").string();
    if (!std::filesystem::exists(path)) ExplainNoResults(dir);
  }
  // A file without the checksum block is read in a child process (app/unchecked_read.hpp).
  return ReadPossiblyUncheckedHdf5(path, [&] {
    io::ReportOptions report;
    report.format = io::ParseReportFormat(vm["format"].as<std::string>());
    if (vm.count("table")) report.tables = vm["table"].as<std::vector<std::string>>();
    if (vm.count("columns")) {
      std::stringstream list(vm["columns"].as<std::string>());
      for (std::string item; std::getline(list, item, ',');) {
        boost::algorithm::trim(item);  // "goal_rate, qhat_goal_rate" as written in a shell
        if (!item.empty()) report.columns.push_back(item);
      }
    }
    if (vm.count("width")) {
      const int width = vm["width"].as<int>();
      if (width < 20 || width > 10000)
        throw InputError("--width " + std::to_string(width) +
                         " is out of range: allowed 20 .. 10000");
      report.width = static_cast<std::size_t>(width);
    }
    if (vm.count("csv-dir")) {
      // The files are CSV and only their paths are printed: another --format would be ignored.
      if (!vm["format"].defaulted() && vm["format"].as<std::string>() != "csv") {
        throw InputError("--csv-dir writes CSV files and prints their paths; --format " +
                         vm["format"].as<std::string>() + " does not apply: give one of the two");
      }
      for (const auto& written : io::WriteCsvTables(path, report, vm["csv-dir"].as<std::string>()))
        std::cout << written << "\n";
      return farm::kExitDone;
    }
    std::cout << io::ReportText(path, report);
    return farm::kExitDone;
  });
}

int ExportCommand(const std::vector<std::string>& args) {
  const po::options_description options = ExportOptionsDescription();
  po::positional_options_description positional;
  positional.add("results", 1);
  const po::variables_map vm = Parse(args, options, positional);
  if (vm.count("help")) {
    std::cout << options
              << "\nWrites one job's Q table (with visit counts) or Fourier weights, its actions "
                 "and its full state\n"
                 "encoding into a checksummed policy file that include/headstart/policy.hpp reads "
                 "on a robot.\n";
    return farm::kExitDone;
  }
  if (!vm.count("results"))
    throw InputError(
        "export needs a results file: headstart export DIR/results.h5 --job ID --out FILE.policy");
  if (!vm.count("job"))
    throw InputError("export needs --job ID (headstart inspect FILE lists the exportable jobs)");
  if (!vm.count("out")) throw InputError("export needs --out FILE.policy");
  std::string path = vm["results"].as<std::string>();
  if (std::filesystem::is_directory(path))
    path = (std::filesystem::path(path) / "results.h5").string();
  if (!std::filesystem::exists(path)) throw InputError(path + ": no such file");
  const std::string out = vm["out"].as<std::string>();
  return ReadPossiblyUncheckedHdf5(path, [&] {
    io::ExportPolicy(path, vm["job"].as<std::string>(), out);
    std::cout << "wrote " << out << "\n" << io::InspectPolicyText(out);
    if (const std::string note = io::ActedByNoteOfJob(path, vm["job"].as<std::string>());
        !note.empty())
      std::cout << "note: " << note << "\n";
    return farm::kExitDone;
  });
}

int InspectCommand(const std::vector<std::string>& args) {
  const po::options_description options = InspectOptionsDescription();
  po::positional_options_description positional;
  positional.add("file", 1);
  const po::variables_map vm = Parse(args, options, positional);
  if (vm.count("help")) {
    std::cout << options;
    return farm::kExitDone;
  }
  if (!vm.count("file")) throw InputError("inspect needs a file: headstart inspect FILE");
  std::string path = vm["file"].as<std::string>();
  if (std::filesystem::is_directory(path))
    path = (std::filesystem::path(path) / "results.h5").string();
  if (!std::filesystem::exists(path)) throw InputError(path + ": no such file");
  // Typed and sized before it is opened: a pipe would block the open.
  if (!std::filesystem::is_regular_file(path)) {
    throw InputError(path +
                     ": not a regular file (a device, pipe or socket), neither a headstart policy "
                     "file nor a results.h5");
  }
  std::error_code size_error;
  if (std::filesystem::file_size(path, size_error) == 0 && !size_error) {
    throw InputError(path +
                     ": the file is empty, neither a headstart policy file nor a results.h5");
  }
  // Chosen by content, not by the file name: a policy starts with its magic, anything else must
  // be a results.h5 (H5File names the file when it is not HDF5).
  if (io::IsPolicyFile(path)) {
    std::cout << io::InspectPolicyText(path);
    return farm::kExitDone;
  }
  return ReadPossiblyUncheckedHdf5(path, [&] {
    try {
      std::cout << io::InspectResultsText(path) << io::ExportableJobsText(path);
    } catch (const InputError& error) {
      if (std::string(error.what()).find("not an HDF5 file") == std::string::npos) throw;
      throw InputError(path +
                       ": neither a headstart policy file (it does not start with HSPOLICY) nor a "
                       "results.h5 (it is not an HDF5 file)");
    }
    return farm::kExitDone;
  });
}

int ReplayCommand(const std::vector<std::string>& args) {
  const po::options_description options = ReplayOptionsDescription();
  po::positional_options_description positional;
  positional.add("run", 1);
  const po::variables_map vm = Parse(args, options, positional);
  if (vm.count("help")) {
    std::cout << options
              << "\nRe-simulates episodes 0..N of the job from the run's config.ini and seeds "
                 "(with the jobs it\n"
                 "depends on rebuilt from results.h5), checks that every row equals the stored one "
                 "(exit 1,\n"
                 "showing both rows, if not), and writes episode N's replay. Nothing is written on "
                 "an error.\n";
    return farm::kExitDone;
  }
  if (!vm.count("run"))
    throw InputError("replay needs a run folder: headstart replay RUN_DIR --job ID --episode N");
  if (!std::filesystem::exists(vm["run"].as<std::string>())) {
    throw InputError(vm["run"].as<std::string>() +
                     ": no such run folder or file (replay takes a run folder, a demos.h5 or a "
                     "stored replay .h5)");
  }
  const bool stored_replay = std::filesystem::is_regular_file(vm["run"].as<std::string>());
  // A damaged or foreign file is said to be one, not taken for a file of another kind.
  if (stored_replay) (void)io::H5File(vm["run"].as<std::string>(), io::H5File::Mode::kReadOnly);
  if (!stored_replay && !vm.count("job"))
    throw InputError("replay needs --job ID (headstart inspect RUN_DIR/results.h5 lists the jobs)");
  if (!stored_replay && !vm.count("episode"))
    throw InputError("replay needs --episode N (0-based)");
  std::string format = vm["format"].as<std::string>();
  if (format != "html" && format != "h5")
    throw InputError("--format " + format + ": allowed html or h5");
  // --out's extension and --format agree: HDF5 bytes in an .html file (or a page in an .h5) open
  // as garbage. Without --format the extension decides.
  std::string implied;
  // A stored replay only becomes a page: its own check below says so.
  const bool page_of_stored = stored_replay && !teleop::IsDemoFile(vm["run"].as<std::string>());
  if (vm.count("out")) {
    std::string extension = std::filesystem::path(vm["out"].as<std::string>()).extension();
    for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (extension == ".html" || extension == ".htm") implied = "html";
    if (extension == ".h5" || extension == ".hdf5") implied = "h5";
    if (!implied.empty() && implied != format && !page_of_stored) {
      if (!vm["format"].defaulted()) {
        throw InputError("--out " + vm["out"].as<std::string>() + " and --format " + format +
                         " disagree: an " + extension + " file holds " +
                         (implied == "h5" ? "HDF5" : "a page") + "; give --format " + implied +
                         " or another --out");
      }
      format = implied;
    }
  }
  const std::int64_t episode = vm.count("episode") ? vm["episode"].as<std::int64_t>() : 0;
  if (episode < 0) throw InputError("--episode " + std::to_string(episode) + ": allowed 0 or more");
  const std::string run_or_file = vm["run"].as<std::string>();
  if (std::filesystem::is_regular_file(run_or_file)) {
    // A demonstration, re-simulated (app/teleop_command.cpp).
    if (teleop::IsDemoFile(run_or_file)) {
      if (!vm.count("out") || !vm.count("episode"))
        throw InputError("replay DEMO_DIR/demos.h5 needs --episode N and --out FILE");
      if (vm.count("job")) {
        throw InputError(run_or_file + ": --job " + vm["job"].as<std::string>() +
                         ": a demonstrations file holds one job's episodes; give --episode N "
                         "alone (headstart demos inspect lists them)");
      }
      return ReplayDemoCommand(run_or_file, episode, vm["out"].as<std::string>(), format);
    }
    if (vm.count("job")) {
      throw InputError(run_or_file +
                       ": --job re-simulates a run's episode: give the run's folder "
                       "(the one holding results.h5 and config.ini), not a file");
    }
    // A stored replay (--format h5, or headstart run --record) turned into a page.
    if (!vm.count("out") || implied == "h5")
      throw InputError("replay FILE.h5 needs --out FILE.html (a stored replay becomes a page)");
    if (!vm["format"].defaulted() && format != "html") {
      throw InputError(run_or_file + ": --format " + format +
                       ": a stored replay is HDF5 already and only becomes a page; allowed "
                       "--format html or none");
    }
    if (vm.count("episode")) {
      throw InputError(run_or_file + ": --episode " + std::to_string(episode) +
                       ": a stored replay holds one episode (its name says which); give no "
                       "--episode, or the run's folder with --job and --episode");
    }
    const std::string out = vm["out"].as<std::string>();
    io::RequireOutputFile(out, "replay", {run_or_file});
    io::RequireOutputFolder(out, "--out");
    io::WriteReplayHtml(out, io::ReadReplayH5(run_or_file));
    std::cout << "wrote " << out << "\n";
    return farm::kExitDone;
  }
  const std::string job = vm["job"].as<std::string>();
  const farm::FinishedRun folder = farm::OpenFinishedRun(vm["run"].as<std::string>());
  const std::string out = vm.count("out") ? vm["out"].as<std::string>()
                                          : farm::ReplayPath(folder.dir, job, episode, format);
  io::RequireOutputFile(out, "replay", {folder.results_path, folder.config_path});
  if (vm.count("out")) {
    io::RequireOutputFolder(out, "--out");
  } else if (std::error_code unreadable;
             std::filesystem::exists(std::filesystem::path(out).parent_path(), unreadable) &&
             !std::filesystem::is_directory(std::filesystem::path(out).parent_path(), unreadable)) {
    const std::filesystem::path replays = std::filesystem::path(out).parent_path();
    // The default's folder is made after the re-simulation: refused before it, not after.
    throw InputError(replays.string() +
                     " is not a folder, so the replay cannot go there; give --out FILE");
  }
  farm::Resimulation result = farm::Resimulate(folder, job, episode, true);
  if (result.first_difference >= 0) {
    std::cerr << "headstart: replay of " << job << " episode " << result.first_difference
              << " does not reproduce " << folder.results_path << ":\n"
              << result.difference << "\n";
    return farm::kExitInternal;
  }
  const tasks::EpisodeRecord& row = result.replayed.back();
  io::Replay replay = std::move(*result.replay);
  farm::DescribeReplay(replay, std::filesystem::path(folder.dir).filename().string(), result.job,
                       row);
  // Only now, with everything checked, anything is written (the default lands in RUN_DIR/replays).
  if (!vm.count("out")) {
    std::error_code error;
    std::filesystem::create_directories(std::filesystem::path(out).parent_path(), error);
    if (error) {
      throw InputError(std::filesystem::path(out).parent_path().string() +
                       ": cannot make the replays folder (" + error.message() +
                       "); give --out FILE");
    }
  }
  if (format == "html")
    io::WriteReplayHtml(out, replay);
  else
    io::WriteReplayH5(out, replay);
  std::cout << "replayed " << job << " episodes 0.." << episode
            << ": every row equals results.h5 (episode " << episode << ": return "
            << row.return_value << ", decisions " << row.decisions << ", goals " << row.goals
            << ", final reward " << row.final_reward << ")\nwrote " << out << " ("
            << replay.frames() << " frames)\n";
  return farm::kExitDone;
}

}  // namespace headstart::app
