# One source file per task piece; new files are picked up without editing this list.
file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(headstart_tasks ${_sources})
add_library(headstart::tasks ALIAS headstart_tasks)
target_link_libraries(headstart_tasks
  PUBLIC headstart::core headstart::sim headstart::perception headstart::learn
  PRIVATE headstart::warnings)
