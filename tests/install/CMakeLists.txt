# The installed copy and the .deb work without the build tree (tests/install/install_test.sh).
add_test(NAME install_and_package
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR} ${CMAKE_MAKE_PROGRAM})
set_tests_properties(install_and_package PROPERTIES TIMEOUT 600)
