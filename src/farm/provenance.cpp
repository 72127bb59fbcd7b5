#include "farm/provenance.hpp"

#include <fcntl.h>

#include <algorithm>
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
  for (const auto& path : UsedExpertFiles(experiment)) io::AddFile(provenance, "expert", path);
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

std::vector<std::string> ChangedInputFiles(const io::Provenance& before, const io::Provenance& now,
                                           const std::string& before_label,
                                           const std::string& now_label) {
  // Only roles the earlier file records: a run started by a build that did not record experts yet
  // is judged by its robots.
  std::vector<std::string> roles;
  for (const auto& f : before.files) {
    if (f.role != "config" && std::find(roles.begin(), roles.end(), f.role) == roles.end())
      roles.push_back(f.role);
  }
  const auto inputs = [&](const io::Provenance& p) {
    std::vector<std::pair<std::string, std::string>> out;  // role, sha256
    for (const auto& f : p.files) {
      if (std::find(roles.begin(), roles.end(), f.role) != roles.end())
        out.emplace_back(f.role, f.sha256);
    }
    std::sort(out.begin(), out.end());
    return out;
  };
  const auto was = inputs(before), is = inputs(now);
  std::vector<std::string> changed;
  if (was == is) return changed;
  // Only what changed: a file the first has that the second does not, and the other way round.
  const auto describe = [&](const io::Provenance& p, const auto& other, const std::string& label) {
    for (const auto& f : p.files) {
      if (std::find(roles.begin(), roles.end(), f.role) == roles.end()) continue;
      if (std::find(other.begin(), other.end(), std::pair(f.role, f.sha256)) != other.end())
        continue;
      changed.push_back(label + ": " + f.role + " " + f.path + " " + f.sha256);
    }
  };
  describe(before, is, before_label);
  describe(now, was, now_label);
  return changed;
}

io::Provenance WithoutResumeHistory(io::Provenance provenance) {
  std::erase_if(provenance.build,
                [](const auto& entry) { return entry.first == kResumedByOtherBuilds; });
  return provenance;
}

std::string ShardStartMismatch(const io::Provenance& first, const std::string& first_name,
                               const io::Provenance& other, const std::string& other_name) {
  std::vector<std::string> items =
      io::BuildDifferences(WithoutResumeHistory(first), WithoutResumeHistory(other));
  for (const std::string& file : ChangedInputFiles(first, other, first_name, other_name))
    items.push_back("input file of " + file);
  if (items.empty()) return "";
  std::string text = other_name + " was started by another build or with other robot or " +
                     "expert files than " + first_name + ": ";
  for (std::size_t i = 0; i < items.size(); ++i) text += (i ? "; " : "") + items[i];
  return text;
}

namespace {

// The robots and experts a run started with must be the ones it resumes with, byte for byte.
// Config files are not compared here: the results-affecting keys are (CheckSameConfig), so that
// an edited comment does not block a resume.
void CheckResumeInputs(const fs::path& path, const io::Provenance& before,
                       const io::Provenance& now) {
  const std::vector<std::string> changed = ChangedInputFiles(before, now, "started with", "now");
  if (changed.empty()) return;
  std::string list;
  for (const std::string& line : changed) list += "\n  " + line;
  throw InputError(path.string() +
                   ": the run's robot or expert files have changed since it started, so resuming "
                   "would mix results of two experiments; restore them, or start a new --out:" +
                   list);
}

}  // namespace

ResumeBuildCheck CheckResumeBuild(const std::string& out_dir, const ExperimentSpec& experiment,
                                  bool force, bool dry_run) {
  const fs::path path = fs::path(out_dir) / "provenance.txt";
  std::optional<io::Provenance> read = ReadRunProvenance(out_dir);
  if (!read || experiment.provenance.build.empty()) return {};
  io::Provenance& before = *read;
  CheckResumeInputs(path, before, experiment.provenance);
  const std::string* earlier = before.Find(kResumedByOtherBuilds);
  ResumeBuildCheck check;
  check.history = earlier ? *earlier : "";
  const std::vector<std::string> differences = io::BuildDifferences(before, experiment.provenance);
  if (differences.empty()) return check;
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
  std::cerr << "headstart: warning: " << (dry_run ? "the resume would resume" : "resuming")
            << " a run started by a different build (--force):" << list << "\n";
  // Kept in the folder for every later resume and in results.h5: the results mix two programs.
  check.history += (check.history.empty() ? "" : " | ") + item;
  if (earlier) {
    for (auto& [name, value] : before.build) {
      if (name == kResumedByOtherBuilds) value = check.history;
    }
  } else {
    before.build.emplace_back(kResumedByOtherBuilds, check.history);
  }
  check.forced = std::move(before);
  return check;
}

void RecordForcedResume(const std::string& out_dir, const io::Provenance& provenance) {
  WriteTextAtomically(fs::path(out_dir) / "provenance.txt", io::ProvenanceText(provenance));
}

}  // namespace headstart::farm
