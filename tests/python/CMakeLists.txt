# pytest suites of the Python package, one ctest test per file so ctest runs them in parallel.
# python_small_run makes the run they read once (a FIXTURES_SETUP). pytest's exit code 5 (no test
# collected) fails the test like any other non-zero code.
# The VectorEnv's thread pool is a header of its own: its unit test needs no Python (and runs
# under ThreadSanitizer, .ci/tsan).
headstart_add_test(python_step_pool_test SOURCES step_pool_test.cpp LIBS headstart::core Threads::Threads)
if(NOT HEADSTART_BUILD_PYTHON)
  return()
endif()
set(_run ${CMAKE_CURRENT_BINARY_DIR}/small_run)
set(_env PYTHONPATH=${HEADSTART_PYTHON_DIR} PYTHONDONTWRITEBYTECODE=1
         HEADSTART_BINARY_DIR=${PROJECT_BINARY_DIR} HEADSTART_TEST_RUN=${_run})
add_test(NAME python_small_run
         COMMAND ${HEADSTART_PYTHON_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/make_small_run.py ${_run})
set_tests_properties(python_small_run PROPERTIES FIXTURES_SETUP python_run ENVIRONMENT "${_env}" TIMEOUT 600)
file(GLOB _suites CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(_suite ${_suites})
  get_filename_component(_name ${_suite} NAME_WE)
  add_test(NAME python.${_name}
           COMMAND ${HEADSTART_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${_suite}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python.${_name} PROPERTIES
    FIXTURES_REQUIRED python_run ENVIRONMENT "${_env}" TIMEOUT 600)
endforeach()
