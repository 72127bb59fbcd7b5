# Browser tests: pages opened in headless Chromium (Debian package chromium), driven over the
# DevTools protocol by puppeteer-core (tests/browser/package.json). tools/test installs both.
find_program(HEADSTART_NODE NAMES node nodejs REQUIRED)
add_test(NAME browser.viewer_synthetic
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/viewer_synthetic_test.sh ${HEADSTART_NODE}
          ${PROJECT_SOURCE_DIR}/src/io/replay_viewer.html ${CMAKE_CURRENT_BINARY_DIR}/viewer_synthetic)
set_tests_properties(browser.viewer_synthetic PROPERTIES TIMEOUT 120)

# Real episodes: a small run, then replays of a head and a dribble episode opened in Chromium.
headstart_add_test(browser_replay_episode_test SOURCES replay_episode_test.cpp LIBS headstart::io)
target_compile_definitions(browser_replay_episode_test PRIVATE HEADSTART_NODE="${HEADSTART_NODE}")
add_dependencies(browser_replay_episode_test headstart)
