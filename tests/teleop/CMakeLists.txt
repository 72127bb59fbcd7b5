headstart_add_test(teleop_session_test SOURCES session_test.cpp LIBS headstart::teleop)
headstart_add_test(teleop_server_test SOURCES server_test.cpp LIBS headstart::teleop Boost::headers Threads::Threads)
