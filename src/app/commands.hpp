#pragma once
// The subcommands of `headstart`; each parses its own options and returns an exit code.

#include <string>
#include <vector>

namespace headstart::app {

int RunCommand(const std::vector<std::string>& args);
int MergeCommand(const std::vector<std::string>& args);
int ReportCommand(const std::vector<std::string>& args);
int ExportCommand(const std::vector<std::string>& args);
int InspectCommand(const std::vector<std::string>& args);
int ReplayCommand(const std::vector<std::string>& args);
int DemosCommand(const std::vector<std::string>& args);  // app/demos_command.cpp
std::string DemosHelpText();

/// headstart(1) in roff: the usage, every command's options, the config keys, exit codes,
/// environment and files (`headstart --man`, installed as share/man/man1/headstart.1).
std::string ManPage(const std::string& usage, const std::string& version);

}  // namespace headstart::app
