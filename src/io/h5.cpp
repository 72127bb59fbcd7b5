#include "io/h5.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <set>

#include "core/error.hpp"
#include "headstart/policy.hpp"
#include "io/file_system.hpp"

namespace headstart::io {
namespace {

constexpr std::size_t kChunkBytes = 64 * 1024;

// ---- checksum block ------------------------------------------------------------------------
// Files written by WriteFileAtomically start with an HDF5 user block (which libhdf5 skips) that
// holds a checksum of the file: "HSCHECK1", u64 LE byte count after the block, u64 LE FNV-1a 64
// of every byte after these 24 (the zeros that fill the block, then the HDF5 data). A damaged file
// is refused before libhdf5 parses a byte of it (its parser can crash on hostile metadata), and any
// flipped bit in a checkpoint or results file is found. Files without the block (written by other
// tools) are read unchecked.
constexpr hsize_t kUserBlockBytes = 512;
constexpr char kSealMagic[8] = {'H', 'S', 'C', 'H', 'E', 'C', 'K', '1'};
constexpr unsigned char kHdf5Signature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};

std::uint64_t LoadU64(const unsigned char* bytes) {
  std::uint64_t value = 0;
  for (int i = 0; i < 8; ++i) value |= static_cast<std::uint64_t>(bytes[i]) << (8 * i);
  return value;
}
void StoreU64(unsigned char* bytes, std::uint64_t value) {
  for (int i = 0; i < 8; ++i) bytes[i] = static_cast<unsigned char>(value >> (8 * i));
}

// Reads exactly `size` bytes at `offset` (false at end of file).
bool ReadAt(int descriptor, unsigned char* data, std::size_t size, off_t offset) {
  while (size > 0) {
    const ssize_t n = ::pread(descriptor, data, size, offset);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    data += n;
    size -= static_cast<std::size_t>(n);
    offset += n;
  }
  return true;
}

constexpr hsize_t kSealBytes = 24;  // magic, byte count, checksum

// FNV-1a 64 of every byte after the seal's 24 (the rest of the block included, so no flipped bit
// goes unseen) up to the end of the `content_bytes` after the block; false when unreadable.
bool HashContent(int descriptor, std::uint64_t content_bytes, std::uint64_t* hash) {
  std::vector<unsigned char> buffer(1 << 20);
  std::uint64_t h = policy::Fnv1a64(nullptr, 0);
  const std::uint64_t hashed = kUserBlockBytes - kSealBytes + content_bytes;
  for (std::uint64_t done = 0; done < hashed;) {
    const auto n = static_cast<std::size_t>(std::min<std::uint64_t>(buffer.size(), hashed - done));
    if (!ReadAt(descriptor, buffer.data(), n, static_cast<off_t>(kSealBytes + done))) return false;
    h = policy::Fnv1a64(buffer.data(), n, h);
    done += n;
  }
  *hash = h;
  return true;
}

class Descriptor {
 public:
  Descriptor(const std::string& path, int flags) : fd_(::open(path.c_str(), flags | O_CLOEXEC)) {}
  ~Descriptor() {
    if (fd_ >= 0) ::close(fd_);
  }
  Descriptor(const Descriptor&) = delete;
  Descriptor& operator=(const Descriptor&) = delete;
  int get() const { return fd_; }
  int Close() {
    const int fd = fd_;
    fd_ = -1;
    return ::close(fd);
  }

 private:
  int fd_;
};

// Writes the checksum block of a closed file created with a user block.
void SealFile(const std::string& path) {
  Descriptor file(path, O_RDWR);
  if (file.get() < 0) RaiseErrno(errno, path + ": cannot open to seal");
  struct stat info {};
  if (::fstat(file.get(), &info) != 0) RaiseErrno(errno, path + ": cannot stat to seal");
  HEADSTART_DEMAND(static_cast<hsize_t>(info.st_size) >= kUserBlockBytes,
                   path + " has no user block");
  const auto content = static_cast<std::uint64_t>(info.st_size) - kUserBlockBytes;
  std::uint64_t hash = 0;
  if (!HashContent(file.get(), content, &hash))
    RaiseErrno(errno ? errno : EIO, path + ": cannot read to seal");
  unsigned char block[24];
  std::memcpy(block, kSealMagic, 8);
  StoreU64(block + 8, content);
  StoreU64(block + 16, hash);
  if (::pwrite(file.get(), block, sizeof block, 0) != static_cast<ssize_t>(sizeof block)) {
    RaiseErrno(errno ? errno : EIO, path + ": cannot write its checksum");
  }
  if (file.Close() != 0) RaiseErrno(errno, path + ": cannot close after sealing");
}

// Refuses a sealed file whose content does not match its checksum, and a file whose block was
// overwritten; a file without a block passes unchecked.
void VerifySeal(const std::string& path, std::uint64_t file_bytes) {
  Descriptor file(path, O_RDONLY);
  if (file.get() < 0) RaiseErrno(errno, path + ": cannot open HDF5 file");
  unsigned char head[24] = {};
  if (!ReadAt(file.get(), head, std::min<std::uint64_t>(sizeof head, file_bytes), 0)) {
    RaiseErrno(errno ? errno : EIO, path + ": cannot read");
  }
  if (std::memcmp(head, kHdf5Signature, 8) == 0) return;  // no block: not written by headstart
  if (std::memcmp(head, kSealMagic, 8) != 0) {
    unsigned char signature[8] = {};
    if (file_bytes >= kUserBlockBytes + 8 &&
        ReadAt(file.get(), signature, 8, static_cast<off_t>(kUserBlockBytes)) &&
        std::memcmp(signature, kHdf5Signature, 8) == 0) {
      throw InputError(path +
                       ": cannot open HDF5 file: damaged: its checksum block is overwritten");
    }
    return;  // not HDF5 at all: H5Fopen says so
  }
  const std::uint64_t stored_bytes = LoadU64(head + 8), stored_hash = LoadU64(head + 16);
  if (file_bytes < kUserBlockBytes || stored_bytes != file_bytes - kUserBlockBytes) {
    throw InputError(path + ": cannot open HDF5 file: damaged: " + std::to_string(file_bytes) +
                     " bytes, its checksum block says " +
                     std::to_string(stored_bytes + kUserBlockBytes) + " (truncated or extended)");
  }
  std::uint64_t hash = 0;
  if (!HashContent(file.get(), stored_bytes, &hash))
    RaiseErrno(errno ? errno : EIO, path + ": cannot read");
  if (hash != stored_hash) {
    char text[96];
    std::snprintf(text, sizeof text, "stored 0x%016llx, computed 0x%016llx",
                  static_cast<unsigned long long>(stored_hash),
                  static_cast<unsigned long long>(hash));
    throw InputError(path + ": cannot open HDF5 file: checksum mismatch (" + text +
                     "): the file is damaged or was changed after headstart wrote it");
  }
}

}  // namespace

bool IsUncheckedHdf5(const std::string& path) {
  // Anything but a checksum block: libhdf5 also finds a superblock after another tool's user
  // block (at 512, 1024, 2048, ... bytes), and parses it unchecked.
  // Non-blocking: a pipe's open would wait for a writer (and a pipe is no HDF5 file anyway).
  Descriptor file(path, O_RDONLY | O_NONBLOCK);
  unsigned char head[8] = {};
  return file.get() >= 0 && ReadAt(file.get(), head, sizeof head, 0) &&
         std::memcmp(head, kSealMagic, sizeof head) != 0;
}

namespace {

// An HDF5 failure as it was reported: the error stack (innermost first) and the errno behind it.
struct Failure {
  std::vector<std::string> stack;
  int error_number = 0;
};

herr_t CollectError(unsigned /*n*/, const H5E_error2_t* error, void* data) {
  auto* stack = static_cast<std::vector<std::string>*>(data);
  if (error->desc != nullptr) stack->emplace_back(error->desc);
  return 0;
}

// The errno that HDF5's file driver writes into its messages ("errno = 28, ...").
int ErrnoInStack(const std::vector<std::string>& stack) {
  for (const auto& line : stack) {
    const auto at = line.find("errno = ");
    if (at != std::string::npos) return std::atoi(line.c_str() + at + 8);
  }
  return 0;
}

// Takes and clears the thread's HDF5 error stack. `errno_meaningful` for calls preceded by
// errno = 0, where a set errno belongs to this failure.
Failure CaptureFailure(bool errno_meaningful) {
  const int saved_errno = errno;
  Failure failure;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, CollectError, &failure.stack);
  H5Eclear2(H5E_DEFAULT);
  failure.error_number = ErrnoInStack(failure.stack);
  if (failure.error_number == 0 && errno_meaningful) failure.error_number = saved_errno;
  return failure;
}

// "what: action: reason", the reason from errno, else `detail` and the HDF5 stack.
[[noreturn]] void Raise(const Failure& failure, const std::string& what, const std::string& action,
                        bool input_error, const std::string& detail = "") {
  const std::string reason = UserReason(failure.error_number);
  std::string message = what + ": " + action;
  if (!reason.empty() || !detail.empty()) message += ": " + (reason.empty() ? detail : reason);
  if (reason.empty() && !failure.stack.empty()) {
    message += " (HDF5: " + failure.stack.front();
    if (failure.stack.size() > 1) message += "; " + failure.stack[1];
    message += ")";
  }
  if (!reason.empty() || input_error) throw InputError(message);
  throw InternalError(message);
}

// Owns one HDF5 identifier.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  ~Handle() {
    if (id_ >= 0) closer_(id_);
  }
  Handle(Handle&& other) noexcept : id_(other.id_), closer_(other.closer_) { other.id_ = -1; }
  Handle& operator=(Handle&& other) noexcept {
    std::swap(id_, other.id_);
    std::swap(closer_, other.closer_);
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t get() const { return id_; }
  /// Releases the identifier; the close may write (a dataset's cached chunks), so it is checked.
  herr_t Close() {
    const hid_t id = id_;
    id_ = -1;
    return id >= 0 ? closer_(id) : 0;
  }

 private:
  hid_t id_ = -1;
  Closer closer_ = nullptr;
};

std::vector<std::string> SplitPath(const std::string& path) {
  HEADSTART_DEMAND(!path.empty() && path.front() == '/',
                   "HDF5 path '" + path + "' is not absolute");
  std::vector<std::string> parts;
  std::size_t start = 1;
  while (start <= path.size()) {
    const auto slash = path.find('/', start);
    const auto end = slash == std::string::npos ? path.size() : slash;
    if (end > start) parts.push_back(path.substr(start, end - start));
    start = end + 1;
  }
  return parts;
}

std::string ParentOf(const std::string& path) {
  const auto parts = SplitPath(path);
  std::string parent;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) parent += "/" + parts[i];
  return parent.empty() ? "/" : parent;
}

hsize_t ChunkLength(hsize_t count, std::size_t element_bytes) {
  const hsize_t most = std::max<hsize_t>(1, kChunkBytes / std::max<std::size_t>(1, element_bytes));
  return std::max<hsize_t>(1, std::min(count, most));
}

std::string FixedString(const char* data, std::size_t size) {
  return std::string(data, strnlen(data, size));
}

std::size_t LongestString(const std::vector<std::string>& values) {
  std::size_t longest = 1;  // HDF5 strings have a size of at least 1
  for (const auto& value : values) {
    HEADSTART_DEMAND(value.find('\0') == std::string::npos, "HDF5 strings cannot hold NUL");
    longest = std::max(longest, value.size());
  }
  return longest;
}

}  // namespace

namespace {
// The HDF5 library is built without thread safety: every open file holds this lock for its whole
// life, so the farm's worker threads take turns (recursive: one thread may hold several files).
std::recursive_mutex& LibraryMutex() {
  static std::recursive_mutex mutex;
  return mutex;
}
}  // namespace

struct H5File::Impl {
  std::unique_lock<std::recursive_mutex> library_lock{LibraryMutex()};  // first: released last
  std::string path;
  Mode mode = Mode::kReadOnly;
  hid_t file = -1;
  bool sealed = false;           // reseal at Close (a checksummed file opened for writing)
  std::uint64_t file_bytes = 0;  // size on disk when opened for reading (0: being created)
  bool contiguous = false;       // new datasets without chunks (SetContiguousDatasets)

  // Sizes claimed by a damaged file are refused before anything is allocated for them: nothing
  // read from a file can hold more bytes than the file (no filters are used), plus slack for
  // small fixed overheads.
  void DemandFits(long double bytes, const std::string& object, const std::string& what) const {
    if (file_bytes == 0) return;
    if (bytes > static_cast<long double>(file_bytes) + (1 << 20)) {
      throw InputError(
          What(object) + ": " + what + " of " +
          std::to_string(static_cast<unsigned long long>(std::min<long double>(bytes, 1e19L))) +
          " bytes does not fit in the file's " + std::to_string(file_bytes) +
          " bytes: the file is damaged");
    }
  }

  std::string What(const std::string& object) const {
    return object.empty() ? path : path + ": " + object;
  }

  // A negative return from HDF5 becomes an exception naming the file and the object.
  template <class T>
  T Check(T result, const std::string& object, const std::string& action, bool input_error) const {
    if (result < 0) Raise(CaptureFailure(false), What(object), action, input_error);
    return result;
  }
  Handle Own(hid_t id, Handle::Closer closer, const std::string& object, const std::string& action,
             bool input_error) const {
    return Handle(Check(id, object, action, input_error), closer);
  }
  void CheckClose(Handle& handle, const std::string& object) const {
    Check(handle.Close(), object, "cannot close", false);
  }
  void DemandOpen() const { HEADSTART_DEMAND(file >= 0, "HDF5 file " + path + " is closed"); }
  void DemandWritable() const {
    DemandOpen();
    HEADSTART_DEMAND(mode != Mode::kReadOnly, "HDF5 file " + path + " was opened read-only");
  }

  bool Exists(const std::string& object) const {
    DemandOpen();
    std::string prefix;
    for (const auto& part : SplitPath(object)) {
      prefix += "/" + part;
      if (Check(H5Lexists(file, prefix.c_str(), H5P_DEFAULT), prefix, "cannot look up", true) ==
          0) {
        return false;
      }
    }
    return true;
  }

  Handle OpenObject(const std::string& object) const {
    DemandOpen();
    if (!Exists(object)) throw InputError(What(object) + ": no such group or dataset");
    return Own(H5Oopen(file, object.c_str(), H5P_DEFAULT), H5Oclose, object, "cannot open", true);
  }

  Handle OpenGroup(const std::string& group) const {
    Handle object = OpenObject(group);
    if (H5Iget_type(object.get()) != H5I_GROUP) throw InputError(What(group) + ": not a group");
    return object;
  }

  Handle GroupCreationList() const {
    Handle list =
        Own(H5Pcreate(H5P_GROUP_CREATE), H5Pclose, "", "cannot create property list", false);
    Check(H5Pset_obj_track_times(list.get(), false), "", "cannot disable time tracking", false);
    return list;
  }

  // Creates the group and its missing parents, each with time tracking off (HDF5's own
  // intermediate-group creation would use a default list that records times).
  void EnsureGroup(const std::string& group) {
    DemandWritable();
    std::string prefix;
    for (const auto& part : SplitPath(group)) {
      prefix += "/" + part;
      if (Check(H5Lexists(file, prefix.c_str(), H5P_DEFAULT), prefix, "cannot look up", false) >
          0) {
        Handle existing =
            Own(H5Oopen(file, prefix.c_str(), H5P_DEFAULT), H5Oclose, prefix, "cannot open", false);
        HEADSTART_DEMAND(H5Iget_type(existing.get()) == H5I_GROUP,
                         What(prefix) + " exists and is not a group");
        continue;
      }
      Handle list = GroupCreationList();
      Handle created = Own(H5Gcreate2(file, prefix.c_str(), H5P_DEFAULT, list.get(), H5P_DEFAULT),
                           H5Gclose, prefix, "cannot create group", false);
      CheckClose(created, prefix);
    }
  }

  // A fresh chunked dataset extendible in every dimension (an existing one is replaced).
  Handle CreateDataset(const std::string& object, hid_t file_type, const std::vector<hsize_t>& dims,
                       const std::vector<hsize_t>& chunk) {
    DemandWritable();
    EnsureGroup(ParentOf(object));
    if (Exists(object)) {
      Check(H5Ldelete(file, object.c_str(), H5P_DEFAULT), object, "cannot replace dataset", false);
    }
    const int rank = static_cast<int>(dims.size());
    const std::vector<hsize_t> max_dims(dims.size(), H5S_UNLIMITED);
    Handle space = Own(H5Screate_simple(rank, dims.data(), contiguous ? nullptr : max_dims.data()),
                       H5Sclose, object, "cannot create dataspace", false);
    Handle list =
        Own(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, object, "cannot create property list", false);
    Check(H5Pset_obj_track_times(list.get(), false), object, "cannot disable time tracking", false);
    if (!contiguous)
      Check(H5Pset_chunk(list.get(), rank, chunk.data()), object, "cannot set chunking", false);
    return Own(H5Dcreate2(file, object.c_str(), file_type, space.get(), H5P_DEFAULT, list.get(),
                          H5P_DEFAULT),
               H5Dclose, object, "cannot create dataset", false);
  }

  void WriteAll(Handle& dataset, const std::string& object, hid_t memory_type, const void* data,
                bool empty) {
    if (!empty) {
      Check(H5Dwrite(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), object,
            "cannot write dataset", false);
    }
    CheckClose(dataset, object);
  }

  struct Opened {
    Handle dataset;
    Handle type;
    std::vector<hsize_t> dims;
    H5T_class_t type_class = H5T_NO_CLASS;
  };

  Opened OpenDataset(const std::string& object) const {
    Opened opened;
    opened.dataset = OpenObject(object);
    if (H5Iget_type(opened.dataset.get()) != H5I_DATASET) {
      throw InputError(What(object) + ": not a dataset");
    }
    opened.type =
        Own(H5Dget_type(opened.dataset.get()), H5Tclose, object, "cannot read type", true);
    opened.type_class =
        Check(H5Tget_class(opened.type.get()), object, "cannot read type class", true);
    Handle space =
        Own(H5Dget_space(opened.dataset.get()), H5Sclose, object, "cannot read shape", true);
    const int rank =
        Check(H5Sget_simple_extent_ndims(space.get()), object, "cannot read rank", true);
    if (rank > 32)
      throw InputError(What(object) + ": rank " + std::to_string(rank) + ": the file is damaged");
    opened.dims.resize(static_cast<std::size_t>(rank));
    Check(H5Sget_simple_extent_dims(space.get(), opened.dims.data(), nullptr), object,
          "cannot read shape", true);
    const std::size_t element = H5Tget_size(opened.type.get());
    if (element == 0) throw InputError(What(object) + ": cannot read element size");
    long double bytes = std::max<std::size_t>(element, sizeof(double));
    for (const hsize_t dim : opened.dims) bytes *= static_cast<long double>(dim);
    DemandFits(bytes, object, "a dataset");
    return opened;
  }

  void ReadAll(const Opened& opened, const std::string& object, hid_t memory_type,
               void* data) const {
    hsize_t count = 1;
    for (const hsize_t dim : opened.dims) count *= dim;
    if (count == 0) return;
    Check(H5Dread(opened.dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), object,
          "cannot read dataset", true);
  }

  Handle FixedStringType(std::size_t size, const std::string& object) const {
    Handle type = Own(H5Tcopy(H5T_C_S1), H5Tclose, object, "cannot create string type", false);
    Check(H5Tset_size(type.get(), size), object, "cannot size string type", false);
    Check(H5Tset_strpad(type.get(), H5T_STR_NULLPAD), object, "cannot pad string type", false);
    Check(H5Tset_cset(type.get(), H5T_CSET_UTF8), object, "cannot set string encoding", false);
    return type;
  }

  Handle VariableStringType(const std::string& object) const {
    Handle type = Own(H5Tcopy(H5T_C_S1), H5Tclose, object, "cannot create string type", false);
    Check(H5Tset_size(type.get(), H5T_VARIABLE), object, "cannot size string type", false);
    Check(H5Tset_cset(type.get(), H5T_CSET_UTF8), object, "cannot set string encoding", false);
    return type;
  }
};

std::size_t Table::rows() const {
  return columns.empty()
             ? 0
             : std::visit([](const auto& values) { return values.size(); }, columns.front().values);
}

const Column* Table::Find(const std::string& name) const {
  for (const auto& column : columns) {
    if (column.name == name) return &column;
  }
  return nullptr;
}

H5File::H5File(const std::string& path, Mode mode) : impl_(std::make_unique<Impl>()) {
  // HDF5 1.10 crashes in its exit handler when a file whose flush failed (a full disk) is still
  // registered; every file is closed explicitly, so the handler is not needed. Must come before
  // the library initialises, hence here, under the library lock, on the first open.
  static const bool no_atexit = [] { return H5dont_atexit() >= 0; }();
  (void)no_atexit;
  // HDF5 would print its error stack to stderr itself; our exceptions carry it instead.
  impl_->path = path;
  impl_->Check(H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr), "", "cannot silence HDF5", false);
  impl_->mode = mode;
  Handle access =
      impl_->Own(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "", "cannot create property list", false);
  // Closing the file closes every object still open in it, so Close() really writes everything.
  impl_->Check(H5Pset_fclose_degree(access.get(), H5F_CLOSE_STRONG), "", "cannot set close degree",
               false);
  if (mode == Mode::kCreate || mode == Mode::kCreateChecksummed) {
    Handle creation =
        impl_->Own(H5Pcreate(H5P_FILE_CREATE), H5Pclose, "", "cannot create property list", false);
    if (mode == Mode::kCreateChecksummed) {
      impl_->Check(H5Pset_userblock(creation.get(), kUserBlockBytes), "",
                   "cannot reserve the checksum block", false);
    }
    // The root group is created from this list.
    impl_->Check(H5Pset_obj_track_times(creation.get(), false), "", "cannot disable time tracking",
                 false);
    errno = 0;
    impl_->file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, creation.get(), access.get());
    if (impl_->file < 0) {
      Raise(CaptureFailure(true), path, "cannot create HDF5 file", false);
    }
    return;
  }
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) RaiseErrno(errno, path + ": cannot open HDF5 file");
  if (S_ISDIR(info.st_mode)) throw InputError(path + ": cannot open HDF5 file: is a directory");
  if (!S_ISREG(info.st_mode)) {
    throw InputError(path +
                     ": cannot open HDF5 file: not a regular file (a device, pipe or socket)");
  }
  // libhdf5 1.10 opens an empty file for writing by creating a superblock in it.
  if (info.st_size == 0) throw InputError(path + ": cannot open HDF5 file: the file is empty");
  impl_->file_bytes = static_cast<std::uint64_t>(info.st_size);
  VerifySeal(path, impl_->file_bytes);
  if (mode == Mode::kReadWrite) {
    // Writes invalidate the checksum: Close() writes a new one (when the file had one).
    unsigned char head[8] = {};
    Descriptor file(path, O_RDONLY);
    impl_->sealed =
        file.get() >= 0 && ReadAt(file.get(), head, 8, 0) && std::memcmp(head, kSealMagic, 8) == 0;
    impl_->file_bytes = 0;  // it will grow
  }
  errno = 0;
  impl_->file =
      H5Fopen(path.c_str(), mode == Mode::kReadOnly ? H5F_ACC_RDONLY : H5F_ACC_RDWR, access.get());
  if (impl_->file < 0) {
    const Failure failure = CaptureFailure(true);
    const auto mentions = [&](const char* text) {
      return std::any_of(failure.stack.begin(), failure.stack.end(), [&](const std::string& line) {
        return line.find(text) != std::string::npos;
      });
    };
    if (mentions("already open")) {
      Raise(failure, path, "cannot open HDF5 file", false, "it is already open in this process");
    }
    Raise(failure, path, "cannot open HDF5 file", true,
          mentions("signature not found") ? "not an HDF5 file"
          : mentions("truncated")         ? "the file is truncated"
                                          : "damaged or unreadable");
  }
}

H5File::~H5File() {
  if (impl_ && impl_->file >= 0) {
    H5Fclose(impl_->file);
    H5Eclear2(H5E_DEFAULT);
  }
}

H5File::H5File(H5File&&) noexcept = default;

H5File& H5File::operator=(H5File&& other) noexcept {
  if (this != &other) {
    if (impl_ && impl_->file >= 0) {
      H5Fclose(impl_->file);
      H5Eclear2(H5E_DEFAULT);
    }
    impl_ = std::move(other.impl_);
  }
  return *this;
}

const std::string& H5File::path() const {
  HEADSTART_DEMAND(impl_ != nullptr, "H5File used after a move");
  return impl_->path;
}

void H5File::Close() {
  if (!impl_ || impl_->file < 0) return;
  const hid_t file = impl_->file;
  impl_->file = -1;
  if (impl_->mode != Mode::kReadOnly) {
    // A full disk often shows only here: H5Dwrite succeeded into the cache, H5Fclose may return 0.
    errno = 0;
    if (H5Fflush(file, H5F_SCOPE_LOCAL) < 0) {
      const Failure failure = CaptureFailure(true);
      H5Fclose(file);
      H5Eclear2(H5E_DEFAULT);
      Raise(failure, impl_->path, "cannot flush HDF5 file", false);
    }
  }
  errno = 0;
  if (H5Fclose(file) < 0) Raise(CaptureFailure(true), impl_->path, "cannot close HDF5 file", false);
  if (impl_->sealed) SealFile(impl_->path);
}

void H5File::CreateGroup(const std::string& path) { impl_->EnsureGroup(path); }

void H5File::SetContiguousDatasets(bool contiguous) { impl_->contiguous = contiguous; }

bool H5File::Exists(const std::string& path) const { return impl_->Exists(path); }

bool H5File::IsGroup(const std::string& path) const {
  if (!impl_->Exists(path)) return false;
  H5O_info_t info{};
  impl_->Check(H5Oget_info_by_name(impl_->file, path.c_str(), &info, H5P_DEFAULT), path,
               "cannot look up", true);
  return info.type == H5O_TYPE_GROUP;
}

std::vector<std::string> H5File::Children(const std::string& group) const {
  Handle opened = impl_->OpenGroup(group);
  H5G_info_t info{};
  impl_->Check(H5Gget_info(opened.get(), &info), group, "cannot list group", true);
  impl_->DemandFits(static_cast<long double>(info.nlinks), group, "a list of links");
  std::vector<std::string> names;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t size = impl_->Check(H5Lget_name_by_idx(opened.get(), ".", H5_INDEX_NAME,
                                                         H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT),
                                      group, "cannot list group", true);
    impl_->DemandFits(static_cast<long double>(size), group, "a link name");
    std::string name(static_cast<std::size_t>(size) + 1, '\0');
    impl_->Check(H5Lget_name_by_idx(opened.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(),
                                    name.size(), H5P_DEFAULT),
                 group, "cannot list group", true);
    name.resize(static_cast<std::size_t>(size));
    names.push_back(std::move(name));
  }
  std::sort(names.begin(), names.end());
  return names;
}

void H5File::SetAttribute(const std::string& object_path, const std::string& name,
                          const AttributeValue& value) {
  impl_->DemandWritable();
  const std::string what = object_path + " attribute " + name;
  Handle object = impl_->OpenObject(object_path);
  if (impl_->Check(H5Aexists(object.get(), name.c_str()), what, "cannot look up", false) > 0) {
    impl_->Check(H5Adelete(object.get(), name.c_str()), what, "cannot replace", false);
  }
  Handle space =
      impl_->Own(H5Screate(H5S_SCALAR), H5Sclose, what, "cannot create dataspace", false);
  const auto write = [&](hid_t file_type, hid_t memory_type, const void* data) {
    Handle attribute = impl_->Own(
        H5Acreate2(object.get(), name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
        H5Aclose, what, "cannot create", false);
    impl_->Check(H5Awrite(attribute.get(), memory_type, data), what, "cannot write", false);
    impl_->CheckClose(attribute, what);
  };
  if (const auto* integer = std::get_if<std::int64_t>(&value)) {
    write(H5T_STD_I64LE, H5T_NATIVE_INT64, integer);
  } else if (const auto* real = std::get_if<double>(&value)) {
    write(H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, real);
  } else {
    const std::string& text = std::get<std::string>(value);
    HEADSTART_DEMAND(text.find('\0') == std::string::npos, "HDF5 strings cannot hold NUL");
    // Variable-length UTF-8: h5py reads it as str (a fixed-length one would come back as bytes).
    Handle type = impl_->VariableStringType(what);
    const char* data = text.c_str();
    write(type.get(), type.get(), &data);
  }
}

AttributeValue H5File::GetAttribute(const std::string& object_path, const std::string& name) const {
  const std::string what = object_path + " attribute " + name;
  Handle object = impl_->OpenObject(object_path);
  if (impl_->Check(H5Aexists(object.get(), name.c_str()), what, "cannot look up", true) == 0) {
    throw InputError(impl_->What(what) + ": no such attribute");
  }
  Handle attribute = impl_->Own(H5Aopen(object.get(), name.c_str(), H5P_DEFAULT), H5Aclose, what,
                                "cannot open", true);
  Handle space =
      impl_->Own(H5Aget_space(attribute.get()), H5Sclose, what, "cannot read shape", true);
  if (impl_->Check(H5Sget_simple_extent_npoints(space.get()), what, "cannot read shape", true) !=
      1) {
    throw InputError(impl_->What(what) + ": not a single value");
  }
  Handle type = impl_->Own(H5Aget_type(attribute.get()), H5Tclose, what, "cannot read type", true);
  switch (impl_->Check(H5Tget_class(type.get()), what, "cannot read type", true)) {
    case H5T_INTEGER: {
      std::int64_t value = 0;
      impl_->Check(H5Aread(attribute.get(), H5T_NATIVE_INT64, &value), what, "cannot read", true);
      return value;
    }
    case H5T_FLOAT: {
      double value = 0.0;
      impl_->Check(H5Aread(attribute.get(), H5T_NATIVE_DOUBLE, &value), what, "cannot read", true);
      return value;
    }
    case H5T_STRING: {
      if (impl_->Check(H5Tis_variable_str(type.get()), what, "cannot read type", true) > 0) {
        Handle memory = impl_->VariableStringType(what);
        char* data = nullptr;
        impl_->Check(H5Aread(attribute.get(), memory.get(), &data), what, "cannot read", true);
        std::string text = data == nullptr ? "" : data;
        H5free_memory(data);
        return text;
      }
      const std::size_t size = H5Tget_size(type.get());
      if (size == 0) throw InputError(impl_->What(what) + ": cannot read string size");
      impl_->DemandFits(static_cast<long double>(size), what, "a string");
      Handle memory = impl_->FixedStringType(size, what);
      std::vector<char> buffer(size, '\0');
      impl_->Check(H5Aread(attribute.get(), memory.get(), buffer.data()), what, "cannot read",
                   true);
      return FixedString(buffer.data(), size);
    }
    default:
      throw InputError(impl_->What(what) + ": not an integer, float or string");
  }
}

std::vector<std::string> H5File::AttributeNames(const std::string& object_path) const {
  Handle object = impl_->OpenObject(object_path);
  H5O_info_t info{};
  impl_->Check(H5Oget_info(object.get(), &info), object_path, "cannot list attributes", true);
  impl_->DemandFits(static_cast<long double>(info.num_attrs), object_path, "a list of attributes");
  std::vector<std::string> names;
  // No exception may cross libhdf5's C frames: a failure stops the iteration (a negative return,
  // reported as a damaged file below).
  const auto collect = [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
    try {
      if (name == nullptr) return -1;
      static_cast<std::vector<std::string>*>(data)->emplace_back(name);
      return 0;
    } catch (...) {
      return -1;
    }
  };
  hsize_t index = 0;
  impl_->Check(H5Aiterate2(object.get(), H5_INDEX_NAME, H5_ITER_INC, &index, collect, &names),
               object_path, "cannot list attributes", true);
  std::sort(names.begin(), names.end());
  return names;
}

void H5File::WriteMatrix(const std::string& path, const Eigen::MatrixXd& values) {
  const auto rows = static_cast<hsize_t>(values.rows());
  const auto cols = static_cast<hsize_t>(values.cols());
  const hsize_t chunk_cols = ChunkLength(cols, sizeof(double));
  const hsize_t chunk_rows = ChunkLength(rows, sizeof(double) * chunk_cols);
  // HDF5 is row-major, Eigen column-major.
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> row_major = values;
  Handle dataset =
      impl_->CreateDataset(path, H5T_IEEE_F64LE, {rows, cols}, {chunk_rows, chunk_cols});
  impl_->WriteAll(dataset, path, H5T_NATIVE_DOUBLE, row_major.data(), values.size() == 0);
}

Eigen::MatrixXd H5File::ReadMatrix(const std::string& path) const {
  const Impl::Opened opened = impl_->OpenDataset(path);
  if (opened.type_class != H5T_FLOAT && opened.type_class != H5T_INTEGER) {
    throw InputError(impl_->What(path) + ": not a numeric dataset");
  }
  if (opened.dims.empty() || opened.dims.size() > 2) {
    throw InputError(impl_->What(path) + ": not a vector or matrix (rank " +
                     std::to_string(opened.dims.size()) + ")");
  }
  const auto rows = static_cast<Eigen::Index>(opened.dims[0]);
  const auto cols = static_cast<Eigen::Index>(opened.dims.size() == 2 ? opened.dims[1] : 1);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> row_major(rows, cols);
  impl_->ReadAll(opened, path, H5T_NATIVE_DOUBLE, row_major.data());
  return row_major;
}

void H5File::WriteInts(const std::string& path, const std::vector<std::int64_t>& values) {
  const auto count = static_cast<hsize_t>(values.size());
  Handle dataset = impl_->CreateDataset(path, H5T_STD_I64LE, {count},
                                        {ChunkLength(count, sizeof(std::int64_t))});
  impl_->WriteAll(dataset, path, H5T_NATIVE_INT64, values.data(), values.empty());
}

void H5File::WriteUint8s(const std::string& path, const std::vector<std::uint8_t>& values) {
  const auto count = static_cast<hsize_t>(values.size());
  Handle dataset =
      impl_->CreateDataset(path, H5T_STD_U8LE, {count}, {ChunkLength(count, sizeof(std::uint8_t))});
  impl_->WriteAll(dataset, path, H5T_NATIVE_UINT8, values.data(), values.empty());
}

std::vector<std::int64_t> H5File::ReadInts(const std::string& path) const {
  const Impl::Opened opened = impl_->OpenDataset(path);
  if (opened.type_class != H5T_INTEGER || opened.dims.size() != 1) {
    throw InputError(impl_->What(path) + ": not a 1-D integer dataset");
  }
  std::vector<std::int64_t> values(opened.dims[0]);
  impl_->ReadAll(opened, path, H5T_NATIVE_INT64, values.data());
  return values;
}

void H5File::WriteStrings(const std::string& path, const std::vector<std::string>& values) {
  const std::size_t size = LongestString(values);
  std::vector<char> buffer(values.size() * size, '\0');
  for (std::size_t i = 0; i < values.size(); ++i) {
    std::copy(values[i].begin(), values[i].end(),
              buffer.begin() + static_cast<std::ptrdiff_t>(i * size));
  }
  Handle type = impl_->FixedStringType(size, path);
  const auto count = static_cast<hsize_t>(values.size());
  Handle dataset = impl_->CreateDataset(path, type.get(), {count}, {ChunkLength(count, size)});
  impl_->WriteAll(dataset, path, type.get(), buffer.data(), values.empty());
}

std::vector<std::string> H5File::ReadStrings(const std::string& path) const {
  const Impl::Opened opened = impl_->OpenDataset(path);
  if (opened.type_class != H5T_STRING || opened.dims.size() != 1) {
    throw InputError(impl_->What(path) + ": not a 1-D string dataset");
  }
  const std::size_t count = opened.dims[0];
  std::vector<std::string> values;
  values.reserve(count);
  if (impl_->Check(H5Tis_variable_str(opened.type.get()), path, "cannot read type", true) > 0) {
    Handle memory = impl_->VariableStringType(path);
    std::vector<char*> pointers(count, nullptr);
    impl_->ReadAll(opened, path, memory.get(), pointers.data());
    for (char* pointer : pointers) values.emplace_back(pointer == nullptr ? "" : pointer);
    if (count > 0) {
      Handle space =
          impl_->Own(H5Dget_space(opened.dataset.get()), H5Sclose, path, "cannot read shape", true);
      impl_->Check(H5Dvlen_reclaim(memory.get(), space.get(), H5P_DEFAULT, pointers.data()), path,
                   "cannot free strings", false);
    }
    return values;
  }
  const std::size_t size = H5Tget_size(opened.type.get());
  if (size == 0) throw InputError(impl_->What(path) + ": cannot read string size");
  Handle memory = impl_->FixedStringType(size, path);
  std::vector<char> buffer(count * size, '\0');
  impl_->ReadAll(opened, path, memory.get(), buffer.data());
  for (std::size_t i = 0; i < count; ++i) values.push_back(FixedString(&buffer[i * size], size));
  return values;
}

namespace {

enum class FieldKind { kInt, kDouble, kString };

struct Field {
  std::string name;
  FieldKind kind = FieldKind::kDouble;
  std::size_t offset = 0;
  std::size_t size = 0;
};

}  // namespace

void H5File::WriteTable(const std::string& path, const Table& table) {
  HEADSTART_DEMAND(!table.columns.empty(), "table " + path + " has no columns");
  const std::size_t rows = table.rows();
  std::vector<Field> fields;
  std::set<std::string> names;
  std::size_t row_bytes = 0;
  for (const auto& column : table.columns) {
    HEADSTART_DEMAND(names.insert(column.name).second,
                     "table " + path + " has two columns named " + column.name);
    Field field{column.name, FieldKind::kDouble, row_bytes, sizeof(double)};
    std::visit(
        [&](const auto& values) {
          HEADSTART_DEMAND(values.size() == rows, "table " + path + " column " + column.name +
                                                      " has another length than the first");
          using T = typename std::decay_t<decltype(values)>::value_type;
          if constexpr (std::is_same_v<T, std::int64_t>) {
            field.kind = FieldKind::kInt;
            field.size = sizeof(std::int64_t);
          } else if constexpr (std::is_same_v<T, std::string>) {
            field.kind = FieldKind::kString;
            field.size = LongestString(values);
          }
        },
        column.values);
    row_bytes += field.size;
    fields.push_back(field);
  }
  // Memory and file types share one packed layout; only the byte order of numbers may differ.
  Handle memory_type = impl_->Own(H5Tcreate(H5T_COMPOUND, row_bytes), H5Tclose, path,
                                  "cannot create table type", false);
  Handle file_type = impl_->Own(H5Tcreate(H5T_COMPOUND, row_bytes), H5Tclose, path,
                                "cannot create table type", false);
  std::vector<Handle> string_types;
  for (const auto& field : fields) {
    hid_t memory_member = H5T_NATIVE_DOUBLE;
    hid_t file_member = H5T_IEEE_F64LE;
    if (field.kind == FieldKind::kInt) {
      memory_member = H5T_NATIVE_INT64;
      file_member = H5T_STD_I64LE;
    } else if (field.kind == FieldKind::kString) {
      string_types.push_back(impl_->FixedStringType(field.size, path));
      memory_member = file_member = string_types.back().get();
    }
    impl_->Check(H5Tinsert(memory_type.get(), field.name.c_str(), field.offset, memory_member),
                 path, "cannot add column " + field.name, false);
    impl_->Check(H5Tinsert(file_type.get(), field.name.c_str(), field.offset, file_member), path,
                 "cannot add column " + field.name, false);
  }
  std::vector<unsigned char> buffer(rows * row_bytes, 0);
  for (std::size_t c = 0; c < fields.size(); ++c) {
    const Field& field = fields[c];
    std::visit(
        [&](const auto& values) {
          for (std::size_t r = 0; r < rows; ++r) {
            unsigned char* cell = &buffer[r * row_bytes + field.offset];
            using T = typename std::decay_t<decltype(values)>::value_type;
            if constexpr (std::is_same_v<T, std::string>) {
              std::memcpy(cell, values[r].data(), values[r].size());
            } else {
              std::memcpy(cell, &values[r], sizeof(T));
            }
          }
        },
        table.columns[c].values);
  }
  const auto count = static_cast<hsize_t>(rows);
  Handle dataset =
      impl_->CreateDataset(path, file_type.get(), {count}, {ChunkLength(count, row_bytes)});
  impl_->WriteAll(dataset, path, memory_type.get(), buffer.data(), rows == 0);
}

Table H5File::ReadTable(const std::string& path) const {
  const Impl::Opened opened = impl_->OpenDataset(path);
  if (opened.type_class != H5T_COMPOUND || opened.dims.size() != 1) {
    throw InputError(impl_->What(path) + ": not a table (1-D compound dataset)");
  }
  const int members =
      impl_->Check(H5Tget_nmembers(opened.type.get()), path, "cannot read type", true);
  impl_->DemandFits(static_cast<long double>(members), path, "a list of columns");
  std::vector<Field> fields;
  std::size_t row_bytes = 0;
  for (int m = 0; m < members; ++m) {
    const auto index = static_cast<unsigned>(m);
    char* raw_name = H5Tget_member_name(opened.type.get(), index);
    if (raw_name == nullptr) throw InputError(impl_->What(path) + ": cannot read column name");
    Field field{raw_name, FieldKind::kDouble, row_bytes, sizeof(double)};
    H5free_memory(raw_name);
    Handle member = impl_->Own(H5Tget_member_type(opened.type.get(), index), H5Tclose, path,
                               "cannot read column " + field.name, true);
    switch (
        impl_->Check(H5Tget_class(member.get()), path, "cannot read column " + field.name, true)) {
      case H5T_INTEGER:
        field.kind = FieldKind::kInt;
        field.size = sizeof(std::int64_t);
        break;
      case H5T_FLOAT:
        break;
      case H5T_STRING:
        if (impl_->Check(H5Tis_variable_str(member.get()), path, "cannot read type", true) > 0) {
          throw InputError(impl_->What(path) + ": column " + field.name +
                           " holds variable-length strings: allowed fixed-length strings");
        }
        field.kind = FieldKind::kString;
        field.size = H5Tget_size(member.get());
        if (field.size == 0) throw InputError(impl_->What(path) + ": cannot read string size");
        impl_->DemandFits(static_cast<long double>(field.size), path, "a column");
        break;
      default:
        throw InputError(impl_->What(path) + ": column " + field.name +
                         " is not an integer, float or string");
    }
    row_bytes += field.size;
    fields.push_back(field);
  }
  Handle memory_type = impl_->Own(H5Tcreate(H5T_COMPOUND, std::max<std::size_t>(row_bytes, 1)),
                                  H5Tclose, path, "cannot create table type", true);
  std::vector<Handle> string_types;
  for (const auto& field : fields) {
    hid_t member = field.kind == FieldKind::kInt ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE;
    if (field.kind == FieldKind::kString) {
      string_types.push_back(impl_->FixedStringType(field.size, path));
      member = string_types.back().get();
    }
    impl_->Check(H5Tinsert(memory_type.get(), field.name.c_str(), field.offset, member), path,
                 "cannot read column " + field.name, true);
  }
  const std::size_t rows = opened.dims[0];
  impl_->DemandFits(static_cast<long double>(rows) * static_cast<long double>(row_bytes), path,
                    "a table");
  std::vector<unsigned char> buffer(rows * row_bytes, 0);
  impl_->ReadAll(opened, path, memory_type.get(), buffer.data());
  Table table;
  for (const auto& field : fields) {
    Column column{field.name, {}};
    const auto cell = [&](std::size_t r) { return &buffer[r * row_bytes + field.offset]; };
    if (field.kind == FieldKind::kInt) {
      std::vector<std::int64_t> values(rows);
      for (std::size_t r = 0; r < rows; ++r) std::memcpy(&values[r], cell(r), sizeof(std::int64_t));
      column.values = std::move(values);
    } else if (field.kind == FieldKind::kDouble) {
      std::vector<double> values(rows);
      for (std::size_t r = 0; r < rows; ++r) std::memcpy(&values[r], cell(r), sizeof(double));
      column.values = std::move(values);
    } else {
      std::vector<std::string> values;
      for (std::size_t r = 0; r < rows; ++r) {
        values.push_back(FixedString(reinterpret_cast<const char*>(cell(r)), field.size));
      }
      column.values = std::move(values);
    }
    table.columns.push_back(std::move(column));
  }
  return table;
}

void WriteFileAtomically(const std::string& path, const std::function<void(H5File&)>& fill,
                         const std::function<void(const H5File&)>& verify) {
  RequireReplaceableFile(path, "HDF5 file");
  const std::string temp = path + ".tmp-" + std::to_string(::getpid());
  std::string directory = std::filesystem::path(path).parent_path().string();
  if (directory.empty()) directory = ".";
  try {
    {
      H5File file(temp, H5File::Mode::kCreateChecksummed);
      fill(file);
      file.Close();
    }
    SealFile(temp);
    {
      // Reopening proves the bytes on disk form a readable file, whatever the writes reported.
      H5File check(temp, H5File::Mode::kReadOnly);
      if (verify) verify(check);
      check.Close();
    }
    SyncPath(temp, O_RDONLY, "file");
    if (std::rename(temp.c_str(), path.c_str()) != 0) {
      RaiseErrno(errno, path + ": cannot rename " + temp + " over it");
    }
  } catch (...) {
    ::unlink(temp.c_str());
    throw;
  }
  SyncPath(directory, O_RDONLY | O_DIRECTORY, "directory");
}

}  // namespace headstart::io
