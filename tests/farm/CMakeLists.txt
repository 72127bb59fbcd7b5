# One test executable per *_test.cpp, so a new test file needs no edit here.
file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(_test ${_tests})
  get_filename_component(_name ${_test} NAME_WE)
  headstart_add_test(farm_${_name} SOURCES ${_test} LIBS headstart::farm)
endforeach()
