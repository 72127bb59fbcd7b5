# The teleop server: a person drives the dribble robot from a browser page (the replay viewer in
# live mode plus teleop_page.js, embedded at build time). Boost.Beast (header-only) only here.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/teleop_page.js HEADSTART_TELEOP_PAGE_JS)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS teleop_page.js)
configure_file(teleop_page_js.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/teleop_page_js.cpp @ONLY)

add_library(headstart_teleop session.cpp server.cpp page.cpp ${CMAKE_CURRENT_BINARY_DIR}/teleop_page_js.cpp)
add_library(headstart::teleop ALIAS headstart_teleop)
target_link_libraries(headstart_teleop
  PUBLIC headstart::farm headstart::tasks headstart::io nlohmann_json::nlohmann_json
  PRIVATE headstart::warnings Boost::headers Threads::Threads)
