headstart_add_bench(replay_bench SOURCES ${CMAKE_CURRENT_LIST_DIR}/replay_bench.cpp LIBS headstart::farm headstart::io)
