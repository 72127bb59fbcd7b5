add_executable(headstart main.cpp commands.cpp demos_command.cpp errors.cpp teleop_command.cpp unchecked_read.cpp)
target_link_libraries(headstart PRIVATE headstart::teleop headstart::farm headstart::io Boost::program_options headstart::warnings)
target_compile_definitions(headstart PRIVATE HEADSTART_VERSION="${PROJECT_VERSION}")
