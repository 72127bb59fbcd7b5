#pragma once
// The subcommands of `headstart`; each parses its own options and returns an exit code.

#include <boost/program_options/options_description.hpp>
#include <boost/program_options/parsers.hpp>
#include <boost/program_options/variables_map.hpp>
#include <string>
#include <vector>

namespace headstart::app {

/// Parses a command's arguments; an option given as an empty string (--out "") is refused as bad
/// input rather than read as not given.
boost::program_options::variables_map ParseArguments(
    const std::vector<std::string>& args,
    const boost::program_options::options_description& options,
    const boost::program_options::positional_options_description& positional);

int RunCommand(const std::vector<std::string>& args);
int MergeCommand(const std::vector<std::string>& args);
int ReportCommand(const std::vector<std::string>& args);
int ExportCommand(const std::vector<std::string>& args);
int InspectCommand(const std::vector<std::string>& args);
int ReplayCommand(const std::vector<std::string>& args);
int TeleopCommand(const std::vector<std::string>& args);  // app/teleop_command.cpp
boost::program_options::options_description TeleopOptionsDescription();
/// `headstart replay DEMO_DIR/demos.h5 --episode N --out FILE`: re-simulates and checks episode N.
int ReplayDemoCommand(const std::string& path, std::int64_t index, const std::string& out,
                      const std::string& format);
int DemosCommand(const std::vector<std::string>& args);  // app/demos_command.cpp
std::string DemosHelpText();

/// headstart(1) in roff: the usage, every command's options, the config keys, exit codes,
/// environment and files (`headstart --man`, installed as share/man/man1/headstart.1).
std::string ManPage(const std::string& usage, const std::string& version);

}  // namespace headstart::app
