#pragma once
// Provenance: which build of headstart made a file, on which machine, from which inputs. Stored
// in results.h5 (/provenance) and in a run folder (provenance.txt, to refuse resuming with a
// different build), printed by `headstart inspect`.

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "io/h5.hpp"

namespace headstart::io {

struct Provenance {
  // In a fixed order: git_commit, git_dirty, build_type, compiler, bullet_version, hdf5_version,
  // eigen_version, boost_version, executable_sha256, host.
  std::vector<std::pair<std::string, std::string>> build;
  // Each input file (config files, URDFs) with its role and SHA-256.
  struct File {
    std::string role;  // "config" | "urdf" | "expert"
    std::string path;
    std::string sha256;
  };
  std::vector<File> files;

  const std::string* Find(const std::string& name) const;
  bool operator==(const Provenance&) const = default;
};

bool operator==(const Provenance::File& a, const Provenance::File& b);

/// The build this process runs (everything but bullet_version, which src/sim knows, and the files).
Provenance BuildProvenance();

/// SHA-256 of a file's bytes as 64 hex digits (sha256sum prints the same). Throws InputError
/// naming the file when it cannot be read.
std::string FileSha256(const std::string& path);

/// SHA-256 of bytes as 64 hex digits.
std::string Sha256Hex(std::string_view bytes);

/// Adds a file with its checksum.
void AddFile(Provenance& provenance, const std::string& role, const std::string& path);

/// Entries of `build` whose values identify the binary (all but host), as "name: a -> b" for
/// each that differs.
std::vector<std::string> BuildDifferences(const Provenance& before, const Provenance& now);

/// "name = value" lines, then "file ROLE SHA256 PATH" lines; ParseProvenanceText reads them back
/// (InputError naming `source` on a malformed line).
std::string ProvenanceText(const Provenance& provenance);
Provenance ParseProvenanceText(const std::string& text, const std::string& source);

/// /provenance: one string attribute per build entry and a table "files" (role, path, sha256).
void WriteProvenance(H5File& file, const Provenance& provenance);
/// Empty when the file has no /provenance (written before it existed).
Provenance ReadProvenance(const H5File& file);

}  // namespace headstart::io
