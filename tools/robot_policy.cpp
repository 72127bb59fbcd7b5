// Example robot-side program: loads a policy exported by `headstart export` and answers one raw
// observation per stdin line with the greedy action and the Q values. Needs nothing but a C++17
// compiler and the standard library:
//
//   g++ -std=c++17 -O2 -Iinclude tools/robot_policy.cpp -o robot_policy
//   robot_policy FILE.policy < observations.txt
//
// Input: per line, the raw values in the policy's dimension order (see `robot_policy FILE --info`
// or `headstart inspect FILE`), separated by spaces or commas; `nan` means "not seen". Optionally
// `| name name ...` (spaces or commas between the names) after the values restricts the choice to
// those actions (Lambda(s)). Empty lines and lines starting with # are skipped.
// Output: per observation line, the greedy action's name and then every action's Q value (17
// significant digits, in action order), separated by spaces.
// Exit codes: 0 done, 1 bad policy file or an output write error (e.g. a full disk), 2 usage, 3
// some observation lines were rejected (each is reported on stderr with its line number and
// skipped): a word that is not a whole number (a NUL byte inside it included), a number beyond the
// double range (1e999), a wrong count of values, NaN without a not-seen bin or an unknown action.
//
// It uses the header's error-code API only, so it builds with and without -fno-exceptions, and its
// per-line loop reuses the same buffers: no allocation once they have grown to the line's size.

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include "headstart/policy.hpp"

namespace {

using headstart::policy::Policy;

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

bool IsSeparator(char c) { return c == ' ' || c == '\t' || c == '\r' || c == ','; }

// Parses "v v v [| action ...]" into raw and allowed (one char flag per action, empty = all);
// returns false with *error saying what is wrong.
bool ParseLine(const Policy& policy, const std::string& line, std::vector<double>& raw,
               std::vector<char>& allowed, std::string& word, std::string* error) {
  const std::size_t bar = line.find('|');
  const std::size_t values_end = bar == std::string::npos ? line.size() : bar;
  raw.clear();
  for (std::size_t at = 0; at < values_end;) {
    if (IsSeparator(line[at])) {
      ++at;
      continue;
    }
    std::size_t end = at;
    while (end < values_end && !IsSeparator(line[end])) ++end;
    word.assign(line, at, end - at);
    at = end;
    errno = 0;
    char* stop = nullptr;
    const double value = std::strtod(word.c_str(), &stop);
    // The whole word must be the number: strtod stops at a NUL byte inside the word.
    if (stop == word.c_str() || stop != word.c_str() + word.size()) {
      std::string shown;
      for (const char c : word) shown += c == '\0' ? std::string("\\0") : std::string(1, c);
      *error = "'" + shown + "' is not a number";
      return false;
    }
    if (errno == ERANGE && std::isinf(value)) {
      *error = "'" + word + "' is beyond the range of a double";
      return false;
    }
    raw.push_back(value);
  }
  allowed.clear();
  if (bar != std::string::npos) {
    allowed.assign(policy.actions().size(), 0);
    for (std::size_t at = bar + 1; at < line.size();) {
      if (IsSeparator(line[at])) {
        ++at;
        continue;
      }
      std::size_t end = at;
      while (end < line.size() && !IsSeparator(line[end])) ++end;
      word.assign(line, at, end - at);
      at = end;
      const int index = policy.ActionIndex(word);
      if (index < 0) {
        *error = "unknown action '" + word + "'";
        return false;
      }
      allowed[static_cast<std::size_t>(index)] = 1;
    }
  }
  return true;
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
  Policy policy;
  std::string error;
  if (!policy.TryLoad(argv[1], &error)) {
    std::cerr << "robot_policy: " << error << "\n";
    return 1;
  }
  const auto write_failed = [] {
    std::cerr << "robot_policy: cannot write the answers (standard output: " << std::strerror(errno)
              << ")\n";
    return 1;
  };
  if (info_only) {
    PrintInfo(policy, std::cout);
    std::cout.flush();
    return std::cout ? 0 : write_failed();
  }
  bool rejected = false;
  std::string line, word;
  std::vector<double> raw;
  std::vector<char> allowed;
  bool flags[headstart::policy::kMaxActions];
  std::vector<double> q(policy.actions().size());
  char number[32];
  for (long line_number = 1; std::getline(std::cin, line); ++line_number) {
    const std::size_t start = line.find_first_not_of(" \t\r");
    if (start == std::string::npos || line[start] == '#') continue;
    int action = -1;
    bool ok = ParseLine(policy, line, raw, allowed, word, &error);
    if (ok) {
      for (std::size_t a = 0; a < allowed.size(); ++a) flags[a] = allowed[a] != 0;
      ok = policy.TryGreedyAction(raw.data(), raw.size(), allowed.empty() ? nullptr : flags,
                                  q.data(), q.size(), &action, &error);
    }
    if (!ok) {
      std::cerr << "robot_policy: line " << line_number << ": " << error << "\n";
      rejected = true;
      continue;
    }
    std::cout << policy.actions()[static_cast<std::size_t>(action)];
    for (const double value : q) {
      std::snprintf(number, sizeof number, "%.17g", value);
      std::cout << " " << number;
    }
    std::cout << "\n";
    if (!std::cout) return write_failed();
  }
  std::cout.flush();
  if (!std::cout) return write_failed();
  return rejected ? 3 : 0;
}
