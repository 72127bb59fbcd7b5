# How a command's errors are reported, and the child process that reads unchecked HDF5 files: a
# library of their own so that tests can drive them.
add_library(headstart_app_support errors.cpp unchecked_read.cpp)
add_library(headstart::app_support ALIAS headstart_app_support)
target_include_directories(headstart_app_support PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(headstart_app_support PUBLIC headstart::farm headstart::io
                      PRIVATE Boost::program_options headstart::warnings)

add_executable(headstart main.cpp commands.cpp demos_command.cpp teleop_command.cpp)
target_link_libraries(headstart PRIVATE headstart::app_support headstart::teleop headstart::farm headstart::io Boost::program_options headstart::warnings)
target_compile_definitions(headstart PRIVATE HEADSTART_VERSION="${PROJECT_VERSION}")
