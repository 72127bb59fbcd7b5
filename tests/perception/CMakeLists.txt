headstart_add_test(perception_test
  SOURCES ukf_test.cpp landmarks_test.cpp localisation_reward_test.cpp pose_filter_test.cpp ball_filter_test.cpp
  grid_localiser_test.cpp
  LIBS headstart::perception)
