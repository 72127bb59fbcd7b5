headstart_add_bench(learn_bench SOURCES ${CMAKE_CURRENT_LIST_DIR}/learn_bench.cpp LIBS headstart::learn)
