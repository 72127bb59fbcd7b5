add_library(headstart_core random.cpp field.cpp input_file.cpp)
add_library(headstart::core ALIAS headstart_core)
target_include_directories(headstart_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(headstart_core PUBLIC Eigen3::Eigen PRIVATE headstart::warnings)
