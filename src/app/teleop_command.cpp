// `headstart teleop`: a person drives the config's dribble robot from a browser page; every
// finished episode is appended to DEMO_DIR/demos.h5 (README "Driving the robot yourself").

#include <boost/program_options.hpp>
#include <filesystem>
#include <iostream>
#include <optional>
#include <vector>

#include "app/commands.hpp"
#include "core/error.hpp"
#include "farm/experiment.hpp"
#include "farm/results_file.hpp"
#include "farm/run_folder.hpp"
#include "farm/runner.hpp"
#include "farm/task_kinds.hpp"
#include "io/config.hpp"
#include "io/demo_file.hpp"
#include "io/file_system.hpp"
#include "io/replay.hpp"
#include "teleop/server.hpp"
#include "teleop/session.hpp"

#ifndef HEADSTART_VERSION
#define HEADSTART_VERSION "0.0.0"
#endif

namespace headstart::app {

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace {

// The folders teleop makes for --out (the folder and the parents it lacked), removed again when
// they hold nothing but the lock file: a teleop that could not start (the port in use, a demos
// file of another config) or recorded nothing leaves nothing of its own behind. Only folders this
// process created are removed, only when empty, and the lock file only while this process holds
// the lock.
class MadeFolders {
 public:
  /// Creates dir and its missing parents, remembering each level this process created.
  explicit MadeFolders(const fs::path& dir) {
    std::vector<fs::path> missing;  // the --out folder first; a symlink (even dangling) is there
    for (fs::path p = dir; !p.empty() && !fs::exists(fs::symlink_status(p)); p = p.parent_path()) {
      missing.push_back(p);
      if (p == p.parent_path()) break;
    }
    for (auto level = missing.rbegin(); level != missing.rend(); ++level) {
      std::error_code error;
      if (fs::create_directory(*level, error)) made_.insert(made_.begin(), *level);
      if (error) {
        throw InputError("--out " + dir.string() + ": cannot create the folder " + level->string() +
                         ": " + error.message());
      }
    }
    if (!fs::is_directory(dir)) throw InputError("--out " + dir.string() + ": not a folder");
  }
  /// Removes the folders it made that hold nothing (the lock file aside): a session that
  /// recorded nothing leaves nothing behind; one that recorded keeps its folder and lock file.
  ~MadeFolders() {
    if (made_.empty()) return;
    std::error_code ignored;
    if (locked_) {
      bool only_lock = true;
      fs::directory_iterator entry(made_.front(), ignored), end;
      for (; !ignored && entry != end; entry.increment(ignored))  // no throwing in a destructor
        only_lock = only_lock && entry->path().filename() == ".lock";
      if (only_lock && !ignored) fs::remove(made_.front() / ".lock", ignored);
    }
    for (const fs::path& p : made_) fs::remove(p, ignored);  // fails, as meant, unless empty
  }
  MadeFolders(const MadeFolders&) = delete;
  MadeFolders& operator=(const MadeFolders&) = delete;
  /// This process holds the folder's lock: its lock file may go with the folder.
  void Locked() { locked_ = true; }

 private:
  std::vector<fs::path> made_;  // the --out folder first, if this process made it
  bool locked_ = false;
};

}  // namespace

po::options_description TeleopOptionsDescription() {
  po::options_description options("headstart teleop CONFIG.ini... --out DEMO_DIR [options]");
  options.add_options()("help,h", "show this help")(
      "config", po::value<std::vector<std::string>>()->multitoken(),
      "config files; later ones override earlier ones (the world of its first dribble job)")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "override a key: --set section.key=value (repeatable)")(
      "out", po::value<std::string>(),
      "folder of demos.h5 (created; an existing file is continued)")(
      "port", po::value<int>()->default_value(8765),
      "TCP port on 127.0.0.1 (0: any free port; the URL is printed)")(
      "pacing", po::value<std::string>()->default_value("turn"),
      "turn (one decision per key press) | realtime (wall-clock speed, the held key acts)")(
      "job", po::value<std::string>(), "the dribble job whose world to drive (default: the first)");
  return options;
}

int TeleopCommand(const std::vector<std::string>& args) {
  const po::options_description options = TeleopOptionsDescription();
  po::positional_options_description positional;
  positional.add("config", -1);
  const po::variables_map vm = ParseArguments(args, options, positional);
  if (vm.count("help")) {
    std::cout << options
              << "\nServes the teleop page on 127.0.0.1 (one driving client at a time) and appends "
                 "every finished\nepisode to DEMO_DIR/demos.h5; Ctrl-C, SIGTERM or SIGHUP (unless "
                 "ignored, as "
                 "under nohup) stops\nit (the episode in progress is dropped).\nExit codes: 0 "
                 "stopped, 2 bad input (also a "
                 "demos.h5 of another config), 1 internal error.\n";
    return farm::kExitDone;
  }
  std::vector<std::string> files;
  if (vm.count("config")) files = vm["config"].as<std::vector<std::string>>();
  if (files.empty())
    throw InputError("teleop needs at least one CONFIG.ini (see headstart teleop --help)");
  for (const auto& file : files) {
    if (file.find('=') != std::string::npos && !fs::exists(file))
      throw InputError(file + ": no such config file; did you mean --set " + file + "?");
  }
  if (!vm.count("out")) throw InputError("teleop needs --out DEMO_DIR, the folder of demos.h5");
  const teleop::Pacing pacing = teleop::ParsePacing(vm["pacing"].as<std::string>());
  teleop::ValidatePort(vm["port"].as<int>());  // before the folder is made
  std::vector<std::string> sets;
  if (vm.count("set")) sets = vm["set"].as<std::vector<std::string>>();
  const io::Config config = io::LoadConfig(farm::ExperimentSchema(), files, sets);
  const teleop::TeleopWorld world = teleop::TeleopWorldFromConfig(
      config, vm.count("job") ? vm["job"].as<std::string>() : std::string());
  io::DemoHeader header = teleop::TeleopDemoHeader(world, HEADSTART_VERSION);

  const fs::path dir = vm["out"].as<std::string>();
  // The lock outlives the folders' cleanup (destroyed in reverse order): an empty folder and its
  // lock file go while this process still holds the lock, so no other session can be inside it.
  std::optional<farm::FolderLock> lock;
  MadeFolders made(dir);
  lock.emplace(dir);  // one writer per demos file
  made.Locked();
  // Only the demos file's own: --out may be a folder of the user's.
  farm::RemoveStaleTemporaries(dir, "demos.h5");
  const std::string path = (dir / "demos.h5").string();

  // Continuing a file: it must hold this config's demonstrations; numbering goes on after it.
  teleop::TeleopSession::Options session_options;
  session_options.pacing = pacing;
  if (fs::exists(path)) {
    const io::DemoFile existing = io::ReadDemoFile(path);
    if (existing.header.source != header.source) {
      throw InputError(path + ": attribute source is '" + existing.header.source +
                       "', not 'teleop': give another --out for teleop demonstrations");
    }
    if (existing.header.config != header.config) {
      const teleop::TeleopWorld stored = teleop::TeleopWorldFromText(existing.header.config, path);
      // Keys of the other tasks, those that change no result (checkpoints, threads) and the run's
      // name may differ, and the learners' dribble keys (alpha, agents, ...) when the dribble
      // spec, all the episodes are played from besides the shared sections, is the file's: the
      // file keeps its own config, which rebuilds the same world.
      const bool same_dribble_spec = stored.spec == world.spec;
      const auto elsewhere = [same_dribble_spec](const std::string& key) {
        const std::string section = key.substr(0, key.find('.'));
        const bool other_task = section != "dribble" && farm::FindTaskKind(section) != nullptr;
        return other_task || (section == "dribble" && same_dribble_spec) ||
               !farm::AffectsResults(key) || key == "run.name";  // names folders
      };
      std::string keys;
      for (const std::string& key : stored.config->Differences(*world.config)) {
        if (!elsewhere(key)) keys += (keys.empty() ? "" : ", ") + key;
      }
      if (!keys.empty()) {
        throw InputError(path +
                         ": holds demonstrations of another config (attribute config; keys " +
                         keys + "): give the same config, or another --out");
      }
      header.config = existing.header.config;
    }
    for (const io::DemoEpisode& e : existing.episodes) {
      session_options.first_episode = std::max(session_options.first_episode, e.episode + 1);
      session_options.recorded_goals += e.goals;
    }
    session_options.recorded = static_cast<std::int64_t>(existing.episodes.size());
  }
  teleop::TeleopSession session(world, session_options, [&](const io::DemoEpisode& episode) {
    std::size_t index = 0;
    try {
      index = io::AppendDemoEpisode(path, header, episode);
    } catch (const std::exception& e) {
      // The page is told too; the terminal keeps the record of what was lost.
      std::cerr << "teleop: episode " << episode.episode << " was not recorded: " << e.what()
                << "\n";
      throw;
    }
    std::cerr << "teleop: episode " << episode.episode << " (" << episode.decisions()
              << " decisions, goals " << episode.goals << ") appended to " << path << " as "
              << io::DemoEpisodeGroup(index) << "\n";
    return static_cast<std::int64_t>(index) + 1;
  });
  teleop::TeleopServer server(session, vm["port"].as<int>());
  // Printed once the stop signals are caught: whoever reads the URL may signal at once.
  server.Run(true, [&] {
    std::cout << server.url() << std::endl;
    std::cerr << "teleop: driving " << world.job_id << "'s world (" << header.robot << ", "
              << teleop::PacingName(pacing) << " pacing), episode " << session.episode()
              << " next; demonstrations go to " << path << " (" << session_options.recorded
              << " there); open " << server.url() << " in a browser; Ctrl-C stops\n";
  });
  std::cerr << "teleop: stopped; " << session.recorded() << " episodes in " << path << " ("
            << session.summaries().size() << " recorded now)\n";
  return farm::kExitDone;
}

int ReplayDemoCommand(const std::string& path, std::int64_t index, const std::string& out,
                      const std::string& format) {
  const io::DemoFile demos = io::ReadDemoFile(path);
  if (index < 0 || index >= static_cast<std::int64_t>(demos.episodes.size())) {
    throw InputError(path + ": no episode " + std::to_string(index) + " (it holds " +
                     std::to_string(demos.episodes.size()) + " episodes, --episode 0.." +
                     std::to_string(static_cast<std::int64_t>(demos.episodes.size()) - 1) + ")");
  }
  io::RequireOutputFile(out, "replay", {path});
  io::RequireOutputFolder(out, "--out");
  const io::DemoEpisode& demo = demos.episodes[static_cast<std::size_t>(index)];
  if (!demo.reproducible()) {
    throw InputError(path + ": episode " + std::to_string(index) + " (" + demo.pacing +
                     ") has no episode key, so it cannot be re-simulated; only recorded and "
                     "teleop episodes replay (demos inspect shows each episode's source)");
  }
  const teleop::TeleopWorld world = teleop::TeleopWorldFromText(demos.header.config, path);
  teleop::Reproduction result = teleop::ReproduceDemoEpisode(world, demo, true);
  if (!result.difference.empty()) {
    std::cerr << "headstart: demonstration "
              << io::DemoEpisodeGroup(static_cast<std::size_t>(index)) << " of " << path
              << " does not reproduce from its key: " << result.difference << "\n";
    return farm::kExitInternal;
  }
  if (format == "html")
    io::WriteReplayHtml(out, *result.replay);
  else
    io::WriteReplayH5(out, *result.replay);
  std::cout << "re-simulated " << io::DemoEpisodeGroup(static_cast<std::size_t>(index))
            << " (run seed " << demo.run_seed << ", seed index " << demo.seed_index << ", episode "
            << demo.episode << ") with its " << demo.decisions()
            << " recorded actions: every observation, state, reward and end equals demos.h5\nwrote "
            << out << " (" << result.replay->frames() << " frames)\n";
  return farm::kExitDone;
}

}  // namespace headstart::app
