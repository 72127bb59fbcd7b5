cmake_minimum_required(VERSION 3.22)
project(headstart VERSION 0.1.0 DESCRIPTION "Robot-soccer RL training farm" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HEADSTART_BUILD_TESTS "Build the GoogleTest suite" ON)
option(HEADSTART_BUILD_BENCHMARKS "Build the Google Benchmark programs under tests/bench" ON)
set(HEADSTART_SANITIZERS "" CACHE STRING "Sanitizers to build with, e.g. address;undefined or thread")
option(HEADSTART_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang; the fuzz preset)" OFF)
# The Python module (src/python) links the static libraries into a shared object, which needs
# position-independent code; without interposition GCC still inlines and calls directly.
# Off in sanitizer builds: an instrumented module cannot load into Debian's uninstrumented python3.
option(HEADSTART_BUILD_PYTHON "Build the Python module headstart (pybind11) and its tests" ON)
if(HEADSTART_SANITIZERS OR HEADSTART_FUZZ)
  set(HEADSTART_BUILD_PYTHON OFF)
endif()
if(HEADSTART_BUILD_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  add_compile_options(-fno-semantic-interposition)
endif()

# Third-party packages, all from Debian.
find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Bullet REQUIRED)
find_package(urdfdom REQUIRED)
find_package(LibXml2 REQUIRED)  # the URDF structural pass: well-formedness, nesting cap
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)  # SHA-256 of input files for provenance
find_package(nlohmann_json 3 REQUIRED)
find_path(FCCP_INCLUDE_DIR libfccp/csv.h REQUIRED)  # fast-cpp-csv-parser: demos import

# Warnings for our own code only; third-party headers come in as SYSTEM.
add_library(headstart_warnings INTERFACE)
add_library(headstart::warnings ALIAS headstart_warnings)
target_compile_options(headstart_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Woverloaded-virtual -Werror)

if(HEADSTART_SANITIZERS)
  string(REPLACE ";" "," _sanitizers "${HEADSTART_SANITIZERS}")
  add_compile_options(-fsanitize=${_sanitizers} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  # GCC's instrumented code makes -Wmaybe-uninitialized fire inside libstdc++ (std::regex's
  # std::function moves at -O1); the release build keeps the warning as an error.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-maybe-uninitialized)
    # Boost.Asio (the teleop server) fences with std::atomic_thread_fence, which TSan cannot
    # model; GCC warns about it in every Asio handler. The TSan run does not cover the server.
    if("thread" IN_LIST HEADSTART_SANITIZERS)
      add_compile_options(-Wno-tsan)
    endif()
  endif()
  add_link_options(-fsanitize=${_sanitizers})
endif()

# Imported targets for the packages that ship only variables.
add_library(headstart_bullet INTERFACE)
target_include_directories(headstart_bullet SYSTEM INTERFACE ${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIRS})
target_link_libraries(headstart_bullet INTERFACE BulletDynamics BulletCollision LinearMath)
target_link_directories(headstart_bullet INTERFACE ${BULLET_ROOT_DIR}/${BULLET_LIBRARY_DIRS})
add_library(headstart_urdfdom INTERFACE)
target_include_directories(headstart_urdfdom SYSTEM INTERFACE ${urdfdom_INCLUDE_DIRS})
target_link_libraries(headstart_urdfdom INTERFACE ${urdfdom_LIBRARIES})
add_library(headstart_hdf5 INTERFACE)
target_include_directories(headstart_hdf5 SYSTEM INTERFACE ${HDF5_INCLUDE_DIRS})
target_link_libraries(headstart_hdf5 INTERFACE ${HDF5_C_LIBRARIES})
target_compile_definitions(headstart_hdf5 INTERFACE ${HDF5_DEFINITIONS})

# Libraries in dependency order (see README "Architecture").
foreach(lib core sim perception learn io tasks agents farm teleop app python)
  if(EXISTS ${PROJECT_SOURCE_DIR}/src/${lib}/CMakeLists.txt)
    add_subdirectory(src/${lib})
  endif()
endforeach()

include(cmake/packaging.cmake)

if(HEADSTART_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
