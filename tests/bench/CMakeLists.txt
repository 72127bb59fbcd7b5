# Google Benchmark programs (built, not run by ctest). Each library adds its own in <name>.cmake
# with headstart_add_bench(NAME SOURCES... LIBS...).
function(headstart_add_bench name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} benchmark::benchmark headstart::warnings)
  target_compile_definitions(${name} PRIVATE HEADSTART_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

file(GLOB _bench_parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(part ${_bench_parts})
  include(${part})
endforeach()
