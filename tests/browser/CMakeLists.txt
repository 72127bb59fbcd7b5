# Browser tests: pages opened in headless Chromium (Debian package chromium), driven over the
# DevTools protocol by puppeteer-core (tests/browser/package.json). tools/test installs both, the
# driver once into the cache folder driver.sh names.
find_program(HEADSTART_NODE NAMES node nodejs REQUIRED)
execute_process(COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/driver.sh OUTPUT_VARIABLE HEADSTART_BROWSER_DRIVER
                OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json)
add_test(NAME browser.viewer_synthetic
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/viewer_synthetic_test.sh ${HEADSTART_NODE}
          ${PROJECT_SOURCE_DIR}/src/io/replay_viewer.html ${CMAKE_CURRENT_BINARY_DIR}/viewer_synthetic)
set_tests_properties(browser.viewer_synthetic PROPERTIES TIMEOUT 120
                     ENVIRONMENT HEADSTART_BROWSER_DRIVER=${HEADSTART_BROWSER_DRIVER})

# Real episodes: a small run, then replays of a head and a dribble episode opened in Chromium.
headstart_add_test(browser_replay_episode_test SOURCES replay_episode_test.cpp LIBS headstart::io)
target_compile_definitions(browser_replay_episode_test PRIVATE HEADSTART_NODE="${HEADSTART_NODE}"
                           HEADSTART_BROWSER_DRIVER="${HEADSTART_BROWSER_DRIVER}")
add_dependencies(browser_replay_episode_test headstart)

# Teleop: the live page driven in Chromium, then demos.h5 read back and re-simulated.
add_test(NAME browser.teleop
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/teleop_test.sh ${HEADSTART_NODE} $<TARGET_FILE:headstart>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/teleop)
set_tests_properties(browser.teleop PROPERTIES TIMEOUT 180
                     ENVIRONMENT HEADSTART_BROWSER_DRIVER=${HEADSTART_BROWSER_DRIVER})
