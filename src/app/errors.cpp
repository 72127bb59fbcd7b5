#include "app/errors.hpp"

#include <boost/program_options/errors.hpp>
#include <cerrno>
#include <cstring>
#include <exception>
#include <iostream>

#include "core/error.hpp"
#include "farm/runner.hpp"

namespace headstart::app {

int ReportCurrentException() {
  try {
    throw;
  } catch (const InputError& error) {
    std::cerr << "headstart: error: " << error.what() << "\n";
    return farm::kExitBadInput;
  } catch (const boost::program_options::error& error) {
    std::cerr << "headstart: error: " << error.what() << " (see --help)\n";
    return farm::kExitBadInput;
  } catch (const std::exception& error) {
    std::cerr << "headstart: " << error.what() << "\n";
    return farm::kExitInternal;
  } catch (...) {
    std::cerr << "headstart: an unknown internal error\n";
    return farm::kExitInternal;
  }
}

int WithOutputWritten(int code) {
  errno = 0;
  std::cout.flush();
  if (!std::cout.fail()) return code;
  const int error = errno;
  std::cerr << "headstart: error: cannot write the output to stdout"
            << (error != 0 ? std::string(" (") + std::strerror(error) + ")" : std::string())
            << ": a full disk or a closed file; what the command printed is incomplete\n";
  return code == farm::kExitDone ? farm::kExitBadInput : code;
}

}  // namespace headstart::app
