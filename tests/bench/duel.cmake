# A duel decision (two robots, two cameras, contact test) against a dribble decision.
headstart_add_bench(duel_bench SOURCES ${CMAKE_CURRENT_LIST_DIR}/duel_bench.cpp LIBS headstart::agents)
