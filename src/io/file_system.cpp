#include "io/file_system.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "core/error.hpp"

namespace headstart::io {

std::string UserReason(int error_number) {
  switch (error_number) {
    case ENOSPC:
      return "no space left on device";
    case EDQUOT:
      return "disk quota exceeded";
    case EFBIG:
      return "file too large (file size limit reached)";
    case EACCES:
    case EPERM:
      return "permission denied";
    case EROFS:
      return "read-only file system";
    case ENOTDIR:
      return "not a directory";
    case ENOENT:
      return "no such file or directory";
    case EISDIR:
      return "is a directory";
    default:
      return "";
  }
}

void RaiseErrno(int error_number, const std::string& what) {
  const std::string reason = UserReason(error_number);
  if (!reason.empty()) throw InputError(what + ": " + reason);
  throw InternalError(what + ": " + std::strerror(error_number));
}

void SyncPath(const std::string& path, int flags, const std::string& what) {
  const int descriptor = ::open(path.c_str(), flags);
  if (descriptor < 0) RaiseErrno(errno, path + ": cannot open to sync " + what);
  if (::fsync(descriptor) != 0) {
    const int error_number = errno;
    ::close(descriptor);
    RaiseErrno(error_number, path + ": cannot sync " + what);
  }
  if (::close(descriptor) != 0) RaiseErrno(errno, path + ": cannot close after sync");
}

void RequireReplaceableFile(const std::string& path, const std::string& kind) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (std::filesystem::is_directory(status))
    throw InputError(path + ": is a directory; give a file name for the " + kind);
  if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) {
    throw InputError(path + ": not a regular file (a device, pipe or socket); the " + kind +
                     " is written to a temporary file renamed over its path, which would replace "
                     "it: give a file path");
  }
}

void RequireOutputFile(const std::string& path, const std::string& kind,
                       const std::vector<std::string>& inputs) {
  RequireReplaceableFile(path, kind);
  std::error_code ec;
  for (const std::string& input : inputs) {
    if (std::filesystem::exists(path, ec) && std::filesystem::equivalent(path, input, ec)) {
      throw InputError(path + ": is " + input + ", an input of this command; writing the " + kind +
                       " there would destroy it: choose another --out");
    }
  }
}

void RequireOutputFolder(const std::string& path, const std::string& option) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  std::error_code ec;
  if (parent.empty() || std::filesystem::is_directory(parent, ec)) return;
  throw InputError(option + " " + path + ": no such folder " + parent.string() +
                   " (make it first; nothing was written)");
}

void WriteFileBytesAtomically(const std::string& path, std::string_view bytes,
                              const std::string& kind,
                              const std::function<void(const std::string&)>& check_temp) {
  RequireReplaceableFile(path, kind);
  const std::string temp = path + ".tmp-" + std::to_string(::getpid());
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  const std::string directory = parent.empty() ? std::string(".") : parent.string();
  try {
    const int descriptor = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (descriptor < 0) RaiseErrno(errno, path + ": cannot create " + temp);
    std::size_t written = 0;
    while (written < bytes.size()) {
      const ssize_t n = ::write(descriptor, bytes.data() + written, bytes.size() - written);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        const int error_number = n < 0 ? errno : EIO;
        ::close(descriptor);
        RaiseErrno(error_number, path + ": cannot write " + temp);
      }
      written += static_cast<std::size_t>(n);
    }
    if (::fsync(descriptor) != 0) {
      const int error_number = errno;
      ::close(descriptor);
      RaiseErrno(error_number, path + ": cannot sync " + temp);
    }
    if (::close(descriptor) != 0) RaiseErrno(errno, path + ": cannot close " + temp);
    if (check_temp) check_temp(temp);
    if (std::rename(temp.c_str(), path.c_str()) != 0)
      RaiseErrno(errno, path + ": cannot rename " + temp + " over it");
  } catch (...) {
    ::unlink(temp.c_str());
    throw;
  }
  SyncPath(directory, O_RDONLY | O_DIRECTORY, "directory");
}

}  // namespace headstart::io
