// headstart: the farm's command line. Subcommands run, merge, report, export, inspect; exit codes
// 0 done, 2 bad input, 1 internal error, 130 interrupted.

#include <boost/program_options.hpp>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "app/errors.hpp"
#include "core/error.hpp"
#include "farm/runner.hpp"
#include "io/config.hpp"

#ifndef HEADSTART_VERSION
#define HEADSTART_VERSION "0.0.0"
#endif

namespace po = boost::program_options;

namespace {

constexpr const char* kUsage =
    "usage: headstart <command> [options]\n"
    "\n"
    "commands:\n"
    "  run CONFIG.ini... [--set section.key=value]... [--seed N] [--threads N] [--out DIR]\n"
    "                    [--resume [--force]] [--resume-if-present] [--shard K/N] [--dry-run] "
    "[--quiet]\n"
    "                    [--record JOB_PATTERN:EPISODES]   train and evaluate the configured jobs\n"
    "  merge DIR [--out DIR]                         join the shards of a run into results.h5\n"
    "  report DIR [--format text|markdown|csv|json] [--table NAME]... [--columns A,B] [--width N]\n"
    "             [--csv-dir DIR]                  print the summary tables of a run\n"
    "  export DIR/results.h5 --job ID --out FILE.policy   write a job's values for a robot\n"
    "  inspect FILE                                  describe a results.h5 or a .policy file\n"
    "  replay RUN_DIR --job ID --episode N [--out FILE] [--format html|h5]\n"
    "                                                re-simulate, check and write an episode\n"
    "  replay FILE.h5 --out FILE.html                turn a stored replay into a page\n"
    "  teleop CONFIG.ini... [--set section.key=value]... [--job ID] --out DEMO_DIR [--port P]\n"
    "         [--pacing turn|realtime]         drive the dribble robot, record demos.h5\n"
    "  demos import FILE.csv --config CONFIG.ini... --out DEMOS.h5 [--set ...]\n"
    "                                                encode a robot's log\n"
    "  demos record --driver fsm --config CONFIG.ini... --out DEMOS.h5 [--episodes N]\n"
    "               [--explore P] [--seed-index K] [--set ...]   scripted demonstrations\n"
    "  demos inspect DEMOS.h5                        describe a demonstrations file\n"
    "\n"
    "  headstart --help | --version | --man; every command has --help (man headstart: all of "
    "them).\n"
    "\n"
    "exit codes: 0 done, 2 bad input, 1 internal error, 130 interrupted after a checkpoint.\n"
    "environment: HEADSTART_ASSETS (the assets folder when run.assets is empty: robots/*.urdf and\n"
    "relative expert files), COLUMNS (report width off a terminal).\n";

}  // namespace

namespace {

int RunCommandLine(int argc, char** argv) {
  using namespace headstart;
  if (argc < 2) {
    std::cerr << kUsage;
    return farm::kExitBadInput;
  }
  const std::string command = argv[1];
  if (command == "--help" || command == "-h" || command == "help") {
    std::cout << kUsage;
    return farm::kExitDone;
  }
  if (command == "--man") {
    std::cout << app::ManPage(kUsage, HEADSTART_VERSION);
    return farm::kExitDone;
  }
  if (command == "--version") {
    std::cout << "headstart " << HEADSTART_VERSION << "\n";
    return farm::kExitDone;
  }
  std::vector<std::string> args(argv + 2, argv + argc);
  if (command == "run") return app::RunCommand(args);
  if (command == "merge") return app::MergeCommand(args);
  if (command == "report") return app::ReportCommand(args);
  if (command == "export") return app::ExportCommand(args);
  if (command == "inspect") return app::InspectCommand(args);
  if (command == "replay") return app::ReplayCommand(args);
  if (command == "demos") return app::DemosCommand(args);
  if (command == "teleop") return app::TeleopCommand(args);
  const std::string suggestion = io::ClosestName(
      command,
      {"run", "merge", "report", "export", "inspect", "replay", "demos", "teleop", "help"});
  std::cerr << "headstart: unknown command '" << command << "'"
            << (suggestion.empty() ? "" : ": did you mean '" + suggestion + "'?") << "\n\n"
            << kUsage;
  return farm::kExitBadInput;
}

}  // namespace

int main(int argc, char** argv) {
  int code = headstart::farm::kExitInternal;
  try {
    code = RunCommandLine(argc, argv);
  } catch (...) {
    code = headstart::app::ReportCurrentException();
  }
  return headstart::app::WithOutputWritten(code);
}
