#include "farm/provenance.hpp"

#include <fcntl.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "core/error.hpp"
#include "farm/run_folder.hpp"
#include "io/file_system.hpp"
#include "sim/bullet_version.hpp"

namespace headstart::farm {

namespace fs = std::filesystem;

io::Provenance RunProvenance(const ExperimentSpec& experiment,
                             const std::vector<std::string>& config_files) {
  io::Provenance provenance = io::BuildProvenance();
  provenance.build.insert(provenance.build.begin() + 4, {"bullet_version", sim::BulletVersion()});
  for (const auto& path : config_files) io::AddFile(provenance, "config", path);
  for (const auto& path : UsedUrdfFiles(experiment)) io::AddFile(provenance, "urdf", path);
  return provenance;
}

std::optional<io::Provenance> ReadRunProvenance(const std::string& dir) {
  const fs::path path = fs::path(dir) / "provenance.txt";
  if (!fs::exists(path)) return std::nullopt;
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return io::ParseProvenanceText(text.str(), path.string());
}

void WriteRunProvenance(const std::string& out_dir, const ExperimentSpec& experiment) {
  if (experiment.provenance.build.empty()) return;
  WriteTextAtomically(fs::path(out_dir) / "provenance.txt",
                      io::ProvenanceText(experiment.provenance));
}

std::string CheckResumeBuild(const std::string& out_dir, const ExperimentSpec& experiment,
                             bool force) {
  const fs::path path = fs::path(out_dir) / "provenance.txt";
  std::optional<io::Provenance> read = ReadRunProvenance(out_dir);
  if (!read || experiment.provenance.build.empty()) return "";
  io::Provenance& before = *read;
  const std::string* earlier = before.Find(kResumedByOtherBuilds);
  std::string history = earlier ? *earlier : "";
  const std::vector<std::string> differences = io::BuildDifferences(before, experiment.provenance);
  if (differences.empty()) return history;
  std::string list, item;
  for (const auto& d : differences) {
    list += "\n  " + d;
    item += (item.empty() ? "" : "; ") + d;
  }
  if (!force) {
    throw InputError(
        path.string() +
        ": the run was started by a different build of headstart, so resuming could "
        "mix results of two programs; resume with that build, or add --force to resume anyway:" +
        list);
  }
  std::cerr << "headstart: warning: resuming a run started by a different build (--force):" << list
            << "\n";
  // Kept in the folder for every later resume and in results.h5: the results mix two programs.
  history += (history.empty() ? "" : " | ") + item;
  if (earlier) {
    for (auto& [name, value] : before.build) {
      if (name == kResumedByOtherBuilds) value = history;
    }
  } else {
    before.build.emplace_back(kResumedByOtherBuilds, history);
  }
  WriteTextAtomically(path, io::ProvenanceText(before));
  return history;
}

}  // namespace headstart::farm
