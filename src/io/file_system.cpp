#include "io/file_system.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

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

}  // namespace headstart::io
