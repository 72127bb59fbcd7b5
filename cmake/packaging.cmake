# `cmake --install` and CPack. Layout under the prefix (see README "Installing"):
#   bin/headstart                         the farm; finds share/headstart/assets relative to itself
#   share/headstart/{assets,configs,tools} robots, configs, plot tools
#   include/headstart/policy.hpp          the robot-side reader, with a CMake package config:
#   share/cmake/headstart/                find_package(headstart) gives headstart::policy (header only)
#   share/man/man1/headstart.1            the --help texts as a man page
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

install(TARGETS headstart RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/assets/ DESTINATION ${CMAKE_INSTALL_DATADIR}/headstart/assets)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/headstart/configs)
install(PROGRAMS ${PROJECT_SOURCE_DIR}/tools/plot_head.py ${PROJECT_SOURCE_DIR}/tools/plot_dribble.py
                 ${PROJECT_SOURCE_DIR}/tools/plot_difficulty.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/headstart/tools)
install(FILES ${PROJECT_SOURCE_DIR}/tools/plot_style.py ${PROJECT_SOURCE_DIR}/tools/robot_policy.cpp
        DESTINATION ${CMAKE_INSTALL_DATADIR}/headstart/tools)

# The robot-side reader: header only, standard library only, so the package config needs nothing.
add_library(headstart_policy INTERFACE)
add_library(headstart::policy ALIAS headstart_policy)
set_target_properties(headstart_policy PROPERTIES EXPORT_NAME policy)
target_include_directories(headstart_policy INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(headstart_policy INTERFACE cxx_std_17)
install(FILES ${PROJECT_SOURCE_DIR}/include/headstart/policy.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/headstart)
install(TARGETS headstart_policy EXPORT headstartTargets)
set(_config_dir ${CMAKE_INSTALL_DATADIR}/cmake/headstart)
install(EXPORT headstartTargets NAMESPACE headstart:: DESTINATION ${_config_dir})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/headstartConfig.cmake.in
  ${PROJECT_BINARY_DIR}/headstartConfig.cmake INSTALL_DESTINATION ${_config_dir})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/headstartConfigVersion.cmake
  COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
install(FILES ${PROJECT_BINARY_DIR}/headstartConfig.cmake ${PROJECT_BINARY_DIR}/headstartConfigVersion.cmake
        DESTINATION ${_config_dir})

# The man page is the executable's own --help texts (headstart help-man), so it cannot drift.
set(_man ${PROJECT_BINARY_DIR}/man/headstart.1)
add_custom_command(OUTPUT ${_man}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/man
  COMMAND $<TARGET_FILE:headstart> --man > ${_man}
  DEPENDS headstart
  COMMENT "Writing the headstart(1) man page from --help"
  VERBATIM)
add_custom_target(headstart_man ALL DEPENDS ${_man})
install(FILES ${_man} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)

# A .deb whose Depends are the Debian packages of the shared libraries the executable links
# (dpkg-shlibdeps); the plot tools' Python packages are recommended.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME headstart)
set(CPACK_PACKAGE_VENDOR "headstart")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "headstart maintainers <headstart@localhost>")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "python3, python3-h5py, python3-matplotlib, python3-numpy")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
include(CPack)
