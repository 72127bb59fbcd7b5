// Pins the results of small jobs of every task: a checksum of each job's episodes table (column
// names and every value, bit for bit), keyed by job id, against tests/integration/
// pinned_episodes.txt. A refactor must leave them as they are. A change of results is made on
// purpose, in its own commit that says why, after regenerating the file with
//   HEADSTART_UPDATE_PINS=1 build/release/tests/integration/integration_pinned_test

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "cli.hpp"
#include "io/h5.hpp"

namespace headstart::testing {
namespace {

namespace fs = std::filesystem;

// FNV-1a 64 over bytes.
struct Fnv {
  std::uint64_t hash = 14695981039346656037ULL;
  void Add(const void* data, std::size_t size) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) hash = (hash ^ p[i]) * 1099511628211ULL;
  }
  void Add(const std::string& s) { Add(s.c_str(), s.size() + 1); }
};

std::string Checksum(const io::Table& table) {
  Fnv f;
  for (const io::Column& column : table.columns) {
    f.Add(column.name);
    std::visit(
        [&](const auto& values) {
          for (const auto& v : values) {
            if constexpr (std::is_same_v<std::decay_t<decltype(v)>, std::string>)
              f.Add(v);
            else
              f.Add(&v, sizeof v);
          }
        },
        column.values);
  }
  std::ostringstream out;
  out << std::hex << f.hash << " " << std::dec << table.rows() << "x" << table.columns.size();
  return out.str();
}

const fs::path kPinFile = fs::path(HEADSTART_SOURCE_DIR) / "tests/integration/pinned_episodes.txt";

TEST(PinnedResults, EpisodesTablesOfSmallJobsAreUnchanged) {
  const fs::path out = FreshDir("pinned");
  const CommandResult run = RunHeadstart("run " + std::string(HEADSTART_SOURCE_DIR) +
                                         "/tests/configs/pinned.ini --quiet --out " + out.string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  io::H5File file((out / "results.h5").string(), io::H5File::Mode::kReadOnly);
  std::map<std::string, std::string> actual;
  for (const std::string& job : file.Children("/jobs"))
    actual[job] = Checksum(file.ReadTable("/jobs/" + job + "/episodes"));
  ASSERT_EQ(actual.size(), 2u + 4u + 5u);
#ifdef HEADSTART_SANITIZED
  // The pins are the release preset's numbers (-O2). The sanitizer presets build with -O1, whose
  // code rounds some head and scripted physics differently (valgrind finds no uninitialised read
  // on those paths in the release build); here the small jobs only have to run.
  GTEST_SKIP() << "pins hold for the release preset's code generation; this is a sanitizer build";
#endif

  if (const char* update = std::getenv("HEADSTART_UPDATE_PINS");
      update && std::strcmp(update, "1") == 0) {
    std::ofstream pins(kPinFile);
    pins << "# job id, FNV-1a 64 of its episodes table, rows x columns "
            "(tests/integration/pinned_test.cpp)\n";
    for (const auto& [job, sum] : actual) pins << job << " " << sum << "\n";
    GTEST_SKIP() << "rewrote " << kPinFile;
  }
  std::ifstream pins(kPinFile);
  ASSERT_TRUE(pins) << kPinFile << " is missing";
  std::map<std::string, std::string> expected;
  for (std::string line; std::getline(pins, line);) {
    if (line.empty() || line[0] == '#') continue;
    const auto space = line.find(' ');
    expected[line.substr(0, space)] = line.substr(space + 1);
  }
  EXPECT_EQ(actual, expected);
}

}  // namespace
}  // namespace headstart::testing
