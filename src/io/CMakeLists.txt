add_library(headstart_io config.cpp file_system.cpp h5.cpp policy_file.cpp report.cpp)
add_library(headstart::io ALIAS headstart_io)
target_link_libraries(headstart_io
  PUBLIC headstart::core headstart::learn Eigen3::Eigen
  PRIVATE Boost::program_options headstart_hdf5 headstart::warnings)
# The robot-side reader include/headstart/policy.hpp decodes policy files for io as well.
target_include_directories(headstart_io PRIVATE ${PROJECT_SOURCE_DIR}/include)
