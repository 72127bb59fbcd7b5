headstart_add_test(io_config_test SOURCES config_test.cpp LIBS headstart::io)
headstart_add_test(io_h5_test SOURCES h5_test.cpp LIBS headstart::io)
headstart_add_test(io_policy_file_test SOURCES policy_file_test.cpp LIBS headstart::io headstart::learn)
headstart_add_test(io_replay_test SOURCES replay_test.cpp LIBS headstart::io nlohmann_json::nlohmann_json)
