#include "io/replay.hpp"
#include "teleop/server.hpp"

namespace headstart::teleop {

namespace internal {
extern const char* const kTeleopPageJs;  // src/teleop/teleop_page.js, embedded at build time
}

std::string TeleopPageHtml() { return io::LiveViewerHtml(internal::kTeleopPageJs); }

}  // namespace headstart::teleop
