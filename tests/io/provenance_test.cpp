// Provenance: checksums, the text form, the HDF5 form and what counts as a different build.

#include "io/provenance.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.hpp"

namespace headstart::io {
namespace {

namespace fs = std::filesystem;

fs::path Scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("headstart_provenance_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(FileSha256, MatchesTheKnownDigestOfAbc) {
  const fs::path file = Scratch("sha") / "abc.txt";
  std::ofstream(file) << "abc";
  EXPECT_EQ(FileSha256(file.string()),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_THROW(FileSha256((file.parent_path() / "missing").string()), InputError);
}

TEST(BuildProvenance, NamesTheBuildAndTheLibraries) {
  const Provenance p = BuildProvenance();
  for (const char* name : {"git_commit", "git_dirty", "build_type", "compiler", "hdf5_version",
                           "eigen_version", "boost_version", "executable_sha256", "host"}) {
    ASSERT_NE(p.Find(name), nullptr) << name;
    EXPECT_FALSE(p.Find(name)->empty()) << name;
  }
  EXPECT_EQ(p.Find("executable_sha256")->size(), 64u);
  EXPECT_TRUE(*p.Find("git_dirty") == "true" || *p.Find("git_dirty") == "false" ||
              *p.Find("git_dirty") == "unknown");
}

TEST(Provenance, TextAndHdf5RoundTrip) {
  const fs::path dir = Scratch("roundtrip");
  std::ofstream(dir / "a.ini") << "[run]\nname = x\n";
  Provenance p = BuildProvenance();
  AddFile(p, "config", (dir / "a.ini").string());
  AddFile(p, "config", (dir / "a.ini").string());  // once only
  ASSERT_EQ(p.files.size(), 1u);
  EXPECT_EQ(ParseProvenanceText(ProvenanceText(p), "x"), p);
  {
    H5File file((dir / "p.h5").string(), H5File::Mode::kCreate);
    WriteProvenance(file, p);
    file.Close();
  }
  const H5File file((dir / "p.h5").string(), H5File::Mode::kReadOnly);
  const Provenance back = ReadProvenance(file);
  EXPECT_EQ(back.files, p.files);
  for (const auto& [name, value] : p.build) {
    ASSERT_NE(back.Find(name), nullptr) << name;
    EXPECT_EQ(*back.Find(name), value);
  }
  EXPECT_THROW(ParseProvenanceText("no equals sign here\n", "bad.txt"), InputError);
}

TEST(BuildDifferences, ANewCommitOrBinaryDiffersAnotherHostDoesNot) {
  Provenance a = BuildProvenance();
  Provenance b = a;
  for (auto& [name, value] : b.build) {
    if (name == "host") value = "elsewhere";
  }
  EXPECT_TRUE(BuildDifferences(a, b).empty());
  for (auto& [name, value] : b.build) {
    if (name == "executable_sha256") value = std::string(64, '0');
  }
  const auto differences = BuildDifferences(a, b);
  ASSERT_EQ(differences.size(), 1u);
  EXPECT_EQ(differences[0].rfind("executable_sha256: ", 0), 0u);
}

}  // namespace
}  // namespace headstart::io
