# The replay viewer page is embedded in the library; editing it re-runs this configure step.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/replay_viewer.html HEADSTART_REPLAY_VIEWER_HTML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS replay_viewer.html)
configure_file(replay_viewer_html.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/replay_viewer_html.cpp @ONLY)

add_library(headstart_io config.cpp demo_csv.cpp demo_file.cpp file_system.cpp h5.cpp policy_file.cpp provenance.cpp replay.cpp report.cpp
            ${CMAKE_CURRENT_BINARY_DIR}/replay_viewer_html.cpp)
add_library(headstart::io ALIAS headstart_io)
target_link_libraries(headstart_io
  PUBLIC headstart::core headstart::learn Eigen3::Eigen
  PRIVATE Boost::program_options headstart_hdf5 OpenSSL::Crypto headstart::warnings nlohmann_json::nlohmann_json)
target_include_directories(headstart_io SYSTEM PRIVATE ${FCCP_INCLUDE_DIR})
# The robot-side reader include/headstart/policy.hpp decodes policy files for io as well.
target_include_directories(headstart_io PRIVATE ${PROJECT_SOURCE_DIR}/include)

# Provenance of the build: the git commit and dirty flag are read at every build (a header that is
# rewritten only when they change), the build type and compiler at configure time.
set(_build_info ${PROJECT_BINARY_DIR}/generated/build_info.h)
add_custom_target(headstart_build_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${_build_info} -P ${PROJECT_SOURCE_DIR}/cmake/build_info.cmake
  BYPRODUCTS ${_build_info}
  COMMENT "Recording the git commit of the build"
  VERBATIM)
add_dependencies(headstart_io headstart_build_info)
target_include_directories(headstart_io PRIVATE ${PROJECT_BINARY_DIR}/generated)
target_compile_definitions(headstart_io PRIVATE
  HEADSTART_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
  HEADSTART_COMPILER="${CMAKE_CXX_COMPILER_ID}")
