# The Python package `headstart`: pure-Python modules (results reader, envs) around the pybind11
# extension `headstart._headstart`. Both land in ${PROJECT_BINARY_DIR}/python/headstart, so
# PYTHONPATH=build/release/python imports it from the build tree.
if(NOT HEADSTART_BUILD_PYTHON)
  return()
endif()

# Debian's python3: the one whose numpy, pandas and h5py tools/setup.sh installs (a python3 found
# first on PATH, e.g. a pyenv shim, may lack them).
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 REQUIRED CONFIG)

set(HEADSTART_PYTHON_DIR ${PROJECT_BINARY_DIR}/python CACHE INTERNAL "PYTHONPATH of the package")
set(HEADSTART_PYTHON_EXECUTABLE ${Python_EXECUTABLE} CACHE INTERNAL "python3 for the tests")

pybind11_add_module(headstart_python MODULE NO_EXTRAS module.cpp env_bindings.cpp task_env.cpp vector_env.cpp)
set_target_properties(headstart_python PROPERTIES
  OUTPUT_NAME _headstart
  LIBRARY_OUTPUT_DIRECTORY ${HEADSTART_PYTHON_DIR}/headstart)
target_include_directories(headstart_python PRIVATE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(headstart_python PRIVATE headstart::farm headstart::io headstart::warnings)
target_compile_definitions(headstart_python PRIVATE HEADSTART_VERSION="${PROJECT_VERSION}")

# The pure-Python files, copied next to the extension at build time.
file(GLOB _py CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/headstart/*.py)
set(_copied)
foreach(_file ${_py})
  get_filename_component(_name ${_file} NAME)
  add_custom_command(OUTPUT ${HEADSTART_PYTHON_DIR}/headstart/${_name}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${_file} ${HEADSTART_PYTHON_DIR}/headstart/${_name}
                     DEPENDS ${_file})
  list(APPEND _copied ${HEADSTART_PYTHON_DIR}/headstart/${_name})
endforeach()
add_custom_target(headstart_python_files ALL DEPENDS ${_copied})
add_dependencies(headstart_python headstart_python_files)
