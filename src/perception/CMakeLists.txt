add_library(headstart_perception
  ukf.cpp
  landmarks.cpp
  localisation_reward.cpp
  pose_filter.cpp
  ball_filter.cpp
  grid_localiser.cpp)
add_library(headstart::perception ALIAS headstart_perception)
target_link_libraries(headstart_perception PUBLIC headstart::core PRIVATE headstart::warnings)
