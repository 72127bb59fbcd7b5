headstart_add_bench(perception_bench SOURCES ${CMAKE_CURRENT_LIST_DIR}/perception_bench.cpp
  LIBS headstart::perception)
