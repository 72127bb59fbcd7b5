headstart_add_test(sim_robot_model_test SOURCES robot_model_test.cpp kinematics_test.cpp
  LIBS headstart::sim)
headstart_add_test(sim_world_test SOURCES world_test.cpp world_long_run_test.cpp robot_contact_test.cpp LIBS headstart::sim)
headstart_add_test(sim_camera_test SOURCES camera_test.cpp sensor_difficulty_test.cpp LIBS headstart::sim)
headstart_add_test(sim_world_alloc_test SOURCES world_alloc_test.cpp LIBS headstart::sim headstart_bullet)
