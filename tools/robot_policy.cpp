// Example robot-side program: loads a policy exported by `headstart export` and answers one raw
// observation per stdin line with the greedy action and the Q values. Needs nothing but a C++17
// compiler and the standard library:
//
//   g++ -std=c++17 -O2 -Iinclude tools/robot_policy.cpp -o robot_policy
//   robot_policy FILE.policy < observations.txt
//
// Input: per line, the raw values in the policy's dimension order (see `robot_policy FILE --info`
// or `headstart inspect FILE`), separated by spaces or commas; `nan` means "not seen". Optionally
// `| name name ...` after the values restricts the choice to those actions (Lambda(s)). Empty lines
// and lines starting with # are skipped.
// Output: per observation line, the greedy action's name and then every action's Q value (17
// significant digits, in action order), separated by spaces.
// Exit codes: 0 done, 1 bad policy file, 2 usage, 3 some observation lines were rejected (each is
// reported on stderr with its line number and skipped).

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "headstart/policy.hpp"

namespace {

using headstart::policy::Policy;
using headstart::policy::PolicyError;

void PrintInfo(const Policy& policy, std::ostream& out) {
  const bool tabular = policy.kind() == headstart::policy::Kind::kTabular;
  out << (tabular ? "tabular" : "fourier") << " policy, robot " << policy.robot() << ", task "
      << policy.task() << ", job " << policy.job() << "\n";
  out << "inputs (" << policy.inputs() << "):";
  for (const auto& d : policy.dimensions()) out << " " << d.name;
  out << "\nactions (" << policy.actions().size() << "):";
  for (const auto& a : policy.actions()) out << " " << a;
  out << "\n";
}

// Parses "v v v [| action ...]"; throws PolicyError with what is wrong.
void ParseLine(const Policy& policy, const std::string& line, std::vector<double>& raw,
               std::vector<bool>& allowed) {
  const std::size_t bar = line.find('|');
  std::string values = line.substr(0, bar);
  for (char& c : values) {
    if (c == ',') c = ' ';
  }
  raw.clear();
  std::istringstream words(values);
  for (std::string word; words >> word;) {
    char* end = nullptr;
    const double value = std::strtod(word.c_str(), &end);
    if (end == word.c_str() || *end != '\0') throw PolicyError("'" + word + "' is not a number");
    raw.push_back(value);
  }
  allowed.clear();
  if (bar != std::string::npos) {
    allowed.assign(policy.actions().size(), false);
    std::istringstream names(line.substr(bar + 1));
    for (std::string name; names >> name;) {
      const int index = policy.ActionIndex(name);
      if (index < 0) throw PolicyError("unknown action '" + name + "'");
      allowed[static_cast<std::size_t>(index)] = true;
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::cerr << "usage: robot_policy FILE.policy [--info] < observations\n"
                 "  one observation per line: raw values in dimension order (nan = not seen),\n"
                 "  optionally followed by '| action ...' to restrict the allowed actions;\n"
                 "  prints the greedy action's name and the Q value of every action.\n";
    return 2;
  }
  const bool info_only = argc == 3 && std::string(argv[2]) == "--info";
  if (argc == 3 && !info_only) {
    std::cerr << "robot_policy: unknown option " << argv[2] << "\n";
    return 2;
  }
  Policy policy = [&] {
    try {
      return Policy::Load(argv[1]);
    } catch (const std::exception& error) {
      std::cerr << "robot_policy: " << error.what() << "\n";
      std::exit(1);
    }
  }();
  if (info_only) {
    PrintInfo(policy, std::cout);
    return 0;
  }
  bool rejected = false;
  std::string line;
  std::vector<double> raw;
  std::vector<bool> allowed;
  char number[32];
  for (long line_number = 1; std::getline(std::cin, line); ++line_number) {
    const std::size_t start = line.find_first_not_of(" \t\r");
    if (start == std::string::npos || line[start] == '#') continue;
    try {
      ParseLine(policy, line, raw, allowed);
      const std::vector<double> q = policy.QValues(raw);
      std::cout << policy.actions()[static_cast<std::size_t>(policy.Greedy(q, allowed))];
      for (const double value : q) {
        std::snprintf(number, sizeof number, "%.17g", value);
        std::cout << " " << number;
      }
      std::cout << "\n";
    } catch (const std::exception& error) {
      std::cerr << "robot_policy: line " << line_number << ": " << error.what() << "\n";
      rejected = true;
    }
  }
  std::cout.flush();
  return rejected ? 3 : 0;
}
