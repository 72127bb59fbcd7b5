#pragma once
// A small, checked layer over the HDF5 C API for results and checkpoint files. Every call's return
// is checked and turned into an exception naming the file and the object. Object time tracking is
// off so that identical results give identical files. HDF5 (Debian's serial build) is not
// thread-safe: an open H5File holds a process-wide lock for its whole life, so threads take turns.
// Errors: a missing object or one of the wrong kind when reading is an InputError (the file is the
// user's input); a failed write is an InternalError, or an InputError when the disk or the user is
// the cause (no space, quota, file size limit, read-only file system, permission, not a directory).

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <variant>
#include <vector>

namespace headstart::io {

using AttributeValue = std::variant<std::int64_t, double, std::string>;

/// A column of a compound table: all columns of a table have the same length.
struct Column {
  std::string name;
  std::variant<std::vector<std::int64_t>, std::vector<double>, std::vector<std::string>> values;
};

struct Table {
  std::vector<Column> columns;
  std::size_t rows() const;
  const Column* Find(const std::string& name) const;
};

class H5File {
 public:
  /// kCreate truncates; kCreateChecksummed also reserves the checksum block that
  /// WriteFileAtomically fills. kReadWrite of a checksummed file writes a new checksum at Close().
  enum class Mode { kCreate, kCreateChecksummed, kReadOnly, kReadWrite };
  /// Opens or creates a file. Throws InputError for a file that is missing, not HDF5, damaged
  /// (a checksummed file whose bytes do not match its checksum) or whose directory cannot be
  /// written; the message names the path. Nothing read from a file may claim more bytes than the
  /// file holds (InputError "the file is damaged").
  H5File(const std::string& path, Mode mode);
  ~H5File();
  H5File(H5File&&) noexcept;
  H5File& operator=(H5File&&) noexcept;

  const std::string& path() const;

  // Paths are absolute inside the file ("/jobs/x/episodes"); parent groups are created as needed.
  void CreateGroup(const std::string& path);
  bool Exists(const std::string& path) const;
  /// True for an existing group (false for a dataset or nothing).
  bool IsGroup(const std::string& path) const;
  /// Names of the direct children of a group, sorted.
  std::vector<std::string> Children(const std::string& group) const;

  /// Replaces any attribute of that name. Strings are variable-length UTF-8 scalars: h5py reads
  /// them as str.
  void SetAttribute(const std::string& object_path, const std::string& name,
                    const AttributeValue& value);
  AttributeValue GetAttribute(const std::string& object_path, const std::string& name) const;
  std::vector<std::string> AttributeNames(const std::string& object_path) const;

  /// Datasets created from now on are contiguous (fixed size) instead of chunked and extendible:
  /// for files always rewritten whole, where a chunk index would be most of a small file.
  void SetContiguousDatasets(bool contiguous);

  /// Chunked, extendible 2-D float64 dataset (a vector is written as n x 1). Every Write replaces
  /// an existing dataset at `path`.
  void WriteMatrix(const std::string& path, const Eigen::MatrixXd& values);
  Eigen::MatrixXd ReadMatrix(const std::string& path) const;
  void WriteInts(const std::string& path, const std::vector<std::int64_t>& values);
  std::vector<std::int64_t> ReadInts(const std::string& path) const;
  /// 1-D uint8 dataset (flags); ReadInts reads it back.
  void WriteUint8s(const std::string& path, const std::vector<std::uint8_t>& values);
  /// Fixed-length, NUL-padded UTF-8 strings sized to the longest (h5py: bytes, `.asstr()` for str).
  void WriteStrings(const std::string& path, const std::vector<std::string>& values);
  std::vector<std::string> ReadStrings(const std::string& path) const;

  /// Compound dataset, one row per entry, chunked and extendible; strings are fixed-length fields
  /// sized to the longest value.
  void WriteTable(const std::string& path, const Table& table);
  Table ReadTable(const std::string& path) const;

  /// Flushes to the OS and closes; throws on any failure (a full disk shows up here, not in the
  /// writes). The destructor closes without throwing.
  void Close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// True when `path` (a readable file of 8 bytes or more) does not start with headstart's checksum
/// block: written by another tool, its block stripped, or no HDF5 at all, so H5File would open it
/// unchecked; false for a checksummed file or one that cannot be read.
bool IsUncheckedHdf5(const std::string& path);

/// Writes `path` through a temporary file in the same directory: `fill` writes the file, which is
/// then closed, given its whole-file checksum (HDF5 user block, see h5.cpp), reopened (which
/// checks the checksum) and checked by `verify` (if given), fsynced, renamed over `path`, and the
/// directory fsynced. Existing content at `path` is untouched unless every step succeeds. Throws
/// InputError when the directory is not writable or the disk is full.
void WriteFileAtomically(const std::string& path, const std::function<void(H5File&)>& fill,
                         const std::function<void(const H5File&)>& verify = {});

}  // namespace headstart::io
