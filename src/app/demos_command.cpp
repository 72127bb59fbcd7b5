// headstart demos import | record | inspect: demonstrations files (demos.h5) made outside a run.

#include <boost/program_options.hpp>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "app/commands.hpp"
#include "core/error.hpp"
#include "farm/demos.hpp"
#include "farm/experiment.hpp"
#include "farm/runner.hpp"
#include "io/config.hpp"
#include "io/demo_csv.hpp"
#include "io/demo_file.hpp"
#include "io/file_system.hpp"

namespace headstart::app {
namespace {

namespace po = boost::program_options;

po::options_description DemosOptions() {
  po::options_description options(
      "headstart demos import FILE.csv --config CONFIG.ini... --out DEMOS.h5 [--set ...]\n"
      "headstart demos record --driver fsm --config CONFIG.ini... --out DEMOS.h5 [--episodes N]\n"
      "                       [--explore P] [--seed-index K] [--set ...]\n"
      "headstart demos inspect DEMOS.h5");
  options.add_options()("help,h", "show this help")("action", po::value<std::string>(),
                                                    "import | record | inspect")(
      "file", po::value<std::string>(), "import: the CSV log; inspect: the demos.h5")(
      "config", po::value<std::vector<std::string>>()->multitoken(),
      "config files whose dribble keys give the encoding, actions and task (later override "
      "earlier)")("set", po::value<std::vector<std::string>>()->composing(),
                  "override a key: --set section.key=value (repeatable)")(
      "out", po::value<std::string>(), "the demos.h5 to write (must not exist)")(
      "driver", po::value<std::string>()->default_value("fsm"),
      "record: the scripted driver (fsm: the fsm expert's hand-coded behaviour)")(
      "episodes", po::value<std::int64_t>()->default_value(20), "record: episodes to play")(
      "explore", po::value<double>()->default_value(0.0),
      "record: probability of a uniform action instead of the driver's, per decision")(
      "seed-index", po::value<std::int64_t>()->default_value(0),
      "record: the seed index of the episodes' starts (with run.seed)");
  return options;
}

constexpr const char* kDemosHelp =
    "\nimport encodes a robot's CSV log (one row per decision; README \"Demonstrations\" lists "
    "the columns)\nwith the config's dribble encoding; record plays the dribble task with a "
    "scripted driver. Both\nwrite DEMOS.h5 only when every row is valid (exit 2 naming the line "
    "and column otherwise).\nUse the file as an expert with dribble.expert = demos, "
    "dribble.expert_file = DEMOS.h5.\n";

io::Config LoadFor(const po::variables_map& vm, const std::string& action) {
  std::vector<std::string> files;
  if (vm.count("config")) files = vm["config"].as<std::vector<std::string>>();
  if (files.empty()) throw InputError("demos " + action + " needs --config CONFIG.ini");
  std::vector<std::string> sets;
  if (vm.count("set")) sets = vm["set"].as<std::vector<std::string>>();
  return io::LoadConfig(farm::ExperimentSchema(), files, sets);
}

std::string OutPath(const po::variables_map& vm, const std::string& action) {
  if (!vm.count("out")) throw InputError("demos " + action + " needs --out DEMOS.h5");
  const std::string out = vm["out"].as<std::string>();
  // A demos file is appended to by teleop sessions; neither command replaces one.
  if (std::filesystem::exists(out))
    throw InputError("--out " + out + ": exists; give a new file (nothing was written)");
  io::RequireOutputFolder(out, "--out");
  return out;
}

std::string Summary(const io::DemoFile& demos) {
  std::int64_t decisions = 0, goals = 0, terminal = 0, truncated = 0;
  for (const io::DemoEpisode& e : demos.episodes) {
    decisions += static_cast<std::int64_t>(e.decisions());
    goals += e.goals;
    terminal += e.terminal.back();
    truncated += e.truncated.back();
  }
  std::ostringstream out;
  const auto n = static_cast<double>(demos.episodes.size());
  out << demos.episodes.size() << " episodes, " << decisions << " decisions, " << goals
      << " goals (goal rate " << std::fixed << std::setprecision(3)
      << (n > 0 ? static_cast<double>(goals) / n : 0.0) << "), " << terminal << " terminal, "
      << truncated << " truncated; source " << demos.header.source << ", robot "
      << demos.header.robot << ", " << demos.header.states << " states, actions ";
  for (std::size_t a = 0; a < demos.header.actions.size(); ++a)
    out << (a ? "," : "") << demos.header.actions[a];
  out << "\n";
  return out.str();
}

}  // namespace

std::string DemosHelpText() {
  std::ostringstream out;
  out << DemosOptions() << kDemosHelp;
  return out.str();
}

int DemosCommand(const std::vector<std::string>& args) {
  const po::options_description options = DemosOptions();
  po::positional_options_description positional;
  positional.add("action", 1).add("file", 1);
  const po::variables_map vm = ParseArguments(args, options, positional);
  if (vm.count("help") || !vm.count("action")) {
    if (!vm.count("help"))
      throw InputError("demos needs an action: import, record or inspect (see demos --help)");
    std::cout << options << kDemosHelp;
    return farm::kExitDone;
  }
  const std::string action = vm["action"].as<std::string>();
  if (action == "inspect") {
    if (!vm.count("file")) throw InputError("demos inspect needs a file: DEMOS.h5");
    const std::string path = vm["file"].as<std::string>();
    const std::string summary = Summary(io::ReadDemoFile(path));
    std::cout << path << ": " << summary;
    return farm::kExitDone;
  }
  if (action == "import") {
    if (!vm.count("file")) throw InputError("demos import needs the CSV: demos import FILE.csv");
    const std::string csv = vm["file"].as<std::string>();
    const io::Config config = LoadFor(vm, action);
    const std::string out = OutPath(vm, action);
    const io::DemoFile demos = farm::ImportDemos(config, csv, io::ReadDemoCsv(csv));
    io::WriteDemoFile(out, demos);
    std::cout << "wrote " << out << ": " << Summary(demos);
    return farm::kExitDone;
  }
  if (action == "record") {
    if (vm.count("file"))
      throw InputError("demos record takes no file argument (got " + vm["file"].as<std::string>() +
                       "); give --out DEMOS.h5");
    const io::Config config = LoadFor(vm, action);
    const std::string out = OutPath(vm, action);
    farm::ScriptedDemoOptions o;
    o.driver = vm["driver"].as<std::string>();
    o.episodes = vm["episodes"].as<std::int64_t>();
    o.explore = vm["explore"].as<double>();
    o.seed_index = vm["seed-index"].as<std::int64_t>();
    const io::DemoFile demos = farm::RecordScriptedDemos(config, o);
    io::WriteDemoFile(out, demos);
    std::cout << "wrote " << out << ": " << Summary(demos);
    return farm::kExitDone;
  }
  const std::string suggestion = io::ClosestName(action, {"import", "record", "inspect"});
  throw InputError("demos " + action + ": unknown action; allowed: import, record, inspect" +
                   (suggestion.empty() ? "" : " (did you mean " + suggestion + "?)"));
}

}  // namespace headstart::app
