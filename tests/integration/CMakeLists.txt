headstart_add_test(integration_test SOURCES run_test.cpp bad_input_test.cpp head_test.cpp dribble_test.cpp export_test.cpp report_test.cpp LIBS headstart::io)
add_dependencies(integration_test headstart)
headstart_add_test(integration_resume_test SOURCES resume_test.cpp LIBS headstart::io)
add_dependencies(integration_resume_test headstart)
