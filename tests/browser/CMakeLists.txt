# Browser tests: pages opened in headless Chromium (Debian package chromium), driven over the
# DevTools protocol by puppeteer-core (tests/browser/package.json). tools/test installs both.
find_program(HEADSTART_NODE NAMES node nodejs REQUIRED)
add_test(NAME browser.viewer_synthetic
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/viewer_synthetic_test.sh ${HEADSTART_NODE}
          ${PROJECT_SOURCE_DIR}/src/io/replay_viewer.html ${CMAKE_CURRENT_BINARY_DIR}/viewer_synthetic)
set_tests_properties(browser.viewer_synthetic PROPERTIES TIMEOUT 120)
