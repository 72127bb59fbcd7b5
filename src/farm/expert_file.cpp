#include "farm/expert_file.hpp"

#include <optional>
#include <variant>

#include "core/error.hpp"
#include "farm/experiment.hpp"
#include "io/h5.hpp"
#include "io/report.hpp"
#include "io/results_layout.hpp"

namespace headstart::farm {

namespace layout = io::layout;

ExpertFile ReadExpertFile(const io::Config& c, const std::string& file_key,
                          const std::string& job_key) {
  ExpertFile out;
  out.path = ResolveInputFile(c, file_key);
  out.job = c.GetString(job_key);
  if (out.path.empty()) {
    const std::string expert_key = file_key.substr(0, file_key.find('.')) + ".expert";
    throw InputError(c.PlaceOf({file_key, expert_key}) + ": " + expert_key + " = file needs " +
                     file_key + " (a results.h5)");
  }
  std::optional<io::H5File> file;
  try {
    file.emplace(out.path, io::H5File::Mode::kReadOnly);
    io::RequireResultsFile(*file);
  } catch (const InputError& e) {
    throw InputError(c.Origin(file_key) + ": " + file_key + " = " + out.path + ": " + e.what());
  }
  const std::string group = "/jobs/" + out.job;
  const std::string q_path = group + "/" + layout::kQValues,
                    visits_path = group + "/" + layout::kQVisits;
  if (out.job.empty() || !file->Exists(q_path) || !file->Exists(visits_path)) {
    throw InputError(c.Origin(job_key) + ": " + job_key + " = '" + out.job + "': " + out.path +
                     " has no tabular job of that id (need " + q_path + " and " + visits_path +
                     ")");
  }
  const auto text = [&](const std::string& name) {
    const io::AttributeValue v = file->GetAttribute(group + "/" + layout::kQGroup, name);
    return std::holds_alternative<std::string>(v) ? std::get<std::string>(v) : std::string();
  };
  out.state_encoding = text(layout::kStateEncodingAttribute);
  out.actions = text(layout::kActionsAttribute);
  out.q = file->ReadMatrix(q_path);
  out.visits = file->ReadInts(visits_path);
  if (file->Exists(group + "/" + layout::kEpisodes)) {
    const io::Table table = file->ReadTable(group + "/" + layout::kEpisodes);
    const io::Column* phase = table.Find(layout::kPhaseColumn);
    const io::Column* goals = table.Find(layout::kGoalsColumn);
    if (phase && goals) {
      out.phases = std::get<std::vector<std::string>>(phase->values);
      out.goals = std::get<std::vector<std::int64_t>>(goals->values);
    }
  }
  return out;
}

}  // namespace headstart::farm
