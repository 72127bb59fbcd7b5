headstart_add_test(core_test SOURCES random_test.cpp geometry_test.cpp input_file_test.cpp LIBS headstart::core)
