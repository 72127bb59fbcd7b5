# The episode engine's own cost (tasks::RunEpisode, observations, dispatch, the recorder hook)
# against calling World::Step directly.
headstart_add_bench(engine_bench SOURCES ${CMAKE_CURRENT_LIST_DIR}/engine_bench.cpp
  LIBS headstart::agents headstart::tasks)
