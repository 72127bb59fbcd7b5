# Simulation cost: World::Step against a bare Bullet world of the same bodies, camera frames,
# building a World.
headstart_add_bench(sim_bench SOURCES ${CMAKE_CURRENT_LIST_DIR}/sim_bench.cpp
  LIBS headstart::sim headstart_bullet)
