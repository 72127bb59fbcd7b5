headstart_add_test(app_unchecked_read_test SOURCES unchecked_read_test.cpp LIBS headstart::app_support headstart::io)
