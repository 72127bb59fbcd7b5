file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(headstart_farm ${_sources})
add_library(headstart::farm ALIAS headstart_farm)
target_link_libraries(headstart_farm
  PUBLIC headstart::tasks headstart::agents headstart::io Threads::Threads
  PRIVATE headstart::warnings Boost::headers)
target_compile_definitions(headstart_farm PRIVATE
  HEADSTART_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets"
  HEADSTART_VERSION="${PROJECT_VERSION}")
