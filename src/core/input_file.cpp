#include "core/input_file.hpp"

#include <filesystem>
#include <fstream>

#include "core/error.hpp"

namespace headstart {

std::string ReadInputFile(const std::string& path, std::uintmax_t max_bytes,
                          const std::string& kind) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (status.type() == std::filesystem::file_type::not_found)
    throw InputError(path + ": cannot open " + kind + " (no such file)");
  if (std::filesystem::is_directory(status))
    throw InputError(path + ": is a directory, not a " + kind);
  if (!std::filesystem::is_regular_file(status)) {
    throw InputError(path + ": not a regular file (a device, pipe or socket), not a " + kind);
  }
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw InputError(path + ": cannot read " + kind + " (" + ec.message() + ")");
  if (size > max_bytes) {
    throw InputError(path + ": " + std::to_string(size) + " bytes is more than a " + kind +
                     " may hold (" + std::to_string(max_bytes) + ")");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open " + kind + " (not readable)");
  std::string bytes(static_cast<std::size_t>(size), '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (static_cast<std::uintmax_t>(in.gcount()) != size ||
      in.peek() != std::ifstream::traits_type::eof())
    throw InputError(path + ": cannot read " + kind + " (it changed while read)");
  return bytes;
}

}  // namespace headstart
