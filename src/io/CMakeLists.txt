# The replay viewer page is embedded in the library; editing it re-runs this configure step.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/replay_viewer.html HEADSTART_REPLAY_VIEWER_HTML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS replay_viewer.html)
configure_file(replay_viewer_html.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/replay_viewer_html.cpp @ONLY)

add_library(headstart_io config.cpp file_system.cpp h5.cpp policy_file.cpp replay.cpp report.cpp
            ${CMAKE_CURRENT_BINARY_DIR}/replay_viewer_html.cpp)
add_library(headstart::io ALIAS headstart_io)
target_link_libraries(headstart_io
  PUBLIC headstart::core headstart::learn Eigen3::Eigen
  PRIVATE Boost::program_options headstart_hdf5 headstart::warnings nlohmann_json::nlohmann_json)
# The robot-side reader include/headstart/policy.hpp decodes policy files for io as well.
target_include_directories(headstart_io PRIVATE ${PROJECT_SOURCE_DIR}/include)
