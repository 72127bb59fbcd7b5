#pragma once
// Pieces of the extension module shared between its source files.

#include <pybind11/pybind11.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "io/config.hpp"

namespace headstart::python {

/// The farm's config from INI files and section.key=value overrides, as `headstart run` resolves
/// it; raises KeyError for an override naming an unknown key, ValueError for any other problem,
/// with the CLI's message (module.cpp).
std::shared_ptr<const io::Config> LoadFarmConfig(
    const std::vector<std::string>& files,
    const std::vector<std::pair<std::string, std::string>>& overrides);

/// Paths as the farm's file functions take them. Bindings take std::filesystem::path, so that
/// Python's str (also one holding a file name's non-UTF-8 bytes as surrogates), bytes and
/// os.PathLike all arrive as the file system's own bytes (module.cpp).
std::vector<std::string> PathStrings(const std::vector<std::filesystem::path>& paths);

/// A C++ message as Python can hold it: in a message that is not UTF-8 (a file's own bytes quoted
/// in it), every byte past ASCII becomes \xNN, where pybind11 would raise with an empty message
/// (module.cpp).
std::string PythonMessage(const std::string& message);

/// TaskEnv and VectorTaskEnv (env_bindings.cpp).
void BindEnvs(pybind11::module_& m);

}  // namespace headstart::python
