#pragma once
// The subcommands of `headstart`; each parses its own options and returns an exit code.

#include <string>
#include <vector>

namespace headstart::app {

int RunCommand(const std::vector<std::string>& args);
int ReportCommand(const std::vector<std::string>& args);
int ExportCommand(const std::vector<std::string>& args);
int InspectCommand(const std::vector<std::string>& args);
int ReplayCommand(const std::vector<std::string>& args);

}  // namespace headstart::app
