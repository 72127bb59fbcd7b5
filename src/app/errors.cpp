#include "app/errors.hpp"

#include <boost/program_options/errors.hpp>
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

}  // namespace headstart::app
