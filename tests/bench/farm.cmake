headstart_add_bench(farm_bench SOURCES ${CMAKE_CURRENT_LIST_DIR}/farm_bench.cpp LIBS headstart::farm)
