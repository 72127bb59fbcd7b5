#include "io/provenance.hpp"

#include <hdf5.h>
#include <openssl/evp.h>
#include <unistd.h>

#include <Eigen/Core>
#include <array>
#include <boost/version.hpp>
#include <fstream>
#include <memory>
#include <sstream>

#include "build_info.h"
#include "core/error.hpp"

#ifndef HEADSTART_BUILD_TYPE
#define HEADSTART_BUILD_TYPE "unknown"
#endif

namespace headstart::io {

const std::string* Provenance::Find(const std::string& name) const {
  for (const auto& [key, value] : build) {
    if (key == name) return &value;
  }
  return nullptr;
}

bool operator==(const Provenance::File& a, const Provenance::File& b) {
  return a.role == b.role && a.path == b.path && a.sha256 == b.sha256;
}

namespace {

std::string Hex(const unsigned char* digest, unsigned int length) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  for (unsigned int i = 0; i < length; ++i) {
    hex += kHex[digest[i] >> 4];
    hex += kHex[digest[i] & 15];
  }
  return hex;
}

}  // namespace

std::string Sha256Hex(std::string_view bytes) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  HEADSTART_DEMAND(
      EVP_Digest(bytes.data(), bytes.size(), digest, &length, EVP_sha256(), nullptr) == 1,
      "SHA-256 failed");
  return Hex(digest, length);
}

std::string FileSha256(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot read it to record its checksum");
  const std::unique_ptr<EVP_MD_CTX, void (*)(EVP_MD_CTX*)> context(EVP_MD_CTX_new(),
                                                                   EVP_MD_CTX_free);
  HEADSTART_DEMAND(context && EVP_DigestInit_ex(context.get(), EVP_sha256(), nullptr) == 1,
                   "SHA-256 unavailable");
  std::array<char, 1 << 16> buffer{};
  while (in.read(buffer.data(), buffer.size()) || in.gcount() > 0) {
    HEADSTART_DEMAND(
        EVP_DigestUpdate(context.get(), buffer.data(), static_cast<std::size_t>(in.gcount())) == 1,
        "SHA-256 update failed");
    if (in.eof()) break;
  }
  if (in.bad()) throw InputError(path + ": read error while recording its checksum");
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  HEADSTART_DEMAND(EVP_DigestFinal_ex(context.get(), digest, &length) == 1, "SHA-256 final failed");
  return Hex(digest, length);
}

Provenance BuildProvenance() {
  Provenance p;
  // The headers' version, not H5get_libversion: that call starts libhdf5 before the farm turns off
  // its exit handler (H5dont_atexit), which then crashes at exit after a failed flush.
  const unsigned major = H5_VERS_MAJOR, minor = H5_VERS_MINOR, release = H5_VERS_RELEASE;
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
  std::string executable = "unknown";
  try {
    executable = FileSha256("/proc/self/exe");
  } catch (const InputError&) {
    // Not Linux, or /proc is not mounted: the commit and versions still identify the build.
  }
  p.build = {{"git_commit", HEADSTART_GIT_COMMIT},
             {"git_dirty", HEADSTART_GIT_DIRTY},
             {"build_type", HEADSTART_BUILD_TYPE},
             {"compiler", HEADSTART_COMPILER " " __VERSION__},
             {"hdf5_version",
              std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(release)},
             {"eigen_version", std::to_string(EIGEN_WORLD_VERSION) + "." +
                                   std::to_string(EIGEN_MAJOR_VERSION) + "." +
                                   std::to_string(EIGEN_MINOR_VERSION)},
             {"boost_version", std::to_string(BOOST_VERSION / 100000) + "." +
                                   std::to_string(BOOST_VERSION / 100 % 1000) + "." +
                                   std::to_string(BOOST_VERSION % 100)},
             {"executable_sha256", executable},
             {"host", host}};
  return p;
}

void AddFile(Provenance& provenance, const std::string& role, const std::string& path) {
  for (const auto& file : provenance.files) {
    if (file.role == role && file.path == path) return;
  }
  provenance.files.push_back({role, path, FileSha256(path)});
}

std::vector<std::string> BuildDifferences(const Provenance& before, const Provenance& now) {
  std::vector<std::string> differences;
  for (const auto& [name, value] : now.build) {
    if (name == "host") continue;  // the same binary may resume on another machine
    const std::string* old = before.Find(name);
    if (!old || *old != value)
      differences.push_back(name + ": " + (old ? *old : "(none)") + " -> " + value);
  }
  return differences;
}

std::string ProvenanceText(const Provenance& provenance) {
  std::ostringstream out;
  for (const auto& [name, value] : provenance.build) out << name << " = " << value << "\n";
  for (const auto& file : provenance.files)
    out << "file " << file.role << " " << file.sha256 << " " << file.path << "\n";
  return out.str();
}

Provenance ParseProvenanceText(const std::string& text, const std::string& source) {
  Provenance p;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    if (line.rfind("file ", 0) == 0) {
      std::istringstream words(line.substr(5));
      Provenance::File file;
      words >> file.role >> file.sha256;
      std::getline(words >> std::ws, file.path);
      if (file.path.empty() || file.sha256.size() != 64) {
        throw InputError(source + ":" + std::to_string(number) +
                         ": expected 'file ROLE SHA256 PATH'");
      }
      p.files.push_back(file);
      continue;
    }
    const auto equals = line.find(" = ");
    if (equals == std::string::npos)
      throw InputError(source + ":" + std::to_string(number) + ": expected 'name = value'");
    p.build.emplace_back(line.substr(0, equals), line.substr(equals + 3));
  }
  return p;
}

void WriteProvenance(H5File& file, const Provenance& provenance) {
  file.CreateGroup("/provenance");
  for (const auto& [name, value] : provenance.build) file.SetAttribute("/provenance", name, value);
  Table files;
  std::vector<std::string> role, path, sha256;
  for (const auto& f : provenance.files) {
    role.push_back(f.role);
    path.push_back(f.path);
    sha256.push_back(f.sha256);
  }
  if (files.columns.empty() && !role.empty()) {
    files.columns = {{"role", role}, {"path", path}, {"sha256", sha256}};
    file.WriteTable("/provenance/files", files);
  }
}

Provenance ReadProvenance(const H5File& file) {
  Provenance p;
  if (!file.Exists("/provenance")) return p;
  for (const std::string& name : file.AttributeNames("/provenance")) {
    const AttributeValue value = file.GetAttribute("/provenance", name);
    p.build.emplace_back(
        name, std::holds_alternative<std::string>(value) ? std::get<std::string>(value) : "?");
  }
  if (file.Exists("/provenance/files")) {
    const Table files = file.ReadTable("/provenance/files");
    const auto& role = std::get<std::vector<std::string>>(files.Find("role")->values);
    const auto& path = std::get<std::vector<std::string>>(files.Find("path")->values);
    const auto& sha256 = std::get<std::vector<std::string>>(files.Find("sha256")->values);
    for (std::size_t i = 0; i < role.size(); ++i) p.files.push_back({role[i], path[i], sha256[i]});
  }
  return p;
}

}  // namespace headstart::io
