# The robot-side reader include/headstart/policy.hpp: round trip against the farm's classes, and a
# standalone build of the header and tools/robot_policy.cpp with nothing but the compiler.
headstart_add_test(policy_roundtrip_test SOURCES roundtrip_test.cpp LIBS headstart::io headstart::learn)
target_include_directories(policy_roundtrip_test PRIVATE ${PROJECT_SOURCE_DIR}/include)

add_executable(policy_fixture policy_fixture.cpp)
target_link_libraries(policy_fixture PRIVATE headstart::io headstart::learn headstart::warnings)

add_test(NAME policy_standalone_test
         COMMAND ${CMAKE_COMMAND} -DCXX=${CMAKE_CXX_COMPILER} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/standalone -DFIXTURE=$<TARGET_FILE:policy_fixture>
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/standalone_test.cmake)
set_tests_properties(policy_standalone_test PROPERTIES TIMEOUT 300)

headstart_add_test(policy_reader_limits_test SOURCES reader_limits_test.cpp LIBS headstart::io headstart::learn)
target_include_directories(policy_reader_limits_test PRIVATE ${PROJECT_SOURCE_DIR}/include)
