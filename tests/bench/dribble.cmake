headstart_add_bench(dribble_bench SOURCES ${CMAKE_CURRENT_LIST_DIR}/dribble_bench.cpp LIBS headstart::agents)
